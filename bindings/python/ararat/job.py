"""The job model: :class:`Job`, a job file (docs/job.md) as a Python object.

Its tables are attributes (``job.sun``, ``job.sensor``, ...) and their keys are attributes of
those, with the job file's names and meanings::

    job = ararat.Job.from_toml("data/examples/canopy/job.toml")
    job.sun.zenith_deg = 45           # any number the job file takes
    job.sky.radiance = 0.05           # spectrum keys: a number, or a file name
    job.sensor.view_zenith_deg = [0, 30, 60]
    job.output.json = None            # None puts a key back to its default (here: no file)

Every assignment is read by the C++ job loader's own code for that key (through the loader's
``set_job_field``), so a bad value raises :class:`ararat.JobError` at once, naming the key,
with the loader's message (the command line's, without the file and line); a relative path is
taken from the current folder and made absolute, as with ``ararat render --set``. The checks
between keys (``[spectral]`` needs bands_nm or rsr, branching with max_order, ...) are made
by :meth:`Job.validate`, which :func:`ararat.render` calls before any tracing.

Values read back are Python numbers, strings, ``None`` (an unset optional key) or tuples for
lists: a list cannot be changed in place (``job.sensor.view_zenith_deg.append(5)`` fails);
assign a new one.
"""
from __future__ import annotations

import copy as _copy
import json
import os
from typing import Any, Dict, Iterable, Mapping, Optional, Union

from . import _ararat, _toml
from ._errors import JobError, JobKeyError

#: The tables of a job file, in the order of docs/job.md.
TABLES = ("scene", "spectral", "sun", "sky", "sensor", "sampling", "output")

#: Keys whose (string) value is a file name (made absolute or relative by Job.to_toml).
PATH_KEYS = frozenset({"scene.objects", "scene.materials", "spectral.rsr", "sun.irradiance",
                       "sky.radiance", "output.json", "output.image"})

PathLike = Union[str, "os.PathLike[str]"]


def _freeze(v: Any) -> Any:
    if isinstance(v, list):
        return tuple(_freeze(x) for x in v)
    return v


def _overrides(set: Union[Iterable[str], Mapping[str, Any], None]) -> list:
    """`--set` strings from a list of 'key=value' strings or a {key: value} mapping."""
    if not set:
        return []
    if isinstance(set, Mapping):
        return [f"{k}={_toml.value(v, str(k))}" for k, v in set.items()]
    if isinstance(set, str):
        return [set]
    return [str(s) for s in set]


def _key_error(key: str) -> JobKeyError:
    """The loader's message for an unknown table or key (with its did-you-mean)."""
    try:
        _ararat.JobSpec().reset(key)
    except JobError as e:
        return JobKeyError(e.message)
    return JobKeyError(f"unknown key '{key}'")


class Table:
    """One table of a job (``job.sun``): its keys are attributes; setting one goes through the
    job loader (see :class:`Job`). ``del job.sun.zenith_deg`` (or ``= None``) restores the
    default. :meth:`to_dict` gives the table as a dict."""

    __slots__ = ("_job", "_name")

    def __init__(self, job: "Job", name: str) -> None:
        object.__setattr__(self, "_job", job)
        object.__setattr__(self, "_name", name)

    def __getattr__(self, key: str) -> Any:
        return self._job.get(f"{self._name}.{key}")

    def __setattr__(self, key: str, value: Any) -> None:
        self._job.set(f"{self._name}.{key}", value)

    def __delattr__(self, key: str) -> None:
        self._job.set(f"{self._name}.{key}", None)

    def __dir__(self):
        return list(self.to_dict())

    def keys(self):
        return self.to_dict().keys()

    def to_dict(self) -> Dict[str, Any]:
        return self._job.to_dict()[self._name]

    def __eq__(self, other: object) -> bool:
        if isinstance(other, Table):
            return self.to_dict() == other.to_dict()
        if isinstance(other, Mapping):
            return self.to_dict() == dict(other)
        return NotImplemented

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        return f"[{self._name}] {self.to_dict()!r}"


