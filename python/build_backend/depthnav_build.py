"""depthnav's PEP 517 / PEP 660 build backend: `pip install .`, `pip wheel .` and
`pip install -e .` drive the project's own CMake build, with nothing to download.

Why not scikit-build-core: it is not packaged in Debian 12, and the machines this project is built
and tested on reach Debian's archive but not PyPI, so a build-system that requires anything from
PyPI cannot install offline. This backend needs only the standard library, CMake and the Debian
packages of `make deps`. pyproject.toml keeps scikit-build-core's layout ([tool.scikit-build]
build-dir, the version read from CMakeLists.txt by a regex), so that it can be swapped in.

What it does: configures the project (Release; no tests, no benchmarks; the module for the base
interpreter of the running one, whose numpy CMake's FindPython needs), builds the CMake target
depthnav_python only (libdepthnav is linked statically into the module, so the wheel holds one
self-contained extension), and zips it with its dist-info (METADATA, WHEEL, RECORD with sha256).

Settings (`pip ... --config-settings KEY=VALUE`, or the environment):
    build-dir   (DEPTHNAV_BUILD_DIR)   an existing or new CMake build folder to configure and build
                                       in (kept); default: a fresh temporary folder. An already
                                       configured folder is built as it is (no reconfigure): the
                                       test in `make test` points it at the build tree, seconds.
    build-type  (DEPTHNAV_BUILD_TYPE)  CMAKE_BUILD_TYPE of a new folder (default Release)
    jobs        (DEPTHNAV_BUILD_JOBS)  parallel compile jobs (default: the CPU count)
"""
import base64
import hashlib
import io
import os
import re
import shutil
import subprocess
import sys
import sysconfig
import tarfile
import tempfile
import time
import zipfile

ROOT = os.path.abspath(os.path.join(os.path.dirname(__file__), "..", ".."))
TARGET = "depthnav_python"
MODULE_DIR = os.path.join("python", "module")  # LIBRARY_OUTPUT_DIRECTORY in the build folder


class BuildError(RuntimeError):
    pass


# ---- pyproject.toml and the version ----

def _pyproject():
    path = os.path.join(ROOT, "pyproject.toml")
    with open(path, "rb") as f:
        data = f.read()
    try:
        import tomllib  # Python 3.11+
    except ImportError:
        return _mini_toml(data.decode())
    return tomllib.loads(data.decode())


def _mini_toml(text):
    """The subset of TOML pyproject.toml uses (tables, strings, string arrays), for Python < 3.11."""
    out, table = {}, None
    for line in text.splitlines():
        line = line.split(" #")[0].strip()
        if not line or line.startswith("#"):
            continue
        m = re.fullmatch(r"\[([\w.\-]+)\]", line)
        if m:
            table = out
            for key in m.group(1).split("."):
                table = table.setdefault(key, {})
            continue
        key, _, value = (s.strip() for s in line.partition("="))
        if value.startswith("["):
            table[key] = re.findall(r'"([^"]*)"', value)
        else:
            table[key] = value.strip('"')
    return out


def _version(project):
    if "version" in project:
        return project["version"]
    rule = _pyproject().get("tool", {}).get("scikit-build", {}).get("metadata", {})
    rule = rule.get("version", {})
    with open(os.path.join(ROOT, rule.get("input", "CMakeLists.txt"))) as f:
        m = re.search(rule.get("regex", r"VERSION\s+(?P<value>[0-9.]+)"), f.read())
    if not m:
        raise BuildError("depthnav build: no version found in " + rule.get("input", "CMakeLists.txt"))
    return m.group("value")


def _metadata():
    project = _pyproject()["project"]
    name, version = project["name"], _version(project)
    lines = ["Metadata-Version: 2.1", f"Name: {name}", f"Version: {version}"]
    if "description" in project:
        lines.append(f"Summary: {project['description']}")
    if "requires-python" in project:
        lines.append(f"Requires-Python: {project['requires-python']}")
    for dep in project.get("dependencies", []):
        lines.append(f"Requires-Dist: {dep}")
    lic = project.get("license")
    if isinstance(lic, dict) and "text" in lic:
        lines.append(f"License: {lic['text']}")
    readme = project.get("readme")
    body = ""
    if isinstance(readme, str) and os.path.exists(os.path.join(ROOT, readme)):
        lines.append("Description-Content-Type: text/markdown")
        with open(os.path.join(ROOT, readme), encoding="utf-8") as f:
            body = "\n" + f.read()
    return name, version, "\n".join(lines) + "\n" + body


# ---- CMake ----

