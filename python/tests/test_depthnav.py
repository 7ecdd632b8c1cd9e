"""The Python module against the CLI: same navmesh bytes, same paths, same errors; bad inputs
raise instead of crashing; the GIL is released while building."""
import json
import math
import os
import sys
import threading

import numpy as np
import pytest

import depthnav
from conftest import AGENT_CLI, AGENT_PY, releases_gil, run_cli


def saved_json(nm, path, reproducible=True):
    nm.save_json(str(path), reproducible=reproducible)
    return path.read_bytes()


# ---- the same navmesh as the CLI ----------------------------------------------------------

def test_float32_json_is_the_clis(frame, tmp_path):
    d = frame["depth"]
    assert d.dtype == np.float32 and d.shape == (480, 640)
    nm = depthnav.build(d, input=frame["png"], input_kind="depth-png")
    assert saved_json(nm, tmp_path / "py.json") == frame["plain"].read_bytes()


def test_uint16_json_is_the_clis(frame, tmp_path):
    units = np.round(frame["depth"].astype(np.float64) * 1000).astype(np.uint16)
    nm = depthnav.build(units, None, depth_scale=1000, input=frame["png"], input_kind="depth-png")
    assert saved_json(nm, tmp_path / "py.json") == frame["plain"].read_bytes()
    # TUM's scale: the same frame in fifths of a millimetre is the same navmesh (other params).
    nm5 = depthnav.build((units.astype(np.uint32) * 5).astype(np.uint16), depth_scale=5000)
    assert len(nm5) > 0


def test_options_and_pose_json_is_the_clis(frame, tmp_path):
    nm = depthnav.build(frame["depth"], None, frame["pose"], input=frame["png"],
                        input_kind="depth-png", **AGENT_PY)
    assert saved_json(nm, tmp_path / "py.json") == frame["agent"].read_bytes()
    assert nm.frame == "world" and nm.up_source == "pose"
    # The pose as the path of a pose JSON gives the same.
    nm2 = depthnav.build(frame["depth"], pose=frame["gt"], input=frame["png"],
                         input_kind="depth-png", **AGENT_PY)
    assert saved_json(nm2, tmp_path / "py2.json") == frame["agent"].read_bytes()


def test_other_outputs_are_the_clis(frame, tmp_path):
    nm = depthnav.build(frame["depth"], None, frame["pose"], input=frame["png"],
                        input_kind="depth-png", **AGENT_PY)
    outs = frame["outs"]
    for ext, save in (("obj", nm.save_obj), ("ply", nm.save_ply), ("glb", nm.save_gltf),
                      ("bin", nm.save_detour), ("txt", nm.save_adjacency),
                      ("graphml", nm.save_graphml), ("dot", nm.save_dot)):
        out = tmp_path / f"py.{ext}"
        save(out)  # os.PathLike is accepted
        assert out.read_bytes() == outs[ext].read_bytes(), ext
    assert not [p for p in os.listdir(tmp_path) if not p.startswith("py.")]  # no temporaries


def test_regions_small_frame_is_the_clis(tmp_path):
    png = tmp_path / "steps.png"
    run_cli("synth", "steps", "-o", png, "--width", "320", "--height", "240", "--noise")
    ref = tmp_path / "cli.json"
    run_cli("build", png, "-o", ref, "--reproducible", "-q", "--method", "regions",
            "--fx", "262.5", "--fy", "262.5", "--cx", "159.5", "--cy", "119.5",
            "--region-angle", "40", "--max-verts-per-poly", "8", "--filter-radius", "2",
            "--max-depth", "3.5", "--up", "0,-0.7071,-0.7071")
    d = depthnav.load_depth_png(str(png))
    nm = depthnav.build(d, {"fx": 262.5, "fy": 262.5, "cx": 159.5, "cy": 119.5},
                        method="regions", region_angle=40, max_verts_per_poly=8,
                        filter_radius=2, max_depth=3.5, up=(0, -0.7071, -0.7071),
                        input=str(png), input_kind="depth-png")
    assert saved_json(nm, tmp_path / "py.json") == ref.read_bytes()


