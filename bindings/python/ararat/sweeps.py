"""Angle sweeps and plots."""
from __future__ import annotations

import numpy as np

from ._ararat import render


def principal_plane(job, signed_view_zenith_deg, threads=0):
    """BRF along the principal plane: one render with views at |theta| on the sun's side
    (positive = hot-spot side, docs/physics.md) and on the opposite side (negative).

    Returns a dict: view_zenith_deg (signed, as given), bands_nm, brf and stderr (views x bands),
    single_collided, single_uncollided, multiple, and the raw result under 'result'.
    """
    zs = np.asarray(signed_view_zenith_deg, dtype=float)
    az_sun = job.sun.azimuth_deg
    job.sensor.type = "brf"
    job.sensor.view_zenith_deg = sorted(set(abs(float(z)) for z in zs))
    job.sensor.view_azimuth_deg = [az_sun, (az_sun + 180.0) % 360.0]
    res = render(job, threads)
    key = {}
    for i, (z, a) in enumerate(zip(res["view_zenith_deg"], res["view_azimuth_deg"])):
        key[(round(z, 9), round(a % 360.0, 9))] = i
    idx = []
    for z in zs:
        if z == 0:
            idx.append(next(i for (zz, _), i in key.items() if zz == 0))
        else:
            a = az_sun if z > 0 else (az_sun + 180.0) % 360.0
            idx.append(key[(round(abs(z), 9), round(a % 360.0, 9))])
    out = {"view_zenith_deg": zs, "bands_nm": res["bands_nm"], "result": res}
    for k in ("brf", "stderr", "single_collided", "single_uncollided", "multiple"):
        out[k] = res[k][idx]
    return out


def plot_sweep(sweep, path, title=None):
    """Plots a principal-plane sweep (BRF with 2-sigma bars, and the single/multiple split)
    to an image file (PNG/PDF/SVG by extension). Uses matplotlib's Agg backend."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    z = sweep["view_zenith_deg"]
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for b, nm in enumerate(sweep["bands_nm"]):
        line = ax.errorbar(z, sweep["brf"][:, b], yerr=2 * sweep["stderr"][:, b], marker="o", capsize=3,
                           label=f"{nm:g} nm total")
        c = line[0].get_color()
        ax.plot(z, sweep["single_collided"][:, b] + sweep["single_uncollided"][:, b], "--", color=c,
                label=f"{nm:g} nm single")
        ax.plot(z, sweep["multiple"][:, b], ":", color=c, label=f"{nm:g} nm multiple")
    ax.set_xlabel("view zenith (deg; + = hot-spot side)")
    ax.set_ylabel("BRF")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
