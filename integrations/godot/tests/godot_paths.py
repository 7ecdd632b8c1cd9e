#!/usr/bin/env python3
"""The Godot add-on against depthnav's own path query, headless (godot3-server).

For each navmesh (the demo scene's, a shared TUM frame's built by the CLI, the fused redkitchen),
100 pairs of points on walkable polygons are drawn (seeded: random polygon, random point inside
it, away from its edges). depthnav answers them with the library's path query (the Python
module's Navmesh.path: find_path, as `depthnav path`); Godot answers them with get_simple_path on
the navigation meshes the add-on built (tests/check_paths.gd). Checked:
  - units_per_metre = 100 (the add-on's default): Godot finds a path exactly when depthnav does,
    and every length is within [0.99, 1.01] of depthnav's (or within 1 mm of it: Godot's funnel
    and vertex grid move a path by a fraction of a millimetre, more than 1% of a 4 cm path);
  - units_per_metre = 1 (metres): reported, not checked (Godot 3 snaps vertices to a fixed 1 cm
    grid, which moves short paths by a few per cent, merges polygons smaller than that and can
    close a narrow passage's best corridor).
Also runs the demo scene until its agent reaches the goal.

    godot_paths.py --cli build/depthnav --work DIR [--godot godot3-server]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys

import numpy as np

import depthnav

HERE = os.path.dirname(os.path.abspath(__file__))
PROJECT = os.path.dirname(HERE)  # integrations/godot: the Godot project
ROOT = os.path.dirname(os.path.dirname(PROJECT))
DATA = os.path.join(ROOT, "..", "shared", "data")
PAIRS = 100


def run(cmd, env=None, timeout=120):
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, env=env,
                       timeout=timeout)
    if r.returncode != 0:
        sys.exit(f"FAILED (exit {r.returncode}): {' '.join(map(str, cmd))}\n{r.stdout}{r.stderr}")
    return r.stdout


def navmeshes(cli, work):
    """name -> navmesh JSON path: the demo scene's and those the CLI builds from shared data."""
    out = {"demo": os.path.join(PROJECT, "demo", "navmesh.json")}
    tum = os.path.join(DATA, "tum_fr1_xyz_pair")
    kitchen = os.path.join(DATA, "sevenscenes_redkitchen_f000000-000199")
    for name, folder in (("tum", tum), ("redkitchen", kitchen)):
        if not os.path.isdir(folder):
            sys.exit(f"FAILED: shared data not present: {folder}")
    out["tum"] = os.path.join(work, "tum.json")
    run([cli, "build", tum, "--frame", "0", "--agent-radius", "0.05", "-o", out["tum"],
         "--reproducible", "-q"])
    out["redkitchen"] = os.path.join(work, "redkitchen.json")
    run([cli, "fuse", kitchen, "--every", "10", "--agent-radius", "0.1", "-o",
         out["redkitchen"], "--reproducible", "-q"])
    return out


def random_points(nm, rng, count, same_mesh_as=None):
    """Points inside random walkable polygons (uniform over polygons, then over their area),
    barycentric weights of at least 5% so that no point lies on an edge. With same_mesh_as
    (points), every other one is drawn on the disjoint mesh of that point's polygon (so that
    about half the pairs are connected even on a frame of many small meshes)."""
    v, off, idx = nm.vertices.astype(np.float64), nm.polygon_offsets, nm.polygon_indices
    walk = np.flatnonzero(nm.walkable)
    polys = rng.choice(walk, size=count)
    if same_mesh_as is not None:
        comps = nm.components
        for i in range(0, count, 2):
            start = same_mesh_as[1][i]
            polys[i] = rng.choice(walk[comps[walk] == comps[start]])
    pts = []
    for p in polys:
        ring = v[idx[off[p]:off[p + 1]]]
        tris = [(ring[0], ring[k], ring[k + 1]) for k in range(1, len(ring) - 1)]
        area = np.array([np.linalg.norm(np.cross(b - a, c - a)) for a, b, c in tris])
        a, b, c = tris[rng.choice(len(tris), p=area / area.sum())]
        w = rng.dirichlet([1.0, 1.0, 1.0]) * 0.85 + 0.05
        pts.append(w[0] * a + w[1] * b + w[2] * c)
    return np.array(pts), polys


