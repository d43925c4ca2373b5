#!/usr/bin/env python3
"""Log-log plots of an `ararat convergence` report (docs/tools.md): the RMS error against rays
per view and against CPU seconds per run, with the RMS reported standard error and a 1/sqrt(N)
line through the last level.

    python3 scripts/plot_convergence.py REPORT.json PLOT.png

Runs under the repository's .venv (beside scripts/) when the calling Python has no matplotlib.
Exit status 3 when no Python with matplotlib is found (nothing is written).
"""
import json
import os
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
VENV_PYTHON = os.path.join(ROOT, ".venv", "bin", "python")

if len(sys.argv) != 3:
    sys.exit(__doc__)
try:
    import matplotlib
except ImportError:
    in_venv = os.path.realpath(sys.prefix) == os.path.realpath(os.path.join(ROOT, ".venv"))
    if os.access(VENV_PYTHON, os.X_OK) and not in_venv:
        os.execv(VENV_PYTHON, [VENV_PYTHON, os.path.abspath(__file__)] + sys.argv[1:])
    print(f"plot_convergence.py: matplotlib is not installed for {sys.executable} (nor is there {VENV_PYTHON}; "
          "scripts/setup makes it)", file=sys.stderr)
    sys.exit(3)

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
from matplotlib.ticker import NullFormatter  # noqa: E402

report, out = sys.argv[1], sys.argv[2]
r = json.load(open(report))
levels = [lv for lv in r["levels"] if lv["rms_error"]]
if not levels:
    sys.exit(f"plot_convergence.py: {report}: every level has zero error (nothing to draw on log axes)")
fig, axes = plt.subplots(1, 2, figsize=(10, 4.2))
for ax, key, label in ((axes[0], "rays", "rays per view"), (axes[1], "cpu_seconds", "CPU seconds per run")):
    pts = [lv for lv in levels if lv[key]]
    x = [lv[key] for lv in pts]
    ax.loglog(x, [lv["rms_error"] for lv in pts], "o-", label="RMS error (measured)")
    se = [(lv[key], lv["rms_stderr"]) for lv in pts if lv["rms_stderr"]]
    if se:
        ax.loglog([p[0] for p in se], [p[1] for p in se], "s--", mfc="none", label="RMS reported SE")
    if x:
        x1, e1 = x[-1], pts[-1]["rms_error"]
        ax.loglog(x, [e1 * (xi / x1) ** -0.5 for xi in x], ":", color="grey", label="∝ 1/√N")
    slope = r["slope"][key]
    ax.set_title(f"slope {slope:.2f}" if slope is not None else "slope -")
    ax.set_xlabel(label)
    ax.set_ylabel("RMS error")
    ax.xaxis.set_minor_formatter(NullFormatter())
    ax.grid(alpha=0.3, which="both")
    ax.legend(fontsize=8)
fig.suptitle(f"{r['job']} against {r['reference']['source']}: "
             f"{r['replicates']} replicates per level", fontsize=10)
fig.tight_layout()
tmp = os.path.join(os.path.dirname(os.path.abspath(out)), "." + os.path.basename(out) + ".tmp.png")
fig.savefig(tmp, dpi=120)
os.replace(tmp, out)
print(out)