def test_stats_name_the_stages_that_ran(frame):
    planes = depthnav.build(frame["depth"], pose=frame["pose"]).stats
    assert {"cells", "planes", "labels", "polygons", "partition"} <= planes.keys()
    assert not {"agent", "regions", "unify"} & planes.keys()
    assert planes["convex_rejections"] == 0 and "agent" not in planes["stage_ms"]
    agent = depthnav.build(frame["depth"], pose=frame["pose"], **AGENT_PY).stats
    assert agent["agent"]["eroded_area"] > 0 and agent["stage_ms"]["agent"] >= 0
    regions = depthnav.build(frame["depth"], pose=frame["pose"], method="regions").stats
    assert {"regions", "partition"} <= regions.keys() and "cells" not in regions
    assert regions["regions"]["regions"] > 0
    unify = depthnav.build(frame["depth"], pose=frame["pose"], method="unify").stats
    assert unify["unify"]["convex_rejections"] == unify["convex_rejections"]
    assert not {"cells", "planes", "regions", "partition"} & unify.keys()
    assert unify["triangles_in"] > 0 and unify["stage_ms"]["connect"] >= 0


def test_synth_is_the_clis_frame(frame):
    s = depthnav.synth("table", noise=True)
    assert s["depth"].shape == (480, 640) and s["depth"].dtype == np.float32
    mm = np.round(s["depth"].astype(np.float64) * 1000)
    assert np.array_equal(mm, np.round(frame["depth"].astype(np.float64) * 1000))
    assert np.allclose(s["camera_to_world"], frame["pose"])
    assert s["intrinsics"] == depthnav.camera_preset("kinect")


# ---- the Navmesh object -------------------------------------------------------------------

def test_navmesh_arrays(frame):
    nm = depthnav.build(frame["depth"], pose=frame["pose"], **AGENT_PY)
    ref = json.loads(frame["agent"].read_text())
    v = nm.vertices
    assert v.dtype == np.float32 and v.shape == (len(ref["vertices"]), 3)
    assert np.allclose(v, np.array(ref["vertices"], dtype=np.float32))
    polys = nm.polygons
    assert len(polys) == len(nm) == len(ref["polygons"])
    assert all(p.tolist() == q["vertices"] for p, q in zip(polys, ref["polygons"]))
    off, idx = nm.polygon_offsets, nm.polygon_indices
    assert off.shape == (len(polys) + 1,) and off[0] == 0 and off[-1] == idx.size
    assert all(np.array_equal(idx[off[i]:off[i + 1]], polys[i]) for i in range(len(polys)))
    assert nm.walkable.dtype == np.bool_
    assert nm.walkable.tolist() == [q["walkable"] for q in ref["polygons"]]
    assert nm.components.tolist() == [q["component"] for q in ref["polygons"]]
    assert nm.component_count == ref["components"]
    assert [n.tolist() for n in nm.neighbors] == [q["neighbors"] for q in ref["polygons"]]
    assert nm.normals.shape == (len(polys), 3) and nm.areas.shape == (len(polys),)
    assert np.allclose(nm.up, ref["up"]) and nm.up.shape == (3,)
    g = nm.graph
    assert g["nodes"].shape == (len(ref["graph"]["nodes"]), 3) and g["nodes"].dtype == np.float32
    assert g["edges"].ndim == 2 and g["edges"].shape[1] == 2 and g["edges"].dtype == np.int32
    assert (g["edges"][:, 0] < g["edges"][:, 1]).all()
    assert 2 * len(g["edges"]) == sum(len(a) for a in ref["graph"]["adjacency"])
    assert g["node_polygons"].tolist() == [n["polygons"] for n in ref["graph"]["nodes"]]
    s = nm.stats
    for key in ("polygons_out", "graph_nodes", "valid_pixels", "cells", "planes", "labels",
                "polygons", "agent", "partition"):
        assert s[key] == ref["stats"][key], key
    assert s["cells"]["cells"] > s["cells"]["planar_cells"] > 0
    assert s["stage_ms"]["build"] > 0 and s["stage_ms"]["load"] > 0
    assert nm.intrinsics.fx == 530 and nm.intrinsics.width == 640
    assert np.array_equal(nm.camera_to_world, frame["pose"])
    assert "polygons" in repr(nm)


