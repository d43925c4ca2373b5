"""Angle sweeps in the solar planes, and their plot.

A sweep renders a *copy* of the job: the job passed in is never changed, its outputs
(``output.json``, ``output.image``) are never written or overwritten (the sweep's result stays
in memory: ``sweep.result.write_json(path)`` writes it), and its sensor must already be a brf
sensor (a sweep refuses another type instead of changing it).
"""
from __future__ import annotations

from typing import Any, Iterable, Optional, Tuple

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
                progress: ProgressArg = None, scene: Any = None) -> Sweep:
    """BRF at signed view zeniths in the vertical plane of azimuth ``azimuth_deg``: one render of
    a copy of the job with the views at each |zenith| towards ``azimuth_deg`` (positive zeniths)
    and the opposite azimuth (negative ones). The job must have a brf sensor; it is not changed,
    and its outputs are not written. ``scene``: an :class:`ararat.Scene` to render instead of the
    job's scene files (as :func:`ararat.render`)."""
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
    # one view per signed zenith (an explicit list: 2N - 1 views for -z..z, not the product of
    # the zeniths and both azimuths); the engine renders a repeated view once
    j.sensor.views = [[abs(float(z)), a if z >= 0 else opposite] for z in zs]
    res = render(j, threads=threads, progress=progress, scene=scene)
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
                    progress: ProgressArg = None, scene: Any = None) -> Sweep:
    """BRF along the principal plane: positive zeniths on the sun's side (the hot spot at
    +sun.zenith_deg), negative ones opposite (docs/job.md, conventions). See :func:`plane_sweep`."""
    return plane_sweep(job, view_zenith_deg, job.sun.azimuth_deg, threads, progress, scene)


def orthogonal_plane(job: Job, view_zenith_deg: Iterable[float], threads: int = 0,
                     progress: ProgressArg = None, scene: Any = None) -> Sweep:
    """BRF along the plane perpendicular to the principal plane: positive zeniths towards
    sun.azimuth_deg + 90, negative ones towards sun.azimuth_deg - 90. See :func:`plane_sweep`."""
    return plane_sweep(job, view_zenith_deg, job.sun.azimuth_deg + 90.0, threads, progress, scene)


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


def plot_polar(result: Result, path: str, band: int = 0, part: str = "brf", title: Optional[str] = None,
               sun: Optional[Tuple[float, float]] = None) -> str:
    """A polar plot of a result over the view hemisphere: radius the view zenith (0 at the
    centre), angle the view azimuth clockwise from north at the top (the job's convention), colour
    the BRF (``part``: ``brf`` or one of the parts, e.g. ``multiple``) of band ``band``. A result
    over a grid of zeniths x azimuths is drawn as filled cells (the azimuths wrap around);
    other view sets as coloured points. The sun's position (``sun`` = (zenith, azimuth), default
    the job's) is marked; the hot spot is where the view meets it. Written with matplotlib's Agg
    backend (PNG/PDF/SVG by extension); returns the path."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    values = np.asarray(getattr(result, part))[:, band]
    vz = np.asarray(result.view_zenith_deg, dtype=float)
    va = np.asarray(result.view_azimuth_deg, dtype=float) % 360.0
    fig = plt.figure(figsize=(6.4, 5.6))
    ax = fig.add_subplot(projection="polar")
    ax.set_theta_zero_location("N")
    ax.set_theta_direction(-1)  # clockwise from north
    zs, azs = np.unique(vz), np.unique(va)
    grid = len(values) == len(zs) * len(azs) and len(azs) > 1 and len(zs) > 1
    if grid:
        table = {(z, a): v for z, a, v in zip(vz, va, values)}
        grid = len(table) == len(values)
    if grid:
        za = np.array([[table.get((z, a), np.nan) for a in azs] for z in zs])
        # cell edges: midway between the values, azimuths wrapped
        ae = np.concatenate([azs, [azs[0] + 360.0]])
        a_mid = 0.5 * (ae[:-1] + ae[1:])
        a_edges = np.radians(np.concatenate([[a_mid[-1] - 360.0], a_mid]))
        z_edges = np.concatenate([[max(0.0, zs[0] - 0.5 * (zs[1] - zs[0]))], 0.5 * (zs[:-1] + zs[1:]),
                                  [min(90.0, zs[-1] + 0.5 * (zs[-1] - zs[-2]))]])
        mesh = ax.pcolormesh(a_edges, z_edges, za, shading="flat", cmap="viridis")  # cell i: azs[i]
    else:
        mesh = ax.scatter(np.radians(va), vz, c=values, s=60, cmap="viridis", edgecolors="k", linewidths=0.3)
    if sun is None:
        try:
            sun = (float(result.job["sun"]["zenith_deg"]), float(result.job["sun"]["azimuth_deg"]))
        except (KeyError, TypeError):
            sun = None
    if sun is not None:
        ax.plot([np.radians(sun[1])], [sun[0]], marker="*", color="orange", markersize=16, markeredgecolor="k",
                linestyle="none", label=f"sun ({sun[0]:g}, {sun[1]:g})")
        ax.legend(loc="lower left", bbox_to_anchor=(-0.15, -0.12), fontsize=8)
    ax.set_rlim(0, max(60.0, float(vz.max()) + 5.0))
    ax.set_rlabel_position(135)
    cb = fig.colorbar(mesh, ax=ax, pad=0.1, shrink=0.8)
    nm = float(result.bands_nm[band])
    cb.set_label(f"{part} at {nm:g} nm")
    ax.set_title(title or f"{result.quantity.upper()} over the view hemisphere (radius: view zenith)", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)
    return path
