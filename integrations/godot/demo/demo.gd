# The demo: the navmesh of `depthnav demo` (the noisy table scene: floor and table top, Z-up
# world) loaded by the add-on under this Navigation node (Godot units: centimetres, the add-on's
# default units_per_metre); an agent walks get_simple_path between the two far-apart polygons of
# the largest disjoint mesh. Headless:
#   godot3-server --path integrations/godot
# Environment: DEPTHNAV_DEMO_QUIT=1 quits at the goal, DEPTHNAV_DEMO_SPEED the agent's speed
# [m/s], DEPTHNAV_DEMO_NAVMESH another navmesh JSON.
extends Navigation

const DepthnavNavmesh = preload("res://addons/depthnav/depthnav_navmesh.gd")

export var navmesh_file := "res://demo/navmesh.json"
export var speed := 1.0  # [m/s]

var nm
var path := PoolVector3Array()
onready var agent: Spatial = $Agent


func _ready() -> void:
	nm = DepthnavNavmesh.new()
	var file := OS.get_environment("DEPTHNAV_DEMO_NAVMESH")
	if nm.load_file(file if file != "" else navmesh_file) != OK:
		printerr("depthnav demo: " + nm.error)
		get_tree().quit(1)
		return
	nm.add_to(self)
	var fast := OS.get_environment("DEPTHNAV_DEMO_SPEED")
	if fast != "":
		speed = float(fast)
	call_deferred("_start")  # the meshes register once they are in the tree


func _start() -> void:
	var ends := _far_apart()
	path = get_simple_path(ends[0], ends[1], true)
	if path.size() < 2:
		printerr("depthnav demo: no path between the far-apart polygons")
		get_tree().quit(1)
		return
	var length := 0.0
	for i in range(1, path.size()):
		length += path[i].distance_to(path[i - 1])
	var a: Vector3 = nm.to_depthnav(ends[0])
	var b: Vector3 = nm.to_depthnav(ends[1])
	print("depthnav demo: %d disjoint meshes, %d polygons; path (%.4f, %.4f, %.4f) -> (%.4f, %.4f, %.4f) [depthnav frame]: %d points, %.4f m" % [
		nm.meshes.size(), nm.polygon_count, a.x, a.y, a.z, b.x, b.y, b.z, path.size(), length / nm.units_per_metre])
	agent.translation = path[0]


func _physics_process(delta: float) -> void:
	if path.size() == 0:
		return
	var step: float = speed * nm.units_per_metre * delta
	while path.size() > 1 and step > 0:
		var to_next: Vector3 = path[1] - agent.translation
		if to_next.length() <= step:
			step -= to_next.length()
			agent.translation = path[1]
			path.remove(0)
		else:
			agent.translation += to_next.normalized() * step
			step = 0
	if path.size() == 1:
		path = PoolVector3Array()
		print("depthnav demo: the agent is at the goal")
		if OS.get_environment("DEPTHNAV_DEMO_QUIT") == "1":
			get_tree().quit(0)


# Two polygon centres of the disjoint mesh with the most polygons, far apart.
func _far_apart() -> Array:
	var best := 0
	for i in range(nm.mesh_centres.size()):
		if nm.mesh_centres[i].size() > nm.mesh_centres[best].size():
			best = i
	var cs: Array = nm.mesh_centres[best]
	var mean := Vector3()
	for c in cs:
		mean += c
	mean /= cs.size()
	var a: Vector3 = cs[0]
	for c in cs:
		if c.distance_to(mean) > a.distance_to(mean):
			a = c
	var b: Vector3 = cs[0]
	for c in cs:
		if c.distance_to(a) > b.distance_to(a):
			b = c
	return [a, b]
