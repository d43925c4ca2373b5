"""Angle sweeps in the solar planes, and their plot.

A sweep renders a *copy* of the job: the job passed in is never changed, its outputs
(``output.json``, ``output.image``) are never written or overwritten (the sweep's result stays
in memory: ``sweep.result.write_json(path)`` writes it), and its sensor must already be a brf
sensor (a sweep refuses another type instead of changing it).
"""
from __future__ import annotations

from typing import Any, Iterable, Optional

import numpy as np

from ._errors import JobError
from .job import Job
from .result import PARTS, ProgressArg, Result, render


class Sweep:
    """BRF along one plane through the zenith, by signed view zenith.

    ``view_zenith_deg``: the signed zeniths asked for (positive: on the side of ``azimuth_deg``,
    which for the principal plane is the sun's, the hot-spot side; negative: opposite);
    ``azimuth_deg``: the plane's azimuth; ``bands_nm``; ``brf``, ``stderr`` and the parts
    (``unscattered``, ``single_uncollided``, ``single_collided``, ``multiple``, each with
    ``*_stderr``; ``by_order``, ``by_order_stderr``): rows of the render's arrays, one per signed
    zenith, views x bands; ``result``: the :class:`ararat.Result` of the render (each view
    once); ``index``: the row of ``result`` for each signed zenith.
    """

    def __init__(self, view_zenith_deg: np.ndarray, azimuth_deg: float, result: Result, index: np.ndarray):
        self.view_zenith_deg = view_zenith_deg
        self.azimuth_deg = azimuth_deg
        self.result = result
        self.index = index
        self.bands_nm = result.bands_nm
        for name in ("brf", "stderr", *PARTS, *(p + "_stderr" for p in PARTS), "by_order", "by_order_stderr"):
            setattr(self, name, getattr(result, name)[index])

    def to_xarray(self):
        """The render's Dataset (:meth:`ararat.Result.to_xarray`) along the sweep: one ``view``
        per signed zenith, with the coordinate ``signed_vza``."""
        ds = self.result.to_xarray().isel(view=self.index)
        return ds.assign_coords(signed_vza=("view", self.view_zenith_deg, {
            "units": "degree", "long_name": f"signed view zenith: positive towards azimuth {self.azimuth_deg:g}"}))

    def __repr__(self) -> str:
        return f"<ararat.Sweep azimuth {self.azimuth_deg:g}: {len(self.view_zenith_deg)} views x {len(self.bands_nm)} bands>"


def plane_sweep(job: Job, view_zenith_deg: Iterable[float], azimuth_deg: float, threads: int = 0,
                progress: ProgressArg = None) -> Sweep:
    """BRF at signed view zeniths in the vertical plane of azimuth ``azimuth_deg``: one render of
    a copy of the job with the views at each |zenith| towards ``azimuth_deg`` (positive zeniths)
    and the opposite azimuth (negative ones). The job must have a brf sensor; it is not changed,
    and its outputs are not written."""
    if not isinstance(job, Job):
        raise TypeError(f"a sweep takes an ararat.Job, not {type(job).__name__}")
    if job.sensor.type != "brf":
        raise JobError(f"a sweep needs a brf sensor, and this job's sensor.type is '{job.sensor.type}' "
                       "(set job.sensor.type = 'brf' to sweep it)")
    try:
        zs = np.asarray(list(view_zenith_deg), dtype=float).ravel()
    except (TypeError, ValueError):
        raise JobError(f"sweep view zeniths must be numbers (got {view_zenith_deg!r})") from None
    if zs.size == 0:
        raise JobError("a sweep needs at least one view zenith")
    if not np.all(np.isfinite(zs)) or np.any(np.abs(zs) >= 90):
        raise JobError(f"sweep view zeniths must be in (-90, 90) degrees (got {zs.tolist()})")
    a = float(azimuth_deg) % 360.0
    opposite = (a + 180.0) % 360.0
    j = job.copy()
    j.output.json = None   # the sweep's result stays in memory: never the job's files
    j.output.image = None
    j.sensor.view_zenith_deg = sorted(set(abs(float(z)) for z in zs))
    j.sensor.view_azimuth_deg = [a, opposite]
    res = render(j, threads=threads, progress=progress)
    rows = {}
    for i, (z, az) in enumerate(zip(res.view_zenith_deg, res.view_azimuth_deg)):
        rows[(round(float(z), 9), round(float(az) % 360.0, 9))] = i
    index = []
    for z in zs:
        if z == 0:
            index.append(next(i for (zz, _), i in rows.items() if zz == 0))
        else:
            index.append(rows[(round(abs(float(z)), 9), round(a if z > 0 else opposite, 9))])
    return Sweep(zs, a, res, np.asarray(index, dtype=int))


def principal_plane(job: Job, view_zenith_deg: Iterable[float], threads: int = 0,
                    progress: ProgressArg = None) -> Sweep:
    """BRF along the principal plane: positive zeniths on the sun's side (the hot spot at
    +sun.zenith_deg), negative ones opposite (docs/job.md, conventions). See :func:`plane_sweep`."""
    return plane_sweep(job, view_zenith_deg, job.sun.azimuth_deg, threads, progress)


def orthogonal_plane(job: Job, view_zenith_deg: Iterable[float], threads: int = 0,
                     progress: ProgressArg = None) -> Sweep:
    """BRF along the plane perpendicular to the principal plane: positive zeniths towards
    sun.azimuth_deg + 90, negative ones towards sun.azimuth_deg - 90. See :func:`plane_sweep`."""
    return plane_sweep(job, view_zenith_deg, job.sun.azimuth_deg + 90.0, threads, progress)


def plot_sweep(sweep: Sweep, path: str, title: Optional[str] = None) -> str:
    """Plots a sweep (BRF with 2-sigma bars, and the single/multiple split) to an image file
    (PNG/PDF/SVG by extension), with matplotlib's Agg backend. Returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    z = sweep.view_zenith_deg
    fig, ax = plt.subplots(figsize=(7, 4.5))
    for b, nm in enumerate(sweep.bands_nm):
        line = ax.errorbar(z, sweep.brf[:, b], yerr=2 * sweep.stderr[:, b], marker="o", capsize=3,
                           label=f"{nm:g} nm total")
        c = line[0].get_color()
        ax.plot(z, sweep.single_collided[:, b] + sweep.single_uncollided[:, b], "--", color=c,
                label=f"{nm:g} nm single")
        ax.plot(z, sweep.multiple[:, b], ":", color=c, label=f"{nm:g} nm multiple")
    ax.set_xlabel(f"view zenith (deg; + = towards azimuth {sweep.azimuth_deg:g})")
    ax.set_ylabel("BRF")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=8)
    if title:
        ax.set_title(title)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