class Job:
    """A job: what to render (docs/job.md). Make one with :meth:`from_toml`, :meth:`from_dict`,
    or ``Job()`` (every key at its default) and set the fields one by one.

    >>> import ararat
    >>> job = ararat.Job()
    >>> job.sun.zenith_deg = 40
    >>> job.sun.zenith_deg, job.sky.radiance, job.sensor.view_zenith_deg
    (40.0, 0.0, (0.0,))
    >>> job.sun.zenith_deg = 95
    Traceback (most recent call last):
    ...
    ararat.JobError: sun.zenith_deg must be in [0, 90) degrees (got 95.000000)
    """

    __slots__ = ("_spec",)

    def __init__(self) -> None:
        object.__setattr__(self, "_spec", _ararat.JobSpec())

    @classmethod
    def _wrap(cls, spec: "_ararat.JobSpec") -> "Job":
        job = cls.__new__(cls)
        object.__setattr__(job, "_spec", spec)
        return job

    # ---- making a job ------------------------------------------------------------------------

    @classmethod
    def from_toml(cls, path: PathLike, set: Union[Iterable[str], Mapping[str, Any], None] = None) -> "Job":
        """Reads and checks a job file, exactly as ``ararat render PATH`` does. ``set``: overrides,
        as ``--set`` strings (``["sun.zenith_deg=45"]``) or a mapping (``{"sun.zenith_deg": 45}``).
        Raises :class:`ararat.JobError` (or IoError) with the file and line."""
        return cls._wrap(_ararat.load_job(os.fspath(path), _overrides(set)))

    @classmethod
    def from_toml_text(cls, text: str, path: PathLike = "<text>",
                       set: Union[Iterable[str], Mapping[str, Any], None] = None) -> "Job":
        """The same from TOML text; ``path`` names it in messages and anchors relative paths."""
        return cls._wrap(_ararat.parse_job(text, os.fspath(path), _overrides(set)))

    @classmethod
    def from_dict(cls, tables: Mapping[str, Mapping[str, Any]], base: Optional[PathLike] = None) -> "Job":
        """A job from ``{table: {key: value}}`` as a job file would hold it (``None`` values mean
        the default), every key read by the loader, then the whole job checked
        (:meth:`validate`). Relative paths are taken from the folder ``base`` (default: the
        current folder). ``Job.from_dict(job.to_dict())`` gives the same job."""
        job = cls()
        base_dir = os.path.abspath(os.fspath(base)) if base is not None else ""
        for table, kv in tables.items():
            if isinstance(kv, Mapping):
                for k, v in kv.items():
                    job._set(f"{table}.{k}", v, base_dir)
            else:
                job._set(str(table), kv, base_dir)
        job.validate()
        return job

    def copy(self) -> "Job":
        """An independent copy."""
        return Job._wrap(self._spec.copy())

    __copy__ = copy

    def __deepcopy__(self, memo: dict) -> "Job":
        return self.copy()

    # ---- fields ------------------------------------------------------------------------------

    def get(self, key: str) -> Any:
        """The value of ``"table.key"`` (or a whole table as a dict)."""
        d = json.loads(self._spec.fields_json())
        table, _, k = key.partition(".")
        if table not in d or (k and k not in d[table]):
            raise _key_error(key)
        if not k:
            return d[table]
        return _freeze(d[table][k])

    def set(self, key: str, value: Any) -> None:
        """Sets ``"table.key"`` as ``--set key=value`` would (``None``: back to the default); a
        whole table from a mapping replaces it (its other keys go back to their defaults)."""
        self._set(key, value, "")

    def _set(self, key: str, value: Any, base_dir: str) -> None:
        if value is None or _is_default(key, value):
            self._spec.reset(key)
        elif "." not in key and isinstance(value, (Mapping, Table)):
            items = value.to_dict() if isinstance(value, Table) else value
            spec = self._spec.copy()  # all or nothing
            spec.reset(key)
            for k, v in items.items():
                if v is None or _is_default(f"{key}.{k}", v):
                    spec.reset(f"{key}.{k}")
                else:
                    spec.set(f"{key}.{k}", _toml.value(v, f"{key}.{k}"), base_dir)
            object.__setattr__(self, "_spec", spec)
        else:
            self._spec.set(key, _toml.value(value, key), base_dir)

    def __getattr__(self, name: str) -> Table:
        if name in TABLES:
            return Table(self, name)
        raise _key_error(name) if not name.startswith("_") else AttributeError(name)

    def __setattr__(self, name: str, value: Any) -> None:
        if name in ("source", "warnings"):
            raise AttributeError(f"Job.{name} is read-only (it says where the job was read from)")
        if name not in TABLES:
            raise _key_error(name)
        self._set(name, value, "")

    def __dir__(self):
        return sorted(set(TABLES) | {"source", "warnings"} | set(type(self).__dict__) - {"__slots__"})

    @property
    def source(self) -> str:
        """The job file it was read from (``""`` when built in Python)."""
        return self._spec.source

    @property
    def warnings(self) -> tuple:
        """The loader's warnings, ``file:line: message`` (keys the sensor does not use, ...)."""
        return tuple(self._spec.warnings)

    def to_dict(self) -> Dict[str, Dict[str, Any]]:
        """Every key of every table: ``{table: {key: value}}`` (lists as lists, unset optional
        keys as None, paths as the loader resolved them)."""
        return json.loads(self._spec.fields_json())

    def validate(self, scene_given: bool = False) -> None:
        """The checks of a whole job (the loader's last step, ``validate_job``): raises
        :class:`ararat.JobError` naming the first bad key. ``scene_given``: the scene comes
        from an :class:`ararat.Scene`, so ``scene.objects`` may be unset."""
        self._spec.validate(not scene_given)

    def to_toml(self, defaults: bool = False, relative_to: Optional[PathLike] = None) -> str:
        """The job as job-file text. Keys at their default value are left out unless
        ``defaults`` (so the file reloads without warnings about keys its sensor does not use).
        File names are written absolute, or relative to the folder ``relative_to``.
        ``Job.from_toml_text(job.to_toml())`` gives the same job."""
        d = self.to_dict()
        default = Job().to_dict()
        base = os.path.abspath(os.fspath(relative_to)) if relative_to is not None else None
        out: Dict[str, Dict[str, Any]] = {}
        for table, kv in d.items():
            out[table] = {}
            for k, v in kv.items():
                if v is None or v == "" or v == []:
                    continue
                if not defaults and v == default[table][k]:
                    continue
                if f"{table}.{k}" in PATH_KEYS:
                    v = _paths(v, base)
                out[table][k] = v
        header = f"ararat job (libararat {_ararat.__version__})"
        if self.source:
            header += f", from {self.source}"
        return _toml.dumps(out, header)

    def save(self, path: PathLike, defaults: bool = False) -> str:
        """Writes :meth:`to_toml` to ``path`` (atomically: a temporary file renamed), file names
        relative to the file's folder. Returns the path."""
        path = os.fspath(path)
        text = self.to_toml(defaults=defaults, relative_to=os.path.dirname(os.path.abspath(path)))
        _ararat.write_text_atomic(path, text)
        return path

    def __eq__(self, other: object) -> bool:
        if not isinstance(other, Job):
            return NotImplemented
        return self.to_dict() == other.to_dict()

    __hash__ = None  # type: ignore[assignment]

    def __repr__(self) -> str:
        d = self.to_dict()
        default = Job().to_dict()
        changed = {t: {k: v for k, v in kv.items() if v != default[t][k]} for t, kv in d.items()}
        changed = {t: kv for t, kv in changed.items() if kv}
        return f"ararat.Job.from_dict({changed!r})"

    def __reduce__(self):  # copy and pickle through from_dict (the files must exist where loaded)
        return (Job._from_state, (self.to_dict(),))

    @staticmethod
    def _from_state(d: Mapping[str, Mapping[str, Any]]) -> "Job":
        job = Job()
        for table, kv in d.items():
            for k, v in kv.items():
                job._set(f"{table}.{k}", v, "")
        return job