def test_camera_frame_without_pose(frame):
    nm = depthnav.build(frame["depth"])
    assert nm.frame == "camera" and nm.camera_to_world is None
    assert nm.up_source == "estimated" and nm.up is not None


def test_intrinsics_forms(frame, tmp_path):
    d = frame["depth"]
    k = depthnav.camera_preset("fr1")
    assert (k.fx, k.fy, k.cx, k.cy, k.width, k.height) == (517.3, 516.5, 318.6, 255.3, 640, 480)
    path = tmp_path / "k.json"
    path.write_text(json.dumps(k.as_dict()))
    a = depthnav.build(d, k)
    for other in (depthnav.build(d, k.as_dict()), depthnav.build(d, str(path)),
                  depthnav.build(d, path), depthnav.build(d, camera="fr1"),
                  depthnav.build(d, {"fx": 517.3, "fy": 516.5, "cx": 318.6, "cy": 255.3}),
                  depthnav.build(d, depthnav.Intrinsics(fx=517.3, fy=516.5, cx=318.6, cy=255.3))):
        assert np.array_equal(a.vertices, other.vertices)
    b = depthnav.build(d, k, fx=600)
    assert b.intrinsics.fx == 600 and b.intrinsics.fy == 516.5
    assert not np.array_equal(a.vertices, b.vertices)


def test_input_files_as_the_cli_reads_them(frame, tmp_path):
    """load_depth reads PNG and PGM (and the encodings); pose and intrinsics files in their text
    forms give the same navmesh as their JSON forms."""
    d = frame["depth"]
    assert np.array_equal(depthnav.load_depth(frame["png"]), d)
    units = np.round(d.astype(np.float64) * 1000).astype(np.uint16)
    pgm = tmp_path / "table.pgm"
    pgm.write_bytes(b"P5\n# depth in mm\n640 480\n65535\n" + units.astype(">u2").tobytes())
    assert np.array_equal(depthnav.load_depth(pgm), d)
    sun3d = tmp_path / "sun3d.pgm"
    rotated = ((units.astype(np.uint32) << 3) | (units.astype(np.uint32) >> 13)) & 0xFFFF
    sun3d.write_bytes(b"P5 640 480 65535\n" + rotated.astype(">u2").tobytes())
    assert np.array_equal(depthnav.load_depth(sun3d, encoding="sun3d"), d)
    with pytest.raises(ValueError, match="--depth-encoding"):
        depthnav.load_depth(pgm, encoding="bogus")
    with pytest.raises(ValueError, match="cut.pgm: truncated"):
        (tmp_path / "cut.pgm").write_bytes(pgm.read_bytes()[:1000])
        depthnav.load_depth(tmp_path / "cut.pgm")
    pose = frame["pose"]
    matrix = tmp_path / "frame.pose.txt"
    matrix.write_text("\n".join(" ".join(repr(float(v)) for v in row) for row in pose) + "\n")
    assert np.allclose(depthnav.load_pose(matrix), pose)
    a = depthnav.build(d, None, frame["pose"], **AGENT_PY)
    b = depthnav.build(d, None, str(matrix), **AGENT_PY)
    assert np.array_equal(a.vertices, b.vertices)
    k = depthnav.camera_preset("kinect")
    ktxt = tmp_path / "camera-intrinsics.txt"
    ktxt.write_text(f"{k.fx} 0 {k.cx}\n0 {k.fy} {k.cy}\n0 0 1\n")
    assert np.array_equal(depthnav.build(d, ktxt).vertices, depthnav.build(d, k).vertices)


def test_synth_rejects_nan_and_out_of_range():
    for kw in (dict(camera_height=float("nan")), dict(pitch=float("nan")), dict(roll=float("inf")),
               dict(camera_height=100.0), dict(pitch=95.0), dict(width=1)):
        with pytest.raises(ValueError):
            depthnav.synth("table", **kw)


# ---- FrameBuilder ---------------------------------------------------------------------------

