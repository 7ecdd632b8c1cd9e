#!/usr/bin/env python3
"""Build a navmesh from one depth frame and draw it over the depth image, with a path.

    python3 plot_navmesh.py                      # a synthetic noisy table frame
    python3 plot_navmesh.py /work/shared/data/tum_fr1_xyz_pair/depth/1305031102.160407.png \
        --depth-scale 5000 --camera fr1 -o navmesh.png

The navmesh is built in the camera frame (no pose), so its vertices project straight back into
the image with the intrinsics: u = fx x / z + cx, v = fy y / z + cy. Walkable polygons are filled,
one colour per disjoint mesh; the others are outlined in grey. The path joins the two walkable
points farthest apart on the largest disjoint mesh.
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import depthnav  # noqa: E402


def project(points, k):
    """Camera-frame points (n, 3) -> pixel coordinates (n, 2)."""
    z = points[:, 2]
    return np.stack([k.fx * points[:, 0] / z + k.cx, k.fy * points[:, 1] / z + k.cy], axis=1)


def far_apart_points(nm):
    """Two polygon centres of the largest walkable disjoint mesh that lie far apart."""
    walk = np.flatnonzero(nm.walkable)
    if walk.size == 0:
        return None
    comps = nm.components[walk]
    areas = np.bincount(comps, weights=nm.areas[walk])
    polys = walk[comps == areas.argmax()]
    v, off, idx = nm.vertices, nm.polygon_offsets, nm.polygon_indices
    centres = np.array([v[idx[off[p]:off[p + 1]]].mean(axis=0) for p in polys])
    a = np.argmax(np.linalg.norm(centres - centres.mean(axis=0), axis=1))
    b = np.argmax(np.linalg.norm(centres - centres[a], axis=1))
    return centres[a], centres[b]


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("depth", nargs="?", help="16-bit depth PNG (default: a synthetic frame)")
    ap.add_argument("--depth-scale", type=float, default=1000.0, help="PNG units per metre")
    ap.add_argument("--camera", default=None, help="intrinsics preset (fr1, kinect, ...)")
    ap.add_argument("-o", "--output", default="navmesh.png", help="picture to write (PNG)")
    args = ap.parse_args()

    if args.depth:
        depth = depthnav.load_depth_png(args.depth, args.depth_scale)
        source = os.path.basename(args.depth)
        intrinsics = depthnav.camera_preset(args.camera) if args.camera else None
    else:
        frame = depthnav.synth("table", noise=True)
        depth, intrinsics, source = frame["depth"], frame["intrinsics"], "synthetic table"
    nm = depthnav.build(depth, intrinsics, agent_radius=0.05, step_height=0.02)
    k = nm.intrinsics
    stats = nm.stats
    print(f"{source}: {len(nm)} polygons, {nm.component_count} disjoint meshes, "
          f"{int(nm.walkable.sum())} walkable, up {nm.up_source}, "
          f"build {stats['stage_ms']['build']:.1f} ms")

    fig, ax = plt.subplots(figsize=(6.4, 4.8), dpi=100)
    shown = np.where(depth > 0, depth, np.nan)
    ax.imshow(shown, cmap="Greys", vmin=np.nanpercentile(shown, 1),
              vmax=np.nanpercentile(shown, 99))
    uv = project(nm.vertices, k)
    off, idx = nm.polygon_offsets, nm.polygon_indices
    rings = [uv[idx[off[p]:off[p + 1]]] for p in range(len(nm))]
    walk = nm.walkable
    colours = plt.get_cmap("tab10")(nm.components % 10)
    colours[:, 3] = 0.55
    ax.add_collection(PolyCollection([r for r, w in zip(rings, walk) if w],
                                     facecolors=colours[walk], edgecolors="k", linewidths=0.2))
    ax.add_collection(PolyCollection([r for r, w in zip(rings, walk) if not w],
                                     facecolors="none", edgecolors="0.6", linewidths=0.3))
    ends = far_apart_points(nm)
    if ends is not None:
        path = nm.path(*ends)
        if path.found:
            p = project(path.points, k)
            ax.plot(p[:, 0], p[:, 1], "-", color="crimson", lw=2.2)
            ax.plot(p[[0, -1], 0], p[[0, -1], 1], "o", color="crimson", ms=6)
            print(f"path: {path.length:.3f} m, {len(path.points)} points")
    ax.set_xlim(0, k.width)
    ax.set_ylim(k.height, 0)
    ax.set_axis_off()
    ax.set_title(f"{source}: {int(walk.sum())} walkable polygons, "
                 f"{nm.component_count} disjoint meshes", fontsize=9)
    fig.tight_layout(pad=0.2)
    out_dir = os.path.dirname(os.path.abspath(args.output))
    os.makedirs(out_dir, exist_ok=True)
    fig.savefig(args.output)
    print(f"wrote {args.output}")


if __name__ == "__main__":
    main()
