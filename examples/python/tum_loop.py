#!/usr/bin/env python3
"""Build a navmesh per frame of a TUM RGB-D folder with one depthnav.FrameBuilder.

    python3 tum_loop.py /work/shared/data/tum_fr1_xyz_pair --camera fr1
    python3 tum_loop.py                          # 10 synthetic frames instead

Reads the folder's depth.txt ("timestamp depth/NAME.png" lines; depth PNGs at 5000 units per
metre) and prints, per frame, the polygon and disjoint-mesh counts, the walkable area, the build
time the library measured and the wall time of the Python call.
"""
import argparse
import os
import time

import numpy as np

import depthnav


def tum_frames(folder, depth_scale):
    with open(os.path.join(folder, "depth.txt")) as f:
        for line in f:
            if line.startswith("#") or not line.strip():
                continue
            stamp, name = line.split()[:2]
            yield float(stamp), depthnav.load_depth_png(os.path.join(folder, name), depth_scale)


def synthetic_frames(count):
    for i in range(count):
        frame = depthnav.synth("table", noise=True, seed=i + 1, yaw=2.0 * i - 10.0)
        yield i / 30.0, frame["depth"]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("folder", nargs="?", help="TUM RGB-D folder (default: synthetic frames)")
    ap.add_argument("--camera", default="fr1", help="intrinsics preset of the TUM folder")
    ap.add_argument("--depth-scale", type=float, default=5000.0, help="PNG units per metre")
    ap.add_argument("--agent-radius", type=float, default=0.05, help="[m]")
    args = ap.parse_args()

    if args.folder:
        frames, camera = tum_frames(args.folder, args.depth_scale), args.camera
    else:
        frames, camera = synthetic_frames(10), "kinect"
    builder = depthnav.FrameBuilder()
    walls = []
    for i, (stamp, depth) in enumerate(frames):
        t = time.perf_counter()
        nm = builder.build(depth, camera=camera, agent_radius=args.agent_radius)
        wall = (time.perf_counter() - t) * 1000
        walls.append(wall)
        area = float(nm.areas[nm.walkable].sum())
        print(f"frame {i} (t = {stamp:.6f}): {len(nm)} polygons, {nm.component_count} disjoint "
              f"meshes, walkable {area:.3f} m^2, {len(nm.graph['nodes'])} graph nodes, build "
              f"{nm.stats['stage_ms']['build']:.1f} ms, Python call {wall:.1f} ms")
    if walls:
        print(f"{len(walls)} frames, median Python call {np.median(walls):.1f} ms")


if __name__ == "__main__":
    main()