def test_frame_builder_over_frames(tmp_path):
    frames = [depthnav.synth("table", noise=True, seed=s, yaw=3 * s)["depth"] for s in range(4)]
    fb = depthnav.FrameBuilder()
    built = [fb.build(d, agent_radius=0.05) for d in frames]
    assert fb.frames == 4
    keep = [(nm.vertices.copy(), nm.polygon_indices.copy()) for nm in built]
    assert len({len(nm) for nm in built}) > 1  # the frames differ
    for d, nm, (v, idx) in zip(frames, built, keep):
        one = depthnav.build(d, agent_radius=0.05)
        # each result is the one-shot build's, and stays valid after later frames
        assert saved_json(nm, tmp_path / "a.json") == saved_json(one, tmp_path / "b.json")
        assert np.array_equal(nm.vertices, v) and np.array_equal(nm.polygon_indices, idx)
    # a bad frame raises and the builder goes on
    with pytest.raises(ValueError):
        fb.build(np.zeros((480, 640), np.float32))
    assert len(fb.build(frames[0], agent_radius=0.05)) == len(built[0])


# ---- paths ----------------------------------------------------------------------------------

def centroid(nm, p):
    return nm.vertices[nm.polygons[p]].mean(axis=0)


def cli_path_json(navmesh_json, a, b, *extra):
    r = run_cli("path", navmesh_json, "--from", ",".join(f"{x:.9g}" for x in a),
                "--to", ",".join(f"{x:.9g}" for x in b), "--json", *extra)
    return json.loads(r.stdout)


def test_path_is_the_clis(frame):
    loaded = depthnav.load_json(str(frame["agent"]))
    built = depthnav.build(frame["depth"], pose=frame["pose"], **AGENT_PY)
    walk = np.flatnonzero(loaded.walkable)
    comps = loaded.components[walk]
    biggest = np.bincount(comps).argmax()
    same = walk[comps == biggest]
    a, b = centroid(loaded, same[0]), centroid(loaded, same[-1])
    ref = cli_path_json(frame["agent"], a, b)
    assert ref["found"]
    for nm, tol in ((loaded, 1e-6), (built, 1e-4)):  # built: normals not re-normalised
        p = nm.path(a, b)
        assert p.found and bool(p)
        assert math.isclose(p.length, ref["length"], rel_tol=tol)
        assert p.points.dtype == np.float32 and p.points.shape == (len(ref["points"]), 3)
        assert np.allclose(p.points, ref["points"], atol=tol)
    p = loaded.path(a, b)
    assert p.polygons.tolist() == ref["polygons"] and p.expanded == ref["expanded"]
    g = loaded.path(a, b, graph=True)
    gref = cli_path_json(frame["agent"], a, b, "--graph")
    assert math.isclose(g.length, gref["length"], rel_tol=1e-6)
    # not connected: found False, length None, no error (the CLI: found false, exit 0)
    other = walk[comps != biggest]
    assert other.size
    c = centroid(loaded, other[0])
    ref = cli_path_json(frame["agent"], a, c)
    p = loaded.path(a, c)
    assert not ref["found"] and not p.found and p.length is None and p.points.shape == (0, 3)
    # off the mesh: the CLI's error
    far = [100.0, 100.0, 100.0]
    r = run_cli("path", frame["agent"], "--from", "100,100,100", "--to",
                ",".join(map(str, b)), check=False)
    assert r.returncode == 2
    with pytest.raises(ValueError) as e:
        loaded.path(far, b)
    assert "depthnav: error: " + str(e.value) == r.stderr.strip()
    with pytest.raises(ValueError):
        loaded.path(a, b, snap=float("nan"))
    with pytest.raises(ValueError):
        loaded.path([float("nan"), 0, 0], b)
    with pytest.raises(ValueError):
        loaded.path([1, 2], b)


def test_load_json_round_trip(frame, tmp_path):
    nm = depthnav.load_json(frame["agent"])
    assert saved_json(nm, tmp_path / "again.json") == frame["agent"].read_bytes()
    assert nm.frame == "world" and nm.up_source == "pose"
    assert nm.stats["polygons_out"] == len(nm)
    nm.save_detour(tmp_path / "again.bin")
    assert (tmp_path / "again.bin").read_bytes() == frame["outs"]["bin"].read_bytes()
    bad = tmp_path / "bad.json"
    bad.write_text("{\"format\": 1}")
    with pytest.raises(depthnav.Error, match="bad.json"):
        depthnav.load_json(bad)
    with pytest.raises(ValueError, match="missing.json"):
        depthnav.load_json(tmp_path / "missing.json")


