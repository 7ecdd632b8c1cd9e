#!/usr/bin/env python3
"""Fuse the shared 7-Scenes redkitchen sequence into one navmesh and plot its walkable polygons
from above (a top view across the measured world up), one colour per disjoint mesh.

    python3 examples/python/fuse_redkitchen.py -o redkitchen.png [--every 5] [--frames 0:199]
"""
import argparse
import os

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.collections import PolyCollection  # noqa: E402

import depthnav  # noqa: E402

HERE = os.path.dirname(os.path.abspath(__file__))
KITCHEN = os.path.join(HERE, "..", "..", "..", "shared", "data",
                       "sevenscenes_redkitchen_f000000-000199")

ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
ap.add_argument("folder", nargs="?", default=os.path.normpath(KITCHEN))
ap.add_argument("-o", "--output", default="redkitchen.png")
ap.add_argument("--frames", default="")
ap.add_argument("--every", type=int, default=5)
a = ap.parse_args()

nm = depthnav.fuse(a.folder, frames=a.frames, every=a.every, agent_radius=0.1)

# Two ground axes across up; each walkable polygon drawn in them.
up = nm.fusion["up"]
ex = np.cross(up, [1.0, 0, 0] if abs(up[0]) < 0.9 else [0, 1.0, 0])
ex /= np.linalg.norm(ex)
ey = np.cross(up, ex)
ground = nm.vertices @ np.stack([ex, ey], axis=1)
walk = np.flatnonzero(nm.walkable)
off, idx = nm.polygon_offsets, nm.polygon_indices
polys = [ground[idx[off[p]:off[p + 1]]] for p in walk]
colours = plt.cm.tab20(nm.components[walk] % 20)

fig, ax = plt.subplots(figsize=(8, 8))
ax.add_collection(PolyCollection(polys, facecolors=colours, edgecolors="k", linewidths=0.2))
ax.autoscale()
ax.set_aspect("equal")
ax.set_xlabel("m")
ax.set_title(f"{nm.fusion['integrated']} frames fused: {len(walk)} walkable polygons, "
             f"{nm.areas[walk].sum():.2f} m^2")
fig.savefig(a.output, dpi=100, bbox_inches="tight")
print(f"{nm}; wrote {a.output}")