def _setting(config_settings, key, env):
    """--config-settings KEY=..., else the environment, else pyproject's [tool.scikit-build]."""
    value = (config_settings or {}).get(key)
    if value is None:
        value = os.environ.get(env)
    if value is None:
        tool = _pyproject().get("tool", {}).get("scikit-build", {})
        value = {"build-dir": tool.get("build-dir"),
                 "build-type": tool.get("cmake", {}).get("build-type")}.get(key)
    return value or None


def _base_python():
    """The interpreter CMake builds for: the venv's base (same version and ABI), which has
    Debian's numpy; pip's isolated build environment hides it from the venv's own."""
    base = getattr(sys, "_base_executable", None) or sys.executable
    return os.path.realpath(base)


def _run(cmd, what):
    """Runs CMake outside pip's isolation: its PYTHONPATH (a sitecustomize that hides the
    system's site-packages) would hide numpy from the interpreter FindPython runs."""
    print("depthnav build: " + " ".join(cmd), file=sys.stderr, flush=True)
    env = {k: v for k, v in os.environ.items()
           if k not in ("PYTHONPATH", "PYTHONNOUSERSITE", "PYTHONHOME", "PYTHONSTARTUP")}
    r = subprocess.run(cmd, stdout=sys.stderr, env=env)
    if r.returncode != 0:
        raise BuildError(f"depthnav build: {what} failed (exit {r.returncode}): {' '.join(cmd)}")


def _build_module(config_settings, build_dir=None):
    """Configures (a new folder) and builds the module; returns its path."""
    if shutil.which("cmake") is None:
        raise BuildError("depthnav build: cmake not found (sudo apt-get install cmake; make deps "
                         "installs every package the build needs)")
    build_dir = build_dir or _setting(config_settings, "build-dir", "DEPTHNAV_BUILD_DIR")
    jobs = _setting(config_settings, "jobs", "DEPTHNAV_BUILD_JOBS") or str(os.cpu_count() or 2)
    if not jobs.isdigit() or int(jobs) < 1:
        raise BuildError(f"depthnav build: jobs: expected a positive integer, got {jobs!r}")
    build_dir = os.path.abspath(build_dir)
    cache = os.path.join(build_dir, "CMakeCache.txt")
    if os.path.exists(cache):  # a folder of another checkout would build that one's sources
        with open(cache, errors="replace") as f:
            home = re.search(r"^CMAKE_HOME_DIRECTORY:INTERNAL=(.*)$", f.read(), re.M)
        if home and os.path.realpath(home.group(1)) != os.path.realpath(ROOT):
            raise BuildError(f"depthnav build: build-dir {build_dir} is the build folder of "
                             f"{home.group(1)}, not of {ROOT}")
    else:
        build_type = _setting(config_settings, "build-type", "DEPTHNAV_BUILD_TYPE") or "Release"
        cmd = ["cmake", "-S", ROOT, "-B", build_dir, f"-DCMAKE_BUILD_TYPE={build_type}",
               f"-DPython3_EXECUTABLE={_base_python()}", "-DDEPTHNAV_BUILD_TESTS=OFF",
               "-DDEPTHNAV_BUILD_BENCH=OFF", "-DDEPTHNAV_WITH_OPEN3D=OFF",
               "-DDEPTHNAV_BUILD_PYTHON=ON"]
        if shutil.which("ccache"):
            cmd.append("-DCMAKE_CXX_COMPILER_LAUNCHER=ccache")
        _run(cmd, "CMake configure")
    _run(["cmake", "--build", build_dir, "--target", TARGET, "-j", jobs], "CMake build")
    suffix = sysconfig.get_config_var("EXT_SUFFIX")
    module = os.path.join(build_dir, MODULE_DIR, "depthnav" + suffix)
    if not os.path.exists(module):
        found = os.listdir(os.path.join(build_dir, MODULE_DIR))
        raise BuildError(f"depthnav build: {module} was not built (the build folder has {found}; "
                         f"was it configured for another Python than {sys.version.split()[0]}?)")
    return module


# ---- wheels ----

def _tag():
    impl = {"cpython": "cp"}.get(sys.implementation.name, sys.implementation.name[:2])
    py = f"{impl}{sys.version_info.major}{sys.version_info.minor}"
    plat = sysconfig.get_platform().replace("-", "_").replace(".", "_")
    return f"{py}-{py}-{plat}"


def _record_line(arcname, data):
    digest = base64.urlsafe_b64encode(hashlib.sha256(data).digest()).rstrip(b"=").decode()
    return f"{arcname},sha256={digest},{len(data)}"


def _dist_info():
    """The dist-info directory's name and files (no RECORD)."""
    name, version, metadata = _metadata()
    info = f"{name}-{version}.dist-info"
    wheel_text = ("Wheel-Version: 1.0\nGenerator: depthnav_build\nRoot-Is-Purelib: false\n"
                  f"Tag: {_tag()}\n")
    return info, [(f"{info}/METADATA", metadata.encode()), (f"{info}/WHEEL", wheel_text.encode()),
                  (f"{info}/top_level.txt", b"depthnav\n")]