# ---- bad inputs raise, nothing crashes ------------------------------------------------------

def test_dtypes(frame, tmp_path):
    d = frame["depth"]
    ref = saved_json(depthnav.build(d), tmp_path / "ref.json")
    # float64 is converted to float32 (the same navmesh)
    assert saved_json(depthnav.build(d.astype(np.float64)), tmp_path / "f64.json") == ref
    # other byte order
    assert saved_json(depthnav.build(d.astype(">f4")), tmp_path / "be.json") == ref
    for dtype in (np.int32, np.int64, np.uint8, np.int16, np.bool_, np.complex64, object):
        with pytest.raises(ValueError, match="dtype"):
            depthnav.build(d.astype(dtype))
    with pytest.raises(TypeError):
        depthnav.build(d.tolist())
    with pytest.raises(TypeError):
        depthnav.build(None)


def test_layouts(frame, tmp_path):
    d = frame["depth"]
    ref = saved_json(depthnav.build(d), tmp_path / "ref.json")
    wide = np.zeros((480, 1280), np.float32)
    wide[:, ::2] = d
    flipped = np.ascontiguousarray(d[::-1, ::-1])[::-1, ::-1]  # negative strides
    assert flipped.strides[0] < 0
    for view in (wide[:, ::2], np.asfortranarray(d), flipped):
        assert saved_json(depthnav.build(view), tmp_path / "v.json") == ref
    for bad in (d.ravel(), d[None], d[:, :, None], np.zeros((0, 640), np.float32),
                np.zeros((480, 0), np.uint16), np.ones((), np.float32)):
        with pytest.raises(ValueError):
            depthnav.build(bad)


def test_bad_depths(frame):
    d = frame["depth"].copy()
    d[100, 100] = np.nan
    with pytest.raises(ValueError, match="non-finite depth"):
        depthnav.build(d)
    d[100, 100] = -1
    with pytest.raises(ValueError, match="negative"):
        depthnav.build(d)
    d[100, 100] = np.inf
    with pytest.raises(ValueError):
        depthnav.build(d)
    with pytest.raises(ValueError, match="no valid pixel"):
        depthnav.build(np.zeros((480, 640), np.uint16))
    with pytest.raises(ValueError, match="640x480"):
        depthnav.build(frame["depth"][:240, :320])  # default intrinsics are for 640x480
    with pytest.raises(ValueError, match="intrinsics are for 320x240"):
        depthnav.build(frame["depth"], {"fx": 525, "fy": 525, "cx": 160, "cy": 120,
                                        "width": 320, "height": 240})


NAN, INF = float("nan"), float("inf")


@pytest.mark.parametrize("options,message", [
    (dict(phi_test=NAN), "--phi-test"), (dict(agent_radius=INF), "--agent-radius"),
    (dict(agent_height=-1), "--agent-height"), (dict(max_slope=NAN), "--max-slope"),
    (dict(fx=NAN), "--fx"), (dict(cy=INF), "--cy"), (dict(plane_noise=NAN), "--plane-noise"),
    (dict(min_depth=NAN), "--min-depth"), (dict(max_depth_jump=0), "--max-depth-jump"),
    (dict(disparity_step=INF), "--disparity-step"), (dict(cell_size_px=2), "--cell-size-px"),
    (dict(up=(0, 0, 0)), "--up"), (dict(up=(NAN, 0, 1)), "--up"),
    (dict(method="bogus"), "--method"), (dict(components="bogus"), "--components"),
    (dict(camera="bogus"), "--camera"), (dict(depth_scale=NAN), "--depth-scale"),
    (dict(depth_scale=0), "--depth-scale"), (dict(max_simplification_error=NAN), "--max-simpl"),
    (dict(filter_sigma_depth=0), "--filter-sigma-depth"), (dict(unify_index=0), "--unify-index"),
])
def test_bad_options(frame, options, message):
    for depth in (frame["depth"], np.zeros((480, 640), np.uint16) + 1000):
        with pytest.raises(ValueError, match=message):
            depthnav.build(depth, **options)
    with pytest.raises(ValueError, match=message):
        depthnav.FrameBuilder().build(frame["depth"], **options)