def godot_paths(godot, navmesh, pairs_file, out_file, units, home):
    env = dict(os.environ, HOME=home, DEPTHNAV_GODOT_NAVMESH=navmesh,
               DEPTHNAV_GODOT_PAIRS=pairs_file, DEPTHNAV_GODOT_OUT=out_file,
               DEPTHNAV_GODOT_UNITS=str(units))
    if os.path.exists(out_file):
        os.remove(out_file)
    run([godot, "--path", PROJECT, "-s", "res://tests/check_paths.gd"], env=env, timeout=60)
    with open(out_file) as f:
        return json.load(f)


def check(name, ref, got, units):
    """Counts of (found agree, lengths ok); a line per disagreement."""
    problems = []
    ratios = []
    for i, ((found, length), g) in enumerate(zip(ref, got["paths"])):
        if found != g["found"]:
            problems.append(f"{name} pair {i}: depthnav found={found}, Godot found={g['found']}")
            continue
        if not found or length < 1e-9:
            continue
        ratio = g["length"] / length
        ratios.append(ratio)
        # Godot's funnel and its 0.01-unit vertex grid move a path by a fraction of a millimetre:
        # on paths of a few centimetres that is more than 1%.
        if units == 100 and not 0.99 <= ratio <= 1.01 and abs(g["length"] - length) > 0.001:
            problems.append(f"{name} pair {i}: length {g['length']:.4f} m against depthnav's "
                            f"{length:.4f} m (ratio {ratio:.4f})")
    return problems, ratios


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--cli", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--godot", default="godot3-server")
    a = ap.parse_args()
    godot = shutil.which(a.godot)
    if not godot:
        print(f"SKIPPED: {a.godot} is not installed (apt-get install godot3-server; make deps "
              "installs it)")
        return 77
    work = os.path.abspath(a.work)
    shutil.rmtree(work, ignore_errors=True)
    home = os.path.join(work, "home")  # Godot writes its settings and logs under HOME
    os.makedirs(home)
    failures = []
    for name, path in navmeshes(a.cli, work).items():
        nm = depthnav.load_json(path)
        rng = np.random.default_rng(20)
        starts = random_points(nm, rng, PAIRS)
        goals = random_points(nm, rng, PAIRS, same_mesh_as=starts)[0]
        starts = starts[0]
        ref = []
        for s, g in zip(starts, goals):
            r = nm.path(s, g)
            ref.append((r.found, r.length or 0.0))
        pairs_file = os.path.join(work, f"{name}_pairs.json")
        with open(pairs_file, "w") as f:
            json.dump([[s.tolist(), g.tolist()] for s, g in zip(starts, goals)], f)
        for units in (100, 1):
            got = godot_paths(godot, path, pairs_file, os.path.join(work, f"{name}_{units}.json"),
                              units, home)
            problems, ratios = check(name, ref, got, units)
            # In metres Godot 3 rounds every vertex to 1 cm (no setting changes it): polygons
            # smaller than that merge or vanish, so that run is reported, not held to the test.
            if units == 100:
                failures += problems
            found = sum(f for f, _ in ref)
            print(f"{name} (units_per_metre {units}): {got['meshes']} meshes, {got['polygons']} "
                  f"polygons; {PAIRS - len([p for p in problems if 'found=' in p])} of {PAIRS} "
                  f"agree on found ({found} found); length ratio "
                  f"{min(ratios, default=1):.4f}..{max(ratios, default=1):.4f}")
    demo = subprocess.run([godot, "--path", PROJECT], capture_output=True, text=True, timeout=60,
                          env=dict(os.environ, HOME=home, DEPTHNAV_DEMO_QUIT="1",
                                   DEPTHNAV_DEMO_SPEED="20"))
    lines = [s for s in demo.stdout.splitlines() if s.startswith("depthnav demo")]
    print("\n".join(lines))
    if demo.returncode != 0 or "depthnav demo: the agent is at the goal" not in lines:
        failures.append(f"the demo scene did not bring its agent to the goal (exit "
                        f"{demo.returncode}): {demo.stdout[-2000:]}{demo.stderr[-2000:]}")
    for p in failures:
        print("FAILED: " + p)
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