def _write_wheel(wheel_directory, files):
    """files: (arcname, bytes) of the wheel's content; adds the dist-info. Returns the name."""
    name, version, _ = _metadata()
    tag = _tag()
    dist = f"{name}-{version}"
    info, info_files = _dist_info()
    files = list(files) + info_files
    record = [_record_line(a, d) for a, d in files] + [f"{info}/RECORD,,"]
    files.append((f"{info}/RECORD", ("\n".join(record) + "\n").encode()))
    filename = f"{dist}-{tag}.whl"
    os.makedirs(wheel_directory, exist_ok=True)
    path = os.path.join(wheel_directory, filename)
    with zipfile.ZipFile(path + ".tmp", "w", zipfile.ZIP_DEFLATED) as z:
        for arcname, data in files:
            zi = zipfile.ZipInfo(arcname, date_time=(2020, 1, 1, 0, 0, 0))
            zi.external_attr = (0o755 if arcname.endswith(".so") else 0o644) << 16
            zi.compress_type = zipfile.ZIP_DEFLATED
            z.writestr(zi, data)
    os.replace(path + ".tmp", path)
    return filename


def get_requires_for_build_wheel(config_settings=None):
    return []


def get_requires_for_build_editable(config_settings=None):
    return []


def get_requires_for_build_sdist(config_settings=None):
    return []


def prepare_metadata_for_build_wheel(metadata_directory, config_settings=None):
    """The dist-info without building (else pip builds the wheel twice)."""
    info, files = _dist_info()
    for arcname, data in files:
        path = os.path.join(metadata_directory, arcname)
        os.makedirs(os.path.dirname(path), exist_ok=True)
        with open(path, "wb") as f:
            f.write(data)
    return info


prepare_metadata_for_build_editable = prepare_metadata_for_build_wheel


def build_wheel(wheel_directory, config_settings=None, metadata_directory=None):
    t0 = time.monotonic()
    given = _setting(config_settings, "build-dir", "DEPTHNAV_BUILD_DIR")
    with tempfile.TemporaryDirectory(prefix="depthnav-build-") as tmp:
        module = _build_module(config_settings, given or tmp)
        with open(module, "rb") as f:
            data = f.read()
    name = _write_wheel(wheel_directory, [(os.path.basename(module), data)])
    print(f"depthnav build: {name} ({len(data) / 1e6:.1f} MB module) in "
          f"{time.monotonic() - t0:.1f} s", file=sys.stderr)
    return name


def build_editable(wheel_directory, config_settings=None, metadata_directory=None):
    """PEP 660: the module is built in a kept folder (build-dir, default build/pip-editable in
    the checkout) and a .pth puts that folder on sys.path; rebuild with `cmake --build DIR
    --target depthnav_python` (or pip install -e . again) after a change."""
    build_dir = _setting(config_settings, "build-dir", "DEPTHNAV_BUILD_DIR") or os.path.join(
        ROOT, "build", "pip-editable")
    module = _build_module(config_settings, build_dir)
    pth = (os.path.dirname(module) + "\n").encode()
    return _write_wheel(wheel_directory, [("depthnav_editable.pth", pth)])


def _source_files():
    try:
        out = subprocess.run(["git", "-C", ROOT, "ls-files", "-z", "--cached", "--others", "--exclude-standard"], capture_output=True,
                             check=True).stdout
    except (OSError, subprocess.CalledProcessError):
        raise BuildError("depthnav build: an sdist is made from a git checkout (git ls-files "
                         "lists its files); this folder is none") from None
    return sorted(p for p in out.decode().split("\0") if p and os.path.isfile(os.path.join(ROOT, p)))


def build_sdist(sdist_directory, config_settings=None):
    name, version, metadata = _metadata()
    base = f"{name}-{version}"
    filename = f"{base}.tar.gz"
    os.makedirs(sdist_directory, exist_ok=True)
    path = os.path.join(sdist_directory, filename)
    with tarfile.open(path + ".tmp", "w:gz", format=tarfile.PAX_FORMAT) as tar:
        def add(arcname, data, mode=0o644):
            ti = tarfile.TarInfo(f"{base}/{arcname}")
            ti.size, ti.mode, ti.mtime = len(data), mode, 0
            tar.addfile(ti, io.BytesIO(data))
        for rel in _source_files():
            full = os.path.join(ROOT, rel)
            with open(full, "rb") as f:
                add(rel, f.read(), 0o755 if os.access(full, os.X_OK) else 0o644)
        add("PKG-INFO", metadata.encode())
    os.replace(path + ".tmp", path)
    return filename