def test_bad_arguments(frame):
    d = frame["depth"]
    with pytest.raises(TypeError, match="'agent_radiu'"):
        depthnav.build(d, agent_radiu=0.05)
    with pytest.raises(TypeError, match="'output'"):
        depthnav.FrameBuilder().build(d, output="x.json")
    with pytest.raises(TypeError, match="cell_size_px"):
        depthnav.build(d, cell_size_px=8.5)
    with pytest.raises(TypeError, match="phi_test"):
        depthnav.build(d, phi_test="20")
    with pytest.raises(TypeError, match="cell_size_px"):
        depthnav.build(d, cell_size_px=2 ** 40)
    with pytest.raises(ValueError, match="missing 'cy'"):
        depthnav.build(d, {"fx": 525, "fy": 525, "cx": 319.5})
    with pytest.raises(ValueError, match="unknown key 'f'"):
        depthnav.build(d, {"f": 525, "fx": 525, "fy": 525, "cx": 319.5, "cy": 239.5})
    with pytest.raises(TypeError):
        depthnav.build(d, 525.0)
    with pytest.raises(ValueError, match="no_such"):
        depthnav.build(d, "no_such_intrinsics.json")
    pose = frame["pose"]
    for bad, kind in ((pose[:3], ValueError), (pose * 2, ValueError), ("no_such_pose.json", ValueError),
                      (np.full((4, 4), np.nan), ValueError), ([["a"] * 4] * 4, TypeError)):
        with pytest.raises(kind):
            depthnav.build(d, None, bad)


# ---- threads ------------------------------------------------------------------------------

def test_gil_released_while_building(frame):
    """With a 60 s switch interval the main thread only runs when the worker releases the GIL:
    it sees the build in progress only if build released it."""
    seen = releases_gil(lambda: depthnav.build(frame["depth"], agent_radius=0.05))
    assert seen, "the main thread could not run while build ran: the GIL was held"


