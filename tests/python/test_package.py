"""The installed package: the wheel scripts/setup builds (BUILD/dist) installs into a fresh venv,
and `import ararat` works from any folder there and in the project venv. (The full
`pip install .` from source, which compiles everything again, is scripts/test_pip_install.)"""
import glob
import json
import os
import re
import subprocess
import sys
import venv

import pytest

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
BUILD = os.path.abspath(os.environ.get("ARARAT_BUILD_DIR", os.path.join(SRC, "build")))
WHEELS = sorted(glob.glob(os.path.join(BUILD, "dist", "ararat-*.whl")))
PLANE = os.path.join(SRC, "data", "examples", "plane", "job.toml")
needs_wheel = pytest.mark.skipif(not WHEELS, reason=f"no wheel in {BUILD}/dist (scripts/setup builds it)")

# Run from another folder, without PYTHONPATH (ctest points it at the build tree): what a user gets.
PROBE = r"""
import importlib.metadata, json, sys, ararat
job = ararat.Job.from_toml(sys.argv[1], set={"sampling.rays_per_view": 100})
res = ararat.render(job, progress=False)
print(json.dumps({"file": ararat.__file__, "version": ararat.__version__,
                  "dist_version": importlib.metadata.version("ararat"),
                  "brf": res.brf.tolist()}))
"""


def _header_version():
    with open(os.path.join(SRC, "libararat", "include", "ararat", "core", "version.hpp")) as f:
        return re.search(r'kVersion = "([0-9.]+)"', f.read()).group(1)


def _probe(python, cwd):
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    r = subprocess.run([python, "-c", PROBE, PLANE], cwd=cwd, env=env, capture_output=True, text=True, timeout=300)
    assert r.returncode == 0, r.stderr
    return json.loads(r.stdout.strip().splitlines()[-1])


@needs_wheel
def test_wheel_installs_into_a_fresh_venv_and_imports_from_anywhere(tmp_path):
    env_dir = tmp_path / "venv"
    venv.EnvBuilder(with_pip=True).create(env_dir)
    python = str(env_dir / "bin" / "python")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    r = subprocess.run([python, "-m", "pip", "install", "--disable-pip-version-check", "-q", WHEELS[-1]],
                       env=env, capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stdout + r.stderr
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    got = _probe(python, elsewhere)
    assert got["file"].startswith(str(env_dir)), got["file"]  # the venv's copy, not the build tree
    assert got["version"] == got["dist_version"] == _header_version()
    assert all(abs(b - 0.3) < 1e-5 for row in got["brf"] for b in row)


@needs_wheel
def test_the_project_venv_has_the_package(tmp_path):
    # scripts/setup installs the wheel into the venv that runs these tests
    got = _probe(sys.executable, tmp_path)
    assert got["file"].startswith(sys.prefix), got["file"]
    assert got["version"] == got["dist_version"] == _header_version()
