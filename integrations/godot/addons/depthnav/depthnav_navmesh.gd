# depthnav navmesh JSON (formats.md, "depthnav-navmesh" version 1) -> Godot 3 navigation.
#
#   var DepthnavNavmesh = preload("res://addons/depthnav/depthnav_navmesh.gd")
#   var nm = DepthnavNavmesh.new()
#   if nm.load_file("res://navmesh.json") != OK: push_error(nm.error)
#   nm.add_to($Navigation)                  # one NavigationMeshInstance per disjoint mesh
#   var path = $Navigation.get_simple_path(nm.to_godot(a), nm.to_godot(b))
#
# Axes: depthnav's vertices are in its camera or world frame with "up" given in the file (a
# Z-up world, the measured gravity of a dataset, or an estimate). Godot is Y-up, so every vertex
# is turned by the rotation that takes "up" to +Y, the one depthnav's .glb and Detour exports use:
# a Z-up world maps as (x, z, -y); any other up by the rows (x, up, x cross up) with x Eigen's
# unitOrthogonal(up). A file without up (a camera-frame build without an up vector) is taken as
# image-up, camera -Y. Lengths are scaled by units_per_metre (below).
#
# Only walkable polygons go in. Each disjoint mesh ("component") becomes one NavigationMesh with
# its own vertex array; polygons keep depthnav's shared vertices, so Godot joins them along the
# same edges depthnav's neighbours do. depthnav's polygons are counter-clockwise about their
# normal (seen from above); Godot's navigation meshes are clockwise seen from above, so the
# order is reversed (flip_winding = false keeps depthnav's; Godot 3.2 works out each polygon's
# winding itself, Godot 4 and Recast-style consumers expect clockwise).
extends Reference

var up := Vector3(0, 0, 1)  # depthnav's up, in its own frame
var frame := "world"  # "camera" or "world"
var meshes := []  # NavigationMesh per disjoint mesh with a walkable polygon
var mesh_components := []  # depthnav's component index of each
var mesh_centres := []  # per mesh: the centre of each of its polygons (Godot frame), an Array
var polygon_count := 0  # walkable polygons loaded
var error := ""  # why load_file / parse failed
var flip_winding := true
# Godot units per metre: 100 (centimetres) by default. Godot 3's Navigation snaps every vertex to
# a fixed 0.01-unit grid (its cell_size, not settable in 3.x); in metres that moves corners by up
# to 1 cm and merges the close vertices of small polygons, and on real depthnav navmeshes paths
# came out from 0.17 to 1.8 times depthnav's length (tests/godot_paths.py). In centimetres the
# grid is 0.1 mm and lengths agree within 0.3%. Scale the Navigation node (or a parent) by 0.01
# to show the scene in metres; 1.0 is for navmeshes of large polygons only. Set it before
# load_file; to_godot / to_depthnav convert (Navigation-local units <-> depthnav metres).
var units_per_metre := 100.0

var _rx := Vector3(1, 0, 0)  # rows of the rotation depthnav -> Godot
var _ry := Vector3(0, 0, 1)
var _rz := Vector3(0, -1, 0)


# A point of depthnav's frame [m] in Godot's (Y-up, units_per_metre), and back.
func to_godot(p: Vector3) -> Vector3:
	return Vector3(_rx.dot(p), _ry.dot(p), _rz.dot(p)) * units_per_metre


func to_depthnav(p: Vector3) -> Vector3:
	var q := p / units_per_metre
	return _rx * q.x + _ry * q.y + _rz * q.z


func load_file(path: String) -> int:
	var f := File.new()
	var err := f.open(path, File.READ)
	if err != OK:
		error = "%s: cannot be read (error %d)" % [path, err]
		return err
	var text := f.get_as_text()
	f.close()
	err = parse(text)
	if err != OK:
		error = "%s: %s" % [path, error]
	return err


func parse(text: String) -> int:
	var res := JSON.parse(text)
	if res.error != OK:
		error = "not JSON (line %d: %s)" % [res.error_line, res.error_string]
		return ERR_PARSE_ERROR
	var j = res.result
	if typeof(j) != TYPE_DICTIONARY or j.get("format") != "depthnav-navmesh":
		error = "not a depthnav navmesh (\"format\" is not \"depthnav-navmesh\")"
		return ERR_INVALID_DATA
	if int(j.get("version", 0)) != 1:
		error = "navmesh version %s: this add-on reads version 1" % str(j.get("version"))
		return ERR_INVALID_DATA
	frame = str(j.get("frame", "world"))
	if j.get("up") == null:
		_set_up(Vector3(0, -1, 0))
	else:
		_set_up(_vec3(j["up"]))
	return _build_meshes(j["vertices"], j["polygons"])


# Adds a NavigationMeshInstance per disjoint mesh under `navigation` (a Navigation node);
# returns them.
func add_to(navigation: Node) -> Array:
	var out := []
	for i in range(meshes.size()):
		var inst := NavigationMeshInstance.new()
		inst.name = "depthnav_mesh_%d" % mesh_components[i]
		inst.navmesh = meshes[i]
		navigation.add_child(inst)
		out.append(inst)
	return out


func _vec3(a) -> Vector3:
	return Vector3(float(a[0]), float(a[1]), float(a[2]))


func _set_up(u: Vector3) -> void:
	up = u.normalized()
	if (up - Vector3(0, 0, 1)).length() < 1e-6:
		_rx = Vector3(1, 0, 0)
		_ry = Vector3(0, 0, 1)
		_rz = Vector3(0, -1, 0)
		return
	_rx = _unit_orthogonal(up)
	_ry = up
	_rz = _rx.cross(up)


# Eigen's unitOrthogonal (float precision), so that the axes match the .glb's.
func _unit_orthogonal(v: Vector3) -> Vector3:
	var eps := 1e-5
	if abs(v.x) > abs(v.z) * eps or abs(v.y) > abs(v.z) * eps:
		return Vector3(-v.y, v.x, 0).normalized()
	return Vector3(0, -v.z, v.y).normalized()


func _build_meshes(vertices: Array, polygons: Array) -> int:
	meshes.clear()
	mesh_components.clear()
	mesh_centres.clear()
	polygon_count = 0
	var by_component := {}  # component -> [local vertex map, vertices, polygons] (Arrays: a
	# Pool*Array inside an Array is a copy on access)
	for p in polygons:
		if not p.get("walkable", true):
			continue
		var c := int(p.get("component", 0))
		if not by_component.has(c):
			by_component[c] = [{}, [], []]
		var m: Array = by_component[c]
		var ring := PoolIntArray()
		for vi in p["vertices"]:
			var gi := int(vi)
			if gi < 0 or gi >= vertices.size():
				error = "polygon vertex %d out of range (%d vertices)" % [gi, vertices.size()]
				return ERR_INVALID_DATA
			if not m[0].has(gi):
				m[0][gi] = m[1].size()
				m[1].append(to_godot(_vec3(vertices[gi])))
			ring.append(m[0][gi])
		if flip_winding:
			ring.invert()
		m[2].append(ring)
	var keys := by_component.keys()
	keys.sort()
	for c in keys:
		var nm := NavigationMesh.new()
		var vs: Array = by_component[c][1]
		nm.set_vertices(PoolVector3Array(vs))
		var centres := []
		for ring in by_component[c][2]:
			nm.add_polygon(ring)
			polygon_count += 1
			var centre := Vector3()
			for i in ring:
				centre += vs[i]
			centres.append(centre / ring.size())
		meshes.append(nm)
		mesh_components.append(c)
		mesh_centres.append(centres)
	return OK
