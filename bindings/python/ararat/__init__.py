"""libararat: Monte Carlo radiometric ray tracing for remote sensing (docs/python.md).

The C++ core is :mod:`ararat._ararat`; this package gives it the job file's names::

    import ararat
    job = ararat.Job.from_toml("data/examples/canopy/job.toml")
    job.sun.zenith_deg = 45                  # checked at once by the C++ job loader
    res = ararat.render(job)                 # GIL released; Ctrl-C stops it; tqdm bar if interactive
    res.brf, res.stderr                      # numpy views x bands, views of the C++ result
    ds = res.to_xarray()                     # dims view, w; coords vza, vaa, sza, saa
    sweep = ararat.principal_plane(job, [-60, -30, 0, 30, 60])   # + = hot-spot side

Errors are :class:`ararat.Error` (``ParseError``, ``JobError``, ``IoError``,
``GeometryError``), with ``file``, ``line`` and ``message``.

>>> import ararat
>>> ararat.__version__
'0.1.0'
"""
from ._errors import Error, GeometryError, IoError, JobError, JobKeyError, ParseError  # noqa: F401
from ._ararat import __version__, uniform_stream  # noqa: F401
from .job import Job, Table, load_job, parse_job  # noqa: F401
from .result import Result, render  # noqa: F401
from .scenes import write_discs  # noqa: F401
from .sweeps import Sweep, orthogonal_plane, plane_sweep, plot_sweep, principal_plane  # noqa: F401
from . import librat  # noqa: F401  (librat camera/light files and options -> jobs)

__all__ = [
    "__version__", "Error", "ParseError", "JobError", "JobKeyError", "IoError", "GeometryError",
    "Job", "Table", "load_job", "parse_job", "render", "Result", "uniform_stream", "write_discs",
    "Sweep", "plane_sweep", "principal_plane", "orthogonal_plane", "plot_sweep", "librat",
]
