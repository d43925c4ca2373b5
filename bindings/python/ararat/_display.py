"""An X display for VTK's offscreen rendering (Scene.preview): VTK 9.1 in Debian renders
through X, so without one a private Xvfb server is started for this process, once, and stopped
at exit (``ararat preview`` on the command line re-runs itself under ``xvfb-run`` instead)."""
from __future__ import annotations

import atexit
import os
import shutil
import subprocess

from ._errors import Error

_server = None


def ensure_display() -> None:
    """Sets DISPLAY to a private Xvfb server when it is unset (or when the display it names
    does not work: VTK would abort); raises ararat.Error when Xvfb is not installed."""
    global _server
    from . import _ararat

    ok, why = _ararat.preview_available()
    if ok:
        return
    if _server is not None:
        raise Error(f"preview: the private Xvfb display does not work: {why}")
    xvfb = shutil.which("Xvfb")
    if not xvfb:
        raise Error(f"preview: no usable display ({why}) and no Xvfb to start one (apt-get install xvfb)")
    r, w = os.pipe()
    _server = subprocess.Popen([xvfb, "-displayfd", str(w), "-screen", "0", "1280x1024x24", "-nolisten", "tcp"],
                               pass_fds=(w,), stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(w)
    with os.fdopen(r) as f:
        number = f.readline().strip()
    if not number:
        _server.kill()
        raise Error("preview: Xvfb did not start")
    atexit.register(_server.terminate)
    os.environ["DISPLAY"] = f":{number}"
    ok, why = _ararat.preview_available()
    if not ok:
        raise Error(f"preview: the private Xvfb display :{number} does not work: {why}")
