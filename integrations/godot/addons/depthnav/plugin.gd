# The editor plugin: nothing to register; the loader is addons/depthnav/depthnav_navmesh.gd.
tool
extends EditorPlugin
