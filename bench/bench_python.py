#!/usr/bin/env python3
"""The Python call against the C++ build time, on the same 640x480 frame (issue 11: within 5%).

    PYTHONPATH=build/python/module /usr/bin/python3 bench/bench_python.py [--runs 50]

One noisy synthetic table frame (as `depthnav synth table --noise` writes it: uint16 mm), the
agent (radius 0.05 m, height 1.0 m, step 0.05 m, slope 45 deg). Two warm FrameBuilders, builds
interleaved A/B:
  python: wall time of FrameBuilder.build from Python (argument and array conversion, the
          build with the GIL released, copying the result into the Navmesh it returns);
  c++:    FrameBuilder::build(depth, config) alone, timed in C++ around the call
          (FrameBuilder._time_cpp_build: the same conversion first, untimed).
Prints the medians and their ratio; --cli DEPTHNAV also prints `depthnav build --repeat N`'s
stage_ms.build (the median of the stage times, without what lies between them).
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time

import numpy as np

import depthnav

AGENT = dict(agent_radius=0.05, agent_height=1.0, step_height=0.05, max_slope=45)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=50, help="builds per side (after 3 warm-ups)")
    ap.add_argument("--dtype", choices=["uint16", "float32"], default="uint16")
    ap.add_argument("--cli", help="the depthnav CLI, for its --repeat figure too")
    ap.add_argument("--json", help="write the figures here")
    args = ap.parse_args()

    frame = depthnav.synth("table", noise=True)
    mm = np.round(frame["depth"].astype(np.float64) * 1000).astype(np.uint16)
    depth = mm if args.dtype == "uint16" else (mm * np.float32(0.001)).astype(np.float32)
    py_builder, cpp_builder = depthnav.FrameBuilder(), depthnav.FrameBuilder()
    for _ in range(3):
        py_builder.build(depth, **AGENT)
        cpp_builder._time_cpp_build(depth, **AGENT)
    py_ms, cpp_ms, stage_ms = [], [], []
    for i in range(args.runs):
        order = (0, 1) if i % 2 == 0 else (1, 0)
        for side in order:
            if side == 0:
                t = time.perf_counter()
                nm = py_builder.build(depth, **AGENT)
                py_ms.append((time.perf_counter() - t) * 1000)
                stage_ms.append(nm.stats["stage_ms"]["build"])
            else:
                cpp_ms.append(cpp_builder._time_cpp_build(depth, **AGENT))
    py, cpp = statistics.median(py_ms), statistics.median(cpp_ms)
    out = {"frame": "synthetic table, noisy, 640x480, " + args.dtype, "agent": AGENT,
           "runs": args.runs, "python_ms": py, "cpp_ms": cpp, "ratio": py / cpp,
           "overhead_ms": py - cpp, "stage_sum_ms": statistics.median(stage_ms),
           "polygons": len(nm)}
    print(f"{out['frame']}, {len(nm)} polygons, {args.runs} warm builds per side, interleaved")
    print(f"  python FrameBuilder.build   median {py:8.3f} ms")
    print(f"  c++    FrameBuilder::build  median {cpp:8.3f} ms")
    print(f"  (library stage sum          median {out['stage_sum_ms']:8.3f} ms)")
    if args.cli:
        with tempfile.TemporaryDirectory() as d:
            png, js = os.path.join(d, "f.png"), os.path.join(d, "f.json")
            subprocess.run([args.cli, "synth", "table", "--noise", "-o", png], check=True,
                           capture_output=True)
            subprocess.run([args.cli, "build", png, "-o", js, "-q", "--repeat",
                            str(args.runs + 1), "--agent-radius", "0.05", "--agent-height",
                            "1.0", "--step-height", "0.05", "--max-slope", "45"], check=True)
            with open(js) as f:
                out["cli_repeat_stage_ms"] = json.load(f)["stats"]["stage_ms"]["build"]
        print(f"  (depthnav build --repeat    median {out['cli_repeat_stage_ms']:8.3f} ms, "
              "stage sum)")
    verdict = "within" if out["ratio"] <= 1.05 else "NOT within"
    print(f"  ratio python / c++ = {out['ratio']:.4f} (overhead {out['overhead_ms']:.3f} ms): "
          f"{verdict} 5%")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
    return 0 if out["ratio"] <= 1.05 else 1


if __name__ == "__main__":
    sys.exit(main())
