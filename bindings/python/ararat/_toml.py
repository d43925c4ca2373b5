"""TOML text of job values (the job file format, docs/job.md): what ararat.Job hands to the C++
job loader, and what Job.to_toml writes. Standard library only."""
from __future__ import annotations

import math
import os
from numbers import Integral, Real
from typing import Any, Mapping

from ._errors import JobError


def value(v: Any, key: str = "") -> str:
    """The TOML text of one value: booleans, integers, floats (``nan``/``inf`` as TOML spells
    them), strings and path-like objects, lists, tuples and numpy arrays (as arrays), mappings
    (as inline tables). numpy scalars count as the Python number they hold.

    >>> value(30), value(30.0), value([0, 15.5]), value("a\\"b"), value({"json": "r.json"})
    ('30', '30.0', '[0, 15.5]', '"a\\\\"b"', '{json = "r.json"}')
    """
    if isinstance(v, bool) or type(v).__name__ == "bool_":
        return "true" if v else "false"
    if isinstance(v, Integral):
        return str(int(v))
    if isinstance(v, Real):
        x = float(v)
        if math.isnan(x):
            return "nan"
        if math.isinf(x):
            return "inf" if x > 0 else "-inf"
        return repr(x)
    if isinstance(v, (str, os.PathLike)):
        return _string(os.fspath(v))
    if isinstance(v, Mapping):
        return "{" + ", ".join(f"{_key(k)} = {value(x, key)}" for k, x in v.items()) + "}"
    if hasattr(v, "tolist") and not isinstance(v, (bytes, bytearray)):  # numpy arrays
        v = v.tolist()
        if not isinstance(v, list):
            return value(v, key)
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(value(x, key) for x in v) + "]"
    where = f"{key}: " if key else ""
    raise JobError(f"{where}a value of type '{type(v).__name__}' has no job-file form "
                   "(give a number, a string, true/false or a list)")


def _string(s: str) -> str:
    out = ['"']
    for ch in s:
        if ch in '"\\':
            out.append("\\" + ch)
        elif ord(ch) < 0x20 or ch == "\x7f":
            out.append(f"\\u{ord(ch):04x}")
        else:
            out.append(ch)
    out.append('"')
    return "".join(out)


def _key(k: Any) -> str:
    k = str(k)
    if k and all(c.isalnum() or c in "_-" for c in k) and k.isascii():
        return k
    return _string(k)


def dumps(tables: Mapping[str, Mapping[str, Any]], header: str = "") -> str:
    """A job file's text from {table: {key: value}}; keys whose value is None are left out,
    and so are tables left empty."""
    lines = [f"# {h}" if h else "#" for h in header.splitlines()] if header else []
    for t, kv in tables.items():
        body = [f"{_key(k)} = {value(v, f'{t}.{k}')}" for k, v in kv.items() if v is not None]
        if body:
            if lines:
                lines.append("")
            lines.append(f"[{_key(t)}]")
            lines.extend(body)
    return "\n".join(lines) + "\n"
