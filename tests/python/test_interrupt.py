"""`ararat render` stopped by SIGINT or SIGTERM: it ends within a second, exits 130 / 143, writes
no results file, or with --partial writes what was finished, marked "partial": true."""
import json
import os
import signal
import subprocess
import time

import pytest

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
BIN = os.environ.get("ARARAT_BIN", os.path.join(SRC, "build", "bin", "ararat"))
CANOPY = os.path.join(SRC, "data", "examples", "canopy", "job.toml")

pytestmark = pytest.mark.skipif(not os.path.exists(BIN), reason="the ararat program is not built")


def start(out, *extra):
    return subprocess.Popen([BIN, "render", CANOPY, "--set", "sampling.rays_per_view=4294967296", "-o", str(out),
                             "--threads", "2", *extra], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


@pytest.mark.parametrize("sig,code", [(signal.SIGINT, 130), (signal.SIGTERM, 143)])
def test_a_signal_stops_the_render_and_writes_nothing(tmp_path, sig, code):
    out = tmp_path / "r.json"
    p = start(out)
    time.sleep(1.5)  # loading and building the canopy, then tracing
    t = time.monotonic()
    p.send_signal(sig)
    _, err = p.communicate(timeout=10)
    assert time.monotonic() - t < 1.0, err
    assert p.returncode == code, err
    assert "stopped by signal" in err and "nothing was written" in err
    assert not out.exists()
    assert not any(tmp_path.iterdir())  # no temporary left either


def test_partial_writes_what_was_finished(tmp_path):
    out = tmp_path / "r.json"
    p = start(out, "--partial")
    time.sleep(1.5)
    p.send_signal(signal.SIGINT)
    _, err = p.communicate(timeout=10)
    assert p.returncode == 130, err
    r = json.loads(out.read_text())
    assert r["partial"] is True
    rays = [v["rays"] for v in r["views"]]
    assert sum(rays) == r["stats"]["camera_paths"] > 0
    assert all(0 < n < 2 ** 32 for n in rays)  # every view got its share: chunks go round the views
    assert max(rays) - min(rays) <= 256 * 1024
    assert all(0 < v["brf"][0] < 1 for v in r["views"])
