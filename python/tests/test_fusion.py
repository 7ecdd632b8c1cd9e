"""Sequences from Python against the CLI: fuse() writes the bytes `depthnav fuse` writes, MapFuser
fed the dataset's frames as arrays gives fuse's navmesh and stable ids, tracking gives the CLI's
trajectory, and the floor-recall measure scores a frame. Few frames, so that it stays fast."""
import os

import numpy as np
import pytest

import depthnav
from conftest import releases_gil, run_cli

DATA = os.path.join(os.path.dirname(__file__), "..", "..", "..", "shared", "data")
KITCHEN = os.path.normpath(os.path.join(DATA, "sevenscenes_redkitchen_f000000-000199"))
TUM = os.path.normpath(os.path.join(DATA, "tum_fr1_xyz_pair"))


def need(folder):
    if not os.path.isdir(folder):
        pytest.skip(f"shared data not present: {folder}")
    return folder


# (CLI flags, Python keywords) of the same runs.
FUSE_RUNS = [
    (["--frames", "0:9", "--every", "3"], dict(frames="0:9", every=3)),
    (["--frames", "20:26", "--every", "2", "--update-every", "0", "--grid-cell", "0.03",
      "--agent-radius", "0.1", "--min-evidence", "1.5", "--pixel-stride", "3"],
     dict(frames="20:26", every=2, update_every=0, grid_cell=0.03, agent_radius=0.1,
          min_evidence=1.5, pixel_stride=3)),
    (["--frames", "0:4", "--up", "0,-1,0", "--associate-angle", "8", "--associate-distance",
      "0.04", "--camera", "7scenes", "--max-slope", "30"],
     dict(frames="0:4", up=[0, -1, 0], associate_angle=8, associate_distance=0.04,
          camera="7scenes", max_slope=30)),
]


@pytest.mark.parametrize("cli,py", FUSE_RUNS)
def test_fuse_json_is_the_clis(tmp_path, cli, py):
    need(KITCHEN)
    run_cli("fuse", KITCHEN, "-o", tmp_path / "cli.json", "--reproducible", "-q", *cli)
    nm = depthnav.fuse(KITCHEN, output=str(tmp_path / "py.json"), reproducible=True, **py)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert nm.to_json(reproducible=True).encode() == (tmp_path / "cli.json").read_bytes()
    assert nm.frame == "world" and len(nm) > 0
    ids = nm.polygon_ids
    assert ids.dtype == np.int64 and len(ids) == len(nm) and len(set(ids.tolist())) == len(ids)
    assert len(nm.polygon_planes) == len(nm)


def test_fuse_tracked_trajectory_is_the_clis(tmp_path):
    need(KITCHEN)
    run_cli("fuse", KITCHEN, "-o", tmp_path / "cli.json", "--frames", "0:5", "--track",
            "--trajectory", tmp_path / "cli.txt", "--reproducible", "-q")
    nm = depthnav.fuse(KITCHEN, output=tmp_path / "py.json", frames="0:5", track=True,
                       trajectory=tmp_path / "py.txt", reproducible=True)
    assert (tmp_path / "py.txt").read_bytes() == (tmp_path / "cli.txt").read_bytes()
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    f = nm.fusion
    assert f["kind"] == "3dmatch" and f["integrated"] + f["skipped"] == 6
    assert f["poses"].shape == (f["integrated"], 4, 4)
    assert {"dropped_pieces", "failed_polygons", "dropped_components"} <= set(f)
    # The same tracker from Python, on the frames as arrays, from the dataset's first pose.
    frames = [depthnav.load_dataset_frame(KITCHEN, frame=i) for i in range(6)]
    t = depthnav.track([fr["depth"] for fr in frames], frames[0]["intrinsics"],
                       first_pose=frames[0]["camera_to_world"])
    assert t["ok"].all()
    np.testing.assert_allclose(t["poses"], f["poses"], atol=1e-9)
    truth = np.stack([fr["camera_to_world"] for fr in frames])
    assert depthnav.absolute_trajectory_rmse(t["poses"], truth) < 0.05


def test_fuse_errors_are_the_clis(tmp_path):
    need(KITCHEN)
    cases = [
        (["/nonexistent-folder"], dict(), "/nonexistent-folder"),
        ([KITCHEN, "--frames", "5:2"], dict(frames="5:2"), None),
        ([KITCHEN, "--frames", "900:"], dict(frames="900:"), None),
        ([KITCHEN, "--grid-cell", "10"], dict(grid_cell=10), None),
        ([KITCHEN, "--every", "0"], dict(every=0), None),
        ([KITCHEN, "--agent-radius", "-1"], dict(agent_radius=-1), None),
    ]
    for cli, py, _ in cases:
        r = run_cli("fuse", *cli, "-o", tmp_path / "x.json", check=False)
        assert r.returncode != 0
        message = r.stderr.strip().splitlines()[-1]
        folder = cli[0]
        with pytest.raises(ValueError) as e:
            depthnav.fuse(folder, output=tmp_path / "y.json", **py)
        said = str(e.value)  # a build keyword's error names it and the flag: "k (--k): ..."
        if " (--" in said.split(":")[0]:
            said = said[said.index("(") + 1:].replace(")", "", 1)
        assert said in message, (message, str(e.value))
    assert not (tmp_path / "y.json").exists()
    with pytest.raises(TypeError, match="unexpected keyword argument 'no_such_option'"):
        depthnav.fuse(KITCHEN, no_such_option=1)
    with pytest.raises(TypeError, match="'pose'"):
        depthnav.fuse(KITCHEN, pose=np.eye(4))