_DEFAULTS: Dict[str, Dict[str, Any]] = {}


def _is_default(key: str, value: Any) -> bool:
    """True if `value` is the key's default (then it is set by resetting the key: "" and [] are
    the defaults of paths and lists that a job file cannot spell, as to_dict() writes them)."""
    if not _DEFAULTS:
        _DEFAULTS.update(json.loads(_ararat.JobSpec().fields_json()))
    table, _, k = key.partition(".")
    if not k or table not in _DEFAULTS or k not in _DEFAULTS[table]:
        return False
    if isinstance(value, tuple):
        value = list(value)
    if not isinstance(value, (str, list, int, float, bool)):
        return False
    return _same(value, _DEFAULTS[table][k])


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return type(a) is type(b) and a == b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return a == b
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return type(a) is type(b) and a == b


def _paths(v: Any, base: Optional[str]) -> Any:
    if isinstance(v, list):
        return [_paths(x, base) for x in v]
    if not isinstance(v, str):
        return v  # a spectrum key holding a number
    a = os.path.abspath(v)
    if base is None:
        return a
    try:
        return os.path.relpath(a, base).replace(os.sep, "/")
    except ValueError:  # another drive
        return a


def load_job(path: PathLike, set: Union[Iterable[str], Mapping[str, Any], None] = None) -> Job:
    """The same as :meth:`Job.from_toml`."""
    return Job.from_toml(path, set)


def parse_job(text: str, path: PathLike = "<text>",
              set: Union[Iterable[str], Mapping[str, Any], None] = None) -> Job:
    """The same as :meth:`Job.from_toml_text`."""
    return Job.from_toml_text(text, path, set)