def test_one_builder_one_thread(frame):
    fb = depthnav.FrameBuilder()
    state = {}

    def work():
        state["building"] = True
        fb.build(frame["depth"], agent_radius=0.05)

    old = sys.getswitchinterval()
    sys.setswitchinterval(60.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        assert state.get("building")
        with pytest.raises(RuntimeError, match="another thread"):
            fb.build(frame["depth"])
        t.join()
    finally:
        sys.setswitchinterval(old)
    assert fb.frames == 1


def test_two_threads_build_concurrently(frame, tmp_path):
    frames = [frame["depth"], depthnav.synth("table", noise=True, seed=7)["depth"]]
    results = [None, None]

    def work(i):
        fb = depthnav.FrameBuilder()
        results[i] = [fb.build(frames[i]) for _ in range(2)]

    threads = [threading.Thread(target=work, args=(i,)) for i in range(2)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for i in range(2):
        serial = saved_json(depthnav.build(frames[i]), tmp_path / "s.json")
        for nm in results[i]:
            assert saved_json(nm, tmp_path / "t.json") == serial


def test_atomic_write_failure(frame, tmp_path):
    nm = depthnav.build(frame["depth"])
    with pytest.raises(ValueError):
        nm.save_json(tmp_path / "no_dir" / "x.json")
    assert os.listdir(tmp_path) == []


def test_docstrings():
    for obj in (depthnav, depthnav.build, depthnav.FrameBuilder, depthnav.FrameBuilder.build,
                depthnav.Navmesh, depthnav.Navmesh.path, depthnav.Navmesh.save_json,
                depthnav.load_json, depthnav.camera_preset, depthnav.synth,
                depthnav.load_depth_png, depthnav.Intrinsics, depthnav.Path):
        assert obj.__doc__ and len(obj.__doc__) > 20, obj
    for name in ("agent_radius=0.0", "cell_size_px=10", "method='planes'", "components='region'",
                 "no_filter=False", "depth_scale=1000.0", "max_slope=45.0", "up=None"):
        assert name in depthnav.build.__doc__, name


# The frame's keywords (not build options of the table: the input and its camera).
FRAME_KEYWORDS = ["depth_scale", "camera", "fx", "fy", "cx", "cy", "input", "input_kind"]


def docstring_keywords():
    """The keywords build()'s docstring lists, in order ("    name=default: help")."""
    doc = depthnav.build.__doc__.split("**options:", 1)[1]
    return [line.split("=", 1)[0].strip() for line in doc.splitlines()
            if line.startswith("    ") and "=" in line.split(":", 1)[0]]


def test_build_options_are_the_table():
    table = depthnav.build_options()
    keywords = [o["keyword"] for o in table]
    assert len(keywords) == len(set(keywords)) > 20
    for o in table:
        assert o["keyword"] == o["flag"][2:].replace("-", "_"), o
        assert o["type"] in ("float", "int", "bool", "str", "vec3"), o
        assert o["help"], o
    # build()'s keywords: the frame's, then the table's, each with the table's default and help.
    assert docstring_keywords() == FRAME_KEYWORDS + keywords
    for o in table:
        assert f"    {o['keyword']}={o['default']!r}: {o['help']}\n" in depthnav.build.__doc__, o
    # The CLI's build flags include every option of the table.
    help_text = run_cli("build", "--help").stdout
    for o in table:
        assert o["flag"] + " " in help_text or o["flag"] + "\n" in help_text, o["flag"]


def outside(o):
    """Values just outside an option's limits (none for names, flags and vectors)."""
    if o["type"] not in ("float", "int"):
        return []
    step = 1 if o["type"] == "int" else 1e-6
    out = []
    if o["min"] != -INF:
        out.append(o["min"] if o["min_exclusive"] else o["min"] - step)
    if o["max"] != INF:
        out.append(o["max"] if o["max_exclusive"] else o["max"] + step)
    if o["type"] == "float":
        out += [NAN, INF]
    cast = int if o["type"] == "int" else float
    return [cast(v) for v in out if not (o["zero_means"] and v == 0)]


def test_every_keyword_is_checked_against_its_limits(frame):
    d = frame["depth"]
    checked = 0
    for o in depthnav.build_options():
        for v in outside(o):
            with pytest.raises(ValueError, match=f"^{o['keyword']} \\({o['flag']}\\): must be"):
                depthnav.build(d, **{o["keyword"]: v})
            checked += 1
        if o["type"] != "vec3":
            depthnav.build(d, **{o["keyword"]: o["default"]})  # the default is accepted
    assert checked > 40


def test_heightfield_detail_triangles_from_a_mesh(tmp_path):
    """A mesh built by the CLI with --method heightfield: load_json keeps the detail meshes, whose
    triangles carry a staircase's heights (from the bottom landing to the top one)."""
    obj = tmp_path / "stairs.obj"
    lines, faces = [], []

    def quad(*corners):
        base = len(lines) + 1
        lines.extend(f"v {x} {y} {z}" for x, y, z in corners)
        faces.extend([f"f {base} {base + 1} {base + 2}", f"f {base} {base + 2} {base + 3}"])

    quad((0, 0, 0), (0, 0, 3), (2, 0, 3), (2, 0, 0))
    for i in range(10):
        y0, z = 0.2 * i, 3.0 + 0.3 * i
        quad((0, y0, z), (0, y0 + 0.2, z), (2, y0 + 0.2, z), (2, y0, z))
        z1 = z + 3.0 if i == 9 else z + 0.3
        quad((0, y0 + 0.2, z), (0, y0 + 0.2, z1), (2, y0 + 0.2, z1), (2, y0 + 0.2, z))
    obj.write_text("\n".join(lines + faces) + "\n")
    out = tmp_path / "stairs.json"
    run_cli("build", obj, "-o", out, "--method", "heightfield", "--agent-radius", "0.2",
            "--agent-height", "2", "--step-height", "0.25")
    nm = depthnav.load_json(out)
    tris = nm.detail_triangles
    owner = nm.detail_triangle_polygons
    assert tris.ndim == 3 and tris.shape[1:] == (3, 3) and len(tris) > 0
    assert owner.shape == (len(tris),) and owner.max() < len(nm)
    heights = tris[:, :, 1]
    assert heights.min() == pytest.approx(0.0, abs=0.01)
    assert heights.max() == pytest.approx(2.0, abs=0.01)
    # Heights in between are the treads': multiples of 0.2 m (within the detail error).
    assert np.all(np.abs(heights * 5 - np.round(heights * 5)) * 0.2 < 0.08)