def test_map_fuser_is_fuse_on_arrays():
    need(KITCHEN)
    ref = depthnav.fuse(KITCHEN, frames="0:9", every=3)
    first = depthnav.load_dataset_frame(KITCHEN, frame=0)
    assert first["kind"] == "3dmatch" and first["depth"].dtype == np.float32
    fuser = depthnav.MapFuser(ref.fusion["up"], first["intrinsics"])
    ids = []
    for i in (0, 3, 6, 9):
        fr = depthnav.load_dataset_frame(KITCHEN, frame=i)
        st = fuser.integrate(fr["depth"], fr["camera_to_world"])
        assert st["skipped"] == "" and st["frame_planes"] > 0
        if i == 0:  # one frame is one hit per cell: under min_evidence, no surface yet
            with pytest.raises(ValueError, match="empty navmesh"):
                fuser.navmesh()
            continue
        ids.append(set(fuser.navmesh().polygon_ids.tolist()))
    nm = fuser.navmesh(rebuild=True)
    assert fuser.frames == 4 and fuser.planes == ref.fusion["planes"]
    np.testing.assert_array_equal(nm.vertices, ref.vertices)
    np.testing.assert_array_equal(nm.polygon_indices, ref.polygon_indices)
    np.testing.assert_array_equal(nm.polygon_ids, ref.polygon_ids)
    # Stable ids: most polygons of an update keep the ids they had after the frame before.
    assert all(len(a & b) > 0 for a, b in zip(ids, ids[1:]))
    assert len(ids[-1] & set(nm.polygon_ids.tolist())) == len(ids[-1])
    p = nm.path(nm.vertices[nm.polygon_indices[0]], nm.vertices[nm.polygon_indices[0]])
    assert p.found


def test_map_fuser_errors():
    with pytest.raises(ValueError, match="--up"):
        depthnav.MapFuser([0, 0, 0])
    with pytest.raises(ValueError, match="--grid-cell"):
        depthnav.MapFuser([0, 0, 1], grid_cell=5)
    fuser = depthnav.MapFuser([0, 0, 1])
    with pytest.raises(ValueError):
        fuser.integrate(np.zeros((10, 10), np.float32), np.eye(4))
    with pytest.raises(ValueError, match="pose"):
        fuser.integrate(np.zeros((480, 640), np.float32), np.ones((4, 4)))
    with pytest.raises(ValueError):
        fuser.navmesh()  # nothing fused yet


def test_load_dataset_frame_is_the_datasets():
    need(TUM)
    f = depthnav.load_dataset_frame(TUM, frame=1)
    assert f["kind"] == "tum" and f["index"] == 1 and f["depth_scale"] == 5000
    assert f["depth"].shape == (480, 640) and f["depth"].dtype == np.float32
    assert f["camera_to_world"] is None  # the pair comes without its ground truth
    assert f["intrinsics"] is None and f["up"] is None and f["up_source"] == "none"
    png = depthnav.load_depth_png(f["depth_file"], 5000)
    np.testing.assert_array_equal(f["depth"], png)
    with pytest.raises(ValueError, match="--frame"):
        depthnav.load_dataset_frame(TUM, frame=-1)
    with pytest.raises(ValueError):
        depthnav.load_dataset_frame(TUM, frame=99)
    with pytest.raises(ValueError):
        depthnav.load_dataset_frame("/nonexistent-folder")


def test_gil_released_while_fusing():
    need(KITCHEN)
    seen = releases_gil(lambda: depthnav.fuse(KITCHEN, frames="0:6", every=3))
    assert seen, "the main thread could not run while fuse ran: the GIL was held"


def test_floor_recall_scores_a_frame():
    s = depthnav.synth("table", noise=True)
    floor = depthnav.fit_floor(s["depth"], s["intrinsics"])
    assert floor.found and floor.pixels == int(floor.mask.sum()) > 10000
    # The camera's height above the synthetic floor (world z = 0) is the plane's offset, and
    # the floor's normal is world up seen from the camera.
    assert abs(floor.offset - s["camera_to_world"][2, 3]) < 0.02
    up_in_camera = s["camera_to_world"][:3, :3].T @ np.array([0.0, 0.0, 1.0])
    assert float(floor.normal @ up_in_camera) > 0.999
    nm = depthnav.build(s["depth"], s["intrinsics"])
    r = depthnav.floor_recall(nm, s["depth"], floor=floor)
    assert r["floor_pixels"] == floor.pixels and r["recall"] > 0.9
    assert r == depthnav.floor_recall(nm, s["depth"])  # the floor fitted with its defaults
    # An agent that fits nowhere near the walls covers less of the floor.
    small = depthnav.build(s["depth"], s["intrinsics"], agent_radius=0.5)
    assert depthnav.floor_recall(small, s["depth"], floor=floor)["recall"] < r["recall"]
    with pytest.raises(ValueError, match="max_distance|must"):
        depthnav.floor_recall(nm, s["depth"], floor=floor, max_distance=-1)
    with pytest.raises(ValueError):
        depthnav.fit_floor(s["depth"], s["intrinsics"], iterations=0)
