#!/usr/bin/env python3
"""`pip install .` and `pip wheel .` of the checkout into fresh venvs, offline (--no-index), with
the in-tree backend pointed at the already-built CMake tree (so that it links, not compiles):

 1. venv A (--system-site-packages: Debian's numpy): pip install SOURCE; import depthnav from
    outside the checkout (no PYTHONPATH): the module is the venv's and builds a frame;
 2. the installed extension is self-contained: ldd and its RPATH/RUNPATH name neither the build
    folder nor the checkout;
 3. pip wheel SOURCE (--config-settings build-dir=): a wheel of the module and its dist-info
    whose RECORD hashes hold; it installs into venv B and builds the same navmesh there.

    pip_install_check.py --source DIR --build-dir DIR --work DIR [--python /usr/bin/python3]
"""
import argparse
import base64
import csv
import glob
import hashlib
import io
import os
import shutil
import subprocess
import sys
import time
import zipfile

CHECK = r"""
import sys, depthnav
assert depthnav.__file__.startswith(sys.prefix), (depthnav.__file__, sys.prefix)
s = depthnav.synth("table", noise=True)
nm = depthnav.build(s["depth"], s["intrinsics"], s["camera_to_world"], agent_radius=0.05)
assert len(nm) > 0 and nm.path(*nm.vertices[[0, 1]]).found is not None
print(depthnav.__file__, len(nm), nm.to_json(reproducible=True).__len__())
"""


def run(cmd, **kw):
    t = time.monotonic()
    r = subprocess.run([str(c) for c in cmd], capture_output=True, text=True, **kw)
    if r.returncode != 0:
        sys.exit(f"FAILED (exit {r.returncode}): {' '.join(map(str, cmd))}\n{r.stdout}\n{r.stderr}")
    return r.stdout, time.monotonic() - t


def venv(python, path, with_pip=True):
    shutil.rmtree(path, ignore_errors=True)
    run([python, "-m", "venv", "--system-site-packages", path] + ([] if with_pip else ["--without-pip"]))
    return os.path.join(path, "bin", "python")


def check_import(py, work):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "DEPTHNAV_BUILD_DIR")}
    out, _ = run([py, "-c", CHECK], cwd=work, env=env)
    return out.split()


def check_self_contained(so, forbidden):
    ldd, _ = run(["ldd", so])
    dyn, _ = run(["readelf", "-d", so])
    for text, what in ((ldd, "ldd"), (dyn, "readelf -d")):
        for line in text.splitlines():
            if "not found" in line or any(f in line for f in forbidden):
                sys.exit(f"FAILED: {so}: {what} names the build or source tree: {line.strip()}")


def check_wheel(path):
    with zipfile.ZipFile(path) as z:
        names = set(z.namelist())
        record = [n for n in names if n.endswith(".dist-info/RECORD")]
        assert len(record) == 1, names
        rows = list(csv.reader(io.StringIO(z.read(record[0]).decode())))
        assert {r[0] for r in rows} == names, (sorted(names), rows)
        for name, digest, size in rows:
            if name == record[0]:
                continue
            data = z.read(name)
            want = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
            assert digest == "sha256=" + want and int(size) == len(data), name
        so = [n for n in names if n.endswith(".so")]
        assert len(so) == 1 and "/" not in so[0], names
        meta = z.read(record[0].replace("RECORD", "METADATA")).decode()
        assert "Name: depthnav" in meta and "Requires-Dist: numpy" in meta, meta[:300]


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--source", required=True)
    ap.add_argument("--build-dir", required=True)
    ap.add_argument("--work", required=True)
    ap.add_argument("--python", default=sys.executable)
    a = ap.parse_args()
    source, build, work = map(os.path.abspath, (a.source, a.build_dir, a.work))
    shutil.rmtree(work, ignore_errors=True)
    os.makedirs(work)
    pip_env = dict(os.environ, DEPTHNAV_BUILD_DIR=build, PIP_DISABLE_PIP_VERSION_CHECK="1")
    pip_env.pop("PYTHONPATH", None)
    flags = ["--no-index", "--no-cache-dir", "-q"]

    py_a = venv(a.python, os.path.join(work, "a"))
    _, t_install = run([py_a, "-m", "pip", "install", *flags, source], env=pip_env, cwd=work)
    module_a, polys_a, json_a = check_import(py_a, work)
    check_self_contained(module_a, [build, source])

    dist = os.path.join(work, "dist")
    pip_env.pop("DEPTHNAV_BUILD_DIR")  # the config setting this time
    _, t_wheel = run([py_a, "-m", "pip", "wheel", *flags, "--no-deps", "-w", dist,
                      "--config-settings", f"build-dir={build}", source], env=pip_env, cwd=work)
    wheels = glob.glob(os.path.join(dist, "depthnav-*.whl"))
    assert len(wheels) == 1, wheels
    check_wheel(wheels[0])
    # venv B without a pip of its own (seconds less): the first venv's pip installs into it.
    py_b = venv(a.python, os.path.join(work, "b"), with_pip=False)
    run([py_a, "-m", "pip", "--python", py_b, "install", *flags, wheels[0]], env=pip_env, cwd=work)
    module_b, polys_b, json_b = check_import(py_b, work)
    assert module_b != module_a and (polys_b, json_b) == (polys_a, json_a)
    print(f"pip install (build dir reused) {t_install:.1f} s, pip wheel {t_wheel:.1f} s, wheel "
          f"{os.path.getsize(wheels[0]) / 1e6:.2f} MB: {os.path.basename(wheels[0])}; "
          f"{polys_a} polygons in both venvs")


if __name__ == "__main__":
    main()
