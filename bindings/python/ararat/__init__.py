"""libararat: Monte Carlo radiometric ray tracing for remote sensing.

The C++ core lives in :mod:`ararat._ararat`; this package re-exports it and adds the pure-Python
helpers (job building, angle sweeps, plots).

>>> import ararat
>>> ararat.__version__
'0.1.0'
"""
from ._ararat import __version__, Error, uniform_stream  # noqa: F401

__all__ = ["__version__", "Error", "uniform_stream"]
