"""Shared fixtures: the CLI, a noisy synthetic table frame written by `depthnav synth`, and the
CLI's navmesh JSON of it (the references the module's outputs are compared with)."""
import json
import os
import shutil
import subprocess
import sys
import threading

import numpy as np
import pytest

import depthnav


def cli_path():
    path = os.environ.get("DEPTHNAV_CLI") or shutil.which("depthnav")
    if not path:
        pytest.skip("the depthnav CLI is needed (set DEPTHNAV_CLI)")
    return path


def releases_gil(call):
    """Runs call() on a worker thread with a 60 s switch interval, so that the main thread only
    runs when the worker releases the GIL; True if the main thread saw the call in progress."""
    state = {"running": False}

    def work():
        state["running"] = True
        call()
        state["running"] = False

    old = sys.getswitchinterval()
    sys.setswitchinterval(60.0)
    try:
        t = threading.Thread(target=work)
        t.start()
        seen = state["running"]  # runs once the worker gives up the GIL
        t.join()
    finally:
        sys.setswitchinterval(old)
    return seen


def run_cli(*args, check=True):
    """Runs the CLI; returns the CompletedProcess (stdout/stderr as text)."""
    r = subprocess.run([cli_path(), *map(str, args)], capture_output=True, text=True)
    if check and r.returncode != 0:
        raise AssertionError(f"depthnav {' '.join(map(str, args))}: exit {r.returncode}: {r.stderr}")
    return r


# Options of the "agent" run, as the CLI spells them and as Python keywords.
AGENT_CLI = ["--agent-radius", "0.05", "--agent-height", "1.0", "--step-height", "0.05",
             "--max-slope", "40", "--cell-size-px", "8", "--plane-noise", "2.5",
             "--components", "edge", "--min-component-area", "0.002", "--fx", "530"]
AGENT_PY = dict(agent_radius=0.05, agent_height=1.0, step_height=0.05, max_slope=40,
                cell_size_px=8, plane_noise=2.5, components="edge", min_component_area=0.002,
                fx=530)


@pytest.fixture(scope="session")
def frame(tmp_path_factory):
    """A noisy 640x480 table frame from the CLI, its ground truth and the CLI's builds."""
    d = tmp_path_factory.mktemp("frame")
    png, gt = d / "table.png", d / "table_gt.json"
    run_cli("synth", "table", "-o", png, "--noise", "--ground-truth", gt)
    plain = d / "cli_plain.json"
    run_cli("build", png, "-o", plain, "--reproducible", "-q")
    agent = d / "cli_agent.json"
    outs = {ext: d / f"cli_agent.{ext}" for ext in ("obj", "ply", "glb", "bin", "txt", "graphml", "dot")}
    run_cli("build", png, "-o", agent, "--reproducible", "-q", "--pose", gt, *AGENT_CLI,
            "--obj", outs["obj"], "--ply", outs["ply"], "--glb", outs["glb"],
            "--detour", outs["bin"], "--adjacency", outs["txt"], "--graphml", outs["graphml"],
            "--dot", outs["dot"])
    pose = np.array(json.loads(gt.read_text())["camera_to_world"], dtype=np.float64)
    return dict(dir=d, png=str(png), gt=str(gt), pose=pose, plain=plain, agent=agent, outs=outs,
                depth=depthnav.load_depth_png(str(png), 1000.0))
