"""The exceptions of ararat: the C++ library's error classes (libararat/include/ararat/core/error.hpp).

Every error that bad input can cause is an :class:`Error`: the C++ library's errors are turned
into the class of the same name by the extension module, and the Python layer raises the same
classes. Each carries where it comes from: ``file`` (``""`` when no file is involved, e.g. a
field set in Python), ``line`` (1-based, ``0`` when no line applies) and ``message`` (the text
without the location); ``str(e)`` is ``file:line: message`` as the command line prints it.
"""
from __future__ import annotations


def _format(file: str, line: int, message: str) -> str:
    if not file:
        return message
    if line <= 0:
        return f"{file}: {message}"
    return f"{file}:{line}: {message}"


class Error(RuntimeError):
    """Base class of every ararat error (C++ ``ararat::Error``).

    >>> e = Error("sun.zenith_deg must be a number", "job.toml", 7)
    >>> str(e), e.file, e.line, e.message
    ('job.toml:7: sun.zenith_deg must be a number', 'job.toml', 7, 'sun.zenith_deg must be a number')
    """

    def __init__(self, message: str = "", file: str = "", line: int = 0) -> None:
        self.message = str(message)
        self.file = str(file or "")
        self.line = int(line or 0)
        super().__init__(_format(self.file, self.line, self.message))

    def __reduce__(self):  # picklable with its location (multiprocessing)
        return (type(self), (self.message, self.file, self.line))


class ParseError(Error):
    """Malformed scene, material library or image content (C++ ``ararat::ParseError``)."""


class JobError(Error):
    """An invalid job: unknown key, wrong type, value out of range, missing input file
    (C++ ``ararat::JobError``); also a field set in Python that the job loader refuses."""


class IoError(Error):
    """A file that cannot be opened, read or written (C++ ``ararat::IoError``)."""


class GeometryError(Error):
    """Geometry rejected at load: a degenerate primitive, a singular transform
    (C++ ``ararat::GeometryError``)."""


class JobKeyError(JobError, AttributeError):
    """Reading a job field that does not exist (``job.sun.zenit_deg``): a :class:`JobError`
    that is also an ``AttributeError``, so that ``hasattr`` and ``getattr(..., default)`` work."""

    def __init__(self, message: str = "", file: str = "", line: int = 0) -> None:
        JobError.__init__(self, message, file, line)


for _cls in (Error, ParseError, JobError, IoError, GeometryError, JobKeyError):
    _cls.__module__ = "ararat"  # shown as ararat.JobError in tracebacks; pickled by that name
del _cls
