# Headless path check (godot3-server -s): loads the navmesh JSON named by DEPTHNAV_GODOT_NAVMESH
# through the add-on under a Navigation node, answers every query of DEPTHNAV_GODOT_PAIRS (JSON:
# [[start xyz, goal xyz] in depthnav's frame, ...]) with get_simple_path, and writes
# DEPTHNAV_GODOT_OUT: {"meshes", "polygons", "paths": [{"found", "length", "points"}]}, points in
# depthnav's frame, lengths in metres; DEPTHNAV_GODOT_UNITS: the add-on's units_per_metre. Exit code 1 with a line on stderr when something cannot be read.
extends SceneTree

const DepthnavNavmesh = preload("res://addons/depthnav/depthnav_navmesh.gd")

var nav: Navigation
var nm
var waited := 0


func _init() -> void:
	nm = DepthnavNavmesh.new()
	var units := OS.get_environment("DEPTHNAV_GODOT_UNITS")
	if units != "":
		nm.units_per_metre = float(units)
	if nm.load_file(OS.get_environment("DEPTHNAV_GODOT_NAVMESH")) != OK:
		_fail(nm.error)
		return
	nav = Navigation.new()
	get_root().add_child(nav)
	nm.add_to(nav)


func _idle(_delta: float) -> bool:
	waited += 1
	if waited < 2:  # the NavigationMeshInstances register on entering the tree
		return false
	var f := File.new()
	if f.open(OS.get_environment("DEPTHNAV_GODOT_PAIRS"), File.READ) != OK:
		_fail("cannot read DEPTHNAV_GODOT_PAIRS")
		return true
	var pairs = JSON.parse(f.get_as_text()).result
	f.close()
	var paths := []
	for q in pairs:
		var a: Vector3 = nm.to_godot(Vector3(q[0][0], q[0][1], q[0][2]))
		var b: Vector3 = nm.to_godot(Vector3(q[1][0], q[1][1], q[1][2]))
		var p: PoolVector3Array = nav.get_simple_path(a, b, true)
		var length := 0.0  # [m]
		var points := []
		for i in range(p.size()):
			var d: Vector3 = nm.to_depthnav(p[i])
			if i > 0:
				length += d.distance_to(nm.to_depthnav(p[i - 1]))
			points.append([d.x, d.y, d.z])
		paths.append({"found": p.size() > 0, "length": length, "points": points})
	var out := {"meshes": nm.meshes.size(), "polygons": nm.polygon_count, "paths": paths}
	if f.open(OS.get_environment("DEPTHNAV_GODOT_OUT"), File.WRITE) != OK:
		_fail("cannot write DEPTHNAV_GODOT_OUT")
		return true
	f.store_string(JSON.print(out))
	f.close()
	quit(0)
	return true


func _fail(why: String) -> void:
	printerr("check_paths.gd: " + why)
	quit(1)
