"""libararat: Monte Carlo radiometric ray tracing for remote sensing.

The C++ core is :mod:`ararat._ararat`; this package re-exports it and adds pure-Python helpers.

Typical use::

    import ararat
    job = ararat.load_job("data/examples/canopy/job.toml", set=["sampling.rays_per_view=20000"])
    res = ararat.render(job)                    # dict of numpy arrays, GIL released while tracing
    print(res["bands_nm"], res["brf"], res["stderr"])
    sweep = ararat.principal_plane(job, [-60, -30, 0, 30, 60])   # signed view zenith, + = hot spot
    ararat.plot_sweep(sweep, "pp.png")

>>> import ararat
>>> ararat.__version__
'0.1.0'
"""
from ._ararat import (  # noqa: F401
    Error,
    Job,
    SpectrumSpec,
    __version__,
    load_job,
    parse_job,
    render,
    uniform_stream,
)
from .scenes import write_discs  # noqa: F401
from .sweeps import plot_sweep, principal_plane  # noqa: F401
from . import librat  # noqa: F401  (librat camera/light files and options -> jobs)

__all__ = [
    "__version__", "Error", "Job", "SpectrumSpec", "load_job", "parse_job", "render",
    "uniform_stream", "write_discs", "principal_plane", "plot_sweep", "librat",
]
