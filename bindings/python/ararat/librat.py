"""librat to libararat: converts librat camera and light files and command-line options to a job.

librat (P. Lewis, UCL) is driven by command-line options (``-RATm 20 -RATsensor_wavebands
wb.dat ... scene.obj``), a camera file and a light file (``camera { key = value; ... }``),
the two file names usually given on its standard input (``14 camera.dat light.dat``). This
module reads all three and writes the equivalent libararat job (TOML, see README.md):

* an orthographic camera becomes ``sensor.type = "brf"`` (one view per camera; several cameras
  must form a zenith x azimuth grid), its footprint ``sensor.target``; a perspective camera
  becomes ``sensor.type = "perspective"``;
* the light (an orthographic "camera" whose direction is the sun's) becomes ``[sun]``;
* the options become ``sampling.max_order``, ``sky.radiance``, ``spectral.bands_nm``,
  ``sun.irradiance``, ``sampling.seed``.

librat's defaults differ from libararat's and are written out explicitly: the sky is a uniform
radiance of 1 unless ``-RATblack`` (libararat: 0), only first-order scattering unless ``-RATm``
(libararat: 0 = unlimited), and a sun of normal irradiance pi unless ``-RATdirect``.
Everything that cannot be mapped is either an error (:class:`LibratError`, "file:line:
message") or a warning listed in the result and in the TOML's header; nothing is dropped
silently. The facts used (key names, defaults, angle conventions) are those of librat's own
parser (src/ratFront.c, src/fratP.c, src/sensor_rsr.c, src/camera.c, src/sky.c, src/start.c);
docs/librat.md has the tables.

Angles: librat's ``geometry.zenith`` z and ``geometry.azimuth`` a put the camera (or the sun) in
the direction (sin z sin a, -sin z cos a, cos z) from the point viewed, so a = 0 is south of the
target; libararat's azimuth is clockwise from north (x = east, y = north), the same direction
being azimuth 180 - a. A camera and a light with the same librat angles stay on the same side
(the hot spot) after conversion.

Pure Python (standard library only): it runs without the compiled module, also as a script::

    python bindings/python/ararat/librat.py scene.obj --camera cam.dat --light light.dat \\
        -o job.toml -- -RATm 5 -RATsensor_wavebands wb.dat

>>> c = convert_text(camera='camera {\\n geometry.zenith = 30;\\n geometry.azimuth = 0;\\n}\\n')
>>> c.job["sensor"]["view_zenith_deg"], c.job["sensor"]["view_azimuth_deg"]
([30.0], [180.0])
>>> c.job["sky"]["radiance"], c.job["sampling"]["max_order"]
(1.0, 1)
"""
from __future__ import annotations

import argparse
import dataclasses
import difflib
import math
import os
import sys
import tempfile
from typing import Any, Dict, List, Optional, Sequence, Tuple, Union

__all__ = [
    "LibratError", "CameraEntry", "CameraBlock", "LibratOptions", "CameraGeometry", "Conversion",
    "read_camera_file", "parse_camera_text", "parse_options", "read_wavebands", "read_stdin_commands",
    "camera_geometry", "convert", "convert_text", "to_toml", "write_job", "main",
]

PathLike = Union[str, "os.PathLike[str]"]


try:  # in the package: an ararat.Error like every error of bad input (this file also runs alone)
    from ._errors import Error as _ErrorBase
except ImportError:
    _ErrorBase = RuntimeError


class LibratError(_ErrorBase, ValueError):
    """Bad or unconvertible librat input. ``str(e)`` is ``file:line: message`` (``file: message``
    when there is no line, e.g. for command-line options). In the package it is an
    :class:`ararat.Error` (``file`` is ``path``)."""

    def __init__(self, path: str, line: int, message: str) -> None:
        self.path = str(path)
        self.file = self.path
        self.line = int(line)
        self.message = message
        RuntimeError.__init__(self, f"{self.path}:{self.line}: {message}" if self.line > 0 else f"{self.path}: {message}")

    def __reduce__(self):
        return (type(self), (self.path, self.line, self.message))


# --------------------------------------------------------------------------------------------
# Camera files (librat src/ratFront.c, RATreadACameraFile): "key = value, value; # comment",
# keys case-insensitive, values separated by commas or blanks, "quoted strings", ';' optional.
# --------------------------------------------------------------------------------------------

#: Every key librat's camera-file parser accepts (lower case -> librat's spelling).
CAMERA_KEYS: Dict[str, str] = {k.lower(): k for k in (
    "camera.name",
    "geometry.fieldOfView", "geometry.idealArea", "geometry.dimensionToView", "geometry.boomLength",
    "geometry.perspective", "geometry.orthographic", "geometry.diffuse", "geometry.focalLength",
    "geometry.zoom", "geometry.azimuth", "geometry.zenith", "geometry.twist", "geometry.lookAt",
    "geometry.location", "geometry.imagingPlaneDimensions",
    "samplingPattern.form", "samplingPattern.centre", "samplingPattern.size", "samplingPattern.IPImage",
    "samplingPattern.sampleCountImage", "samplingPattern.OPImage", "samplingPattern.gridMap",
    "samplingPattern.modulationMap", "samplingPattern.read", "samplingPattern.threshold",
    "samplingPattern.sd",
    "samplingCharacteristics.nPixels", "samplingCharacteristics.nRows", "samplingCharacteristics.nCols",
    "samplingCharacteristics.rpp",
    "result.nScatteredImages", "result.scatteredImage", "result.integral.mode", "result.integral",
    "result.integral.format", "result.integral.compress", "result.image", "result.samplingImage",
    "lidar.nBins", "lidar.binStart", "lidar.binStep", "lidar.pulseStart", "lidar.pulseSD",
    "lidar.pulseSamples", "lidar.pulseLength", "lidar.pulseForm", "lidar.pulseOPFile", "lidar.pulseIPFile",
)}

# keys and the number of values librat requires (it exits otherwise)
_MIN_VALUES = {"geometry.lookat": 3, "geometry.location": 3, "geometry.imagingplanedimensions": 2,
               "samplingpattern.centre": 2, "samplingpattern.size": 2, "samplingpattern.sd": 2}


@dataclasses.dataclass
class CameraEntry:
    """One ``key = value`` statement: librat's spelling of the key, its values, its line."""

    key: str
    values: List[str]
    line: int


@dataclasses.dataclass
class CameraBlock:
    """One ``camera { ... }`` block of a camera or light file."""

    path: str
    line: int  # the line of 'camera {'
    entries: Dict[str, CameraEntry] = dataclasses.field(default_factory=dict)  # lower-case key -> last

    def get(self, key: str) -> Optional[CameraEntry]:
        """The last statement for ``key`` (case-insensitive), or None."""
        return self.entries.get(key.lower())

    def where(self, key: Optional[str] = None) -> Tuple[str, int]:
        """(file, line) of ``key``'s statement, or of the block when absent."""
        e = self.get(key) if key else None
        return self.path, (e.line if e else self.line)

    def error(self, key: Optional[str], message: str) -> LibratError:
        """A LibratError located at ``key``'s statement (or at the block)."""
        p, n = self.where(key)
        return LibratError(p, n, message)

    def number(self, key: str, default: float, index: int = 0) -> float:
        """Value ``index`` of ``key`` as a float (librat uses atof; we insist on a number)."""
        e = self.get(key)
        if e is None:
            return default
        try:
            v = float(e.values[index])
        except (ValueError, IndexError):
            raise self.error(key, f"{e.key}: expected a number, got {e.values[index:index + 1] or 'nothing'}")
        if not math.isfinite(v):
            raise self.error(key, f"{e.key}: the value must be finite")
        return v

    def integer(self, key: str, default: int) -> int:
        """The first value of ``key`` as an integer (librat uses atoi)."""
        e = self.get(key)
        if e is None:
            return default
        v = self.number(key, float(default))
        if v != math.floor(v):
            raise self.error(key, f"{e.key}: expected an integer, got {e.values[0]}")
        return int(v)

    def vector(self, key: str, n: int) -> Optional[List[float]]:
        """The first ``n`` values of ``key`` as floats, or None when absent."""
        if self.get(key) is None:
            return None
        return [self.number(key, 0.0, i) for i in range(n)]

    def text(self, key: str) -> Optional[str]:
        """The first value of ``key`` as a string, or None."""
        e = self.get(key)
        return e.values[0] if e else None


def _split_statements(text: str) -> List[Tuple[str, int]]:
    """(piece, line) pieces of the text: '#' comments removed (librat cuts at the first '#' of a
    line, quotes or not), split at ';' '{' '}' outside double quotes; braces kept as pieces."""
    out: List[Tuple[str, int]] = []
    for n, raw in enumerate(text.splitlines(), start=1):
        line = raw.split("#", 1)[0]
        cur, quoted = "", False
        for ch in line:
            if ch == '"':
                quoted = not quoted
                cur += ch
            elif not quoted and ch in ";{}":
                if cur.strip():
                    out.append((cur.strip(), n))
                if ch != ";":
                    out.append((ch, n))
                cur = ""
            else:
                cur += ch
        if quoted:
            raise LibratError("", n, "unterminated string (a '\"' without its closing '\"')")
        if cur.strip():
            out.append((cur.strip(), n))
    return out


def _values(rhs: str) -> List[str]:
    """librat's value fields: "quoted strings" whole, otherwise split at commas and blanks."""
    vals: List[str] = []
    i = 0
    while i < len(rhs):
        ch = rhs[i]
        if ch in " \t,":
            i += 1
        elif ch == '"':
            j = rhs.index('"', i + 1)
            vals.append(rhs[i + 1:j])
            i = j + 1
        else:
            j = i
            while j < len(rhs) and rhs[j] not in " \t,":
                j += 1
            vals.append(rhs[i:j])
            i = j
    return vals


def parse_camera_text(text: str, path: str = "<camera>") -> Tuple[List[CameraBlock], List[str]]:
    """Parses camera-file text into blocks; returns (blocks, warnings).

    Stricter than librat, which reads one camera per file and skips every line without '=':
    here each ``camera { ... }`` block is a camera, a statement outside a block, a missing
    '}', a line without '=' or an unknown key is an error naming the file and line.
    """
    warnings: List[str] = []
    try:
        pieces = _split_statements(text)
    except LibratError as e:
        raise LibratError(path, e.line, e.message) from None
    blocks: List[CameraBlock] = []
    cur: Optional[CameraBlock] = None
    pending_open: Optional[int] = None  # line of a 'camera' word waiting for its '{'
    for piece, n in pieces:
        if piece == "{":
            if pending_open is None:
                raise LibratError(path, n, "'{' without 'camera' before it (expected 'camera {')")
            cur = CameraBlock(path, pending_open)
            blocks.append(cur)
            pending_open = None
            continue
        if pending_open is not None:
            raise LibratError(path, pending_open, "expected '{' after 'camera'")
        if piece == "}":
            if cur is None:
                raise LibratError(path, n, "'}' without an open 'camera {' block")
            cur = None
            continue
        if piece.lower() == "camera":
            if cur is not None:
                raise LibratError(path, cur.line, "this 'camera {' block is not closed: '}' missing before the "
                                                  f"next 'camera' at line {n}")
            pending_open = n
            continue
        if cur is None:
            raise LibratError(path, n, f"'{piece}' outside a 'camera {{ ... }}' block")
        if "=" not in piece:
            raise LibratError(path, n, f"expected 'key = value', got '{piece}' (librat skips such a line "
                                       "silently; write the value, e.g. 'geometry.perspective = TRUE;')")
        lhs, rhs = piece.split("=", 1)
        words = lhs.split()
        if len(words) != 1:
            raise LibratError(path, n, f"expected one key before '=', got '{lhs.strip()}'")
        key = words[0]
        low = key.lower()
        if low not in CAMERA_KEYS:
            if low == "spectral.wavebands":
                raise LibratError(path, n, "spectral.wavebands: librat no longer reads wavebands from a camera "
                                           "file (it rejects this key); give -RATsensor_wavebands FILE")
            close = difflib.get_close_matches(low, list(CAMERA_KEYS), n=1, cutoff=0.75)
            hint = f" (did you mean '{CAMERA_KEYS[close[0]]}'?)" if close else ""
            raise LibratError(path, n, f"unknown camera key '{key}'{hint}")
        try:
            vals = _values(rhs)
        except ValueError:
            raise LibratError(path, n, "unterminated string") from None
        if not vals:
            warnings.append(f"{path}:{n}: '{key}' has no value: librat ignores the statement, "
                            "and so does the converter")
            continue
        if len(vals) < _MIN_VALUES.get(low, 1):
            raise LibratError(path, n, f"{CAMERA_KEYS[low]} needs {_MIN_VALUES[low]} values, got {len(vals)}")
        if low in cur.entries:
            warnings.append(f"{path}:{n}: {CAMERA_KEYS[low]} given again (line {cur.entries[low].line}); "
                            "the last one counts")
        cur.entries[low] = CameraEntry(CAMERA_KEYS[low], vals, n)
    if pending_open is not None:
        raise LibratError(path, pending_open, "expected '{' after 'camera'")
    if cur is not None:
        raise LibratError(path, cur.line, "this 'camera {' block is not closed: '}' missing at the end of the file")
    if not blocks:
        raise LibratError(path, 1, "no 'camera { ... }' block in this file")
    first = next((p for p in pieces), None)
    if first is not None and (first[1] != 1 or first[0].lower() != "camera"):
        warnings.append(f"{path}:1: librat reads a camera file only if its first line starts with 'camera' "
                        "(otherwise it ignores the file and uses its defaults); converted as written")
    if len(blocks) > 1:
        warnings.append(f"{path}: {len(blocks)} camera blocks: librat reads one camera per file (it would merge "
                        "these, later keys winning); converted as one camera per block")
    return blocks, warnings


def read_camera_file(path: PathLike) -> Tuple[List[CameraBlock], List[str]]:
    """Reads a librat camera or light file: (blocks, warnings). Raises LibratError."""
    p = os.fspath(path)
    try:
        with open(p, encoding="utf-8", errors="replace") as f:
            text = f.read()
    except OSError as e:
        raise LibratError(p, 0, f"cannot read the file ({e.strerror})") from None
    return parse_camera_text(text, p)


# --------------------------------------------------------------------------------------------
# Command-line options (librat src/fratP.c, RATparse/RATparser): '-RATx', '-ratx', '--x' and the
# old '-x' forms; librat dispatches on the first letter after the prefix.
# --------------------------------------------------------------------------------------------

@dataclasses.dataclass
class LibratOptions:
    """librat's command-line state, with librat's defaults."""

    max_order: int = 1            # -RATm (librat default 1: first order only)
    max_order_given: bool = False
    black_sky: bool = False       # -RATblack
    seed: Optional[int] = None    # -RATr (librat default 1)
    wavebands: List[str] = dataclasses.field(default_factory=list)  # -RATsensor_wavebands FILE...
    direct: Optional[str] = None  # -RATdirect FILE
    skymap: Optional[str] = None  # -RATskymap FILE
    rows_cols: Optional[Tuple[int, int]] = None  # -RATs ROWS COLS
    text: List[str] = dataclasses.field(default_factory=list)  # the options as given
    warnings: List[str] = dataclasses.field(default_factory=list)


_OPTION_HELP = ("-RATm N, -RATblack, -RATr SEED, -RATsensor_wavebands FILE, -RATdirect FILE, -RATskymap FILE, "
                "-RATs ROWS COLS, -RATsun_fov 0, -RATl, -RATn, -RATv [0|1], -RATtolerance X, -RATblockSize N, "
                "-RATstoreVertex N")


def parse_options(args: Sequence[str], where: str = "librat options") -> LibratOptions:
    """Parses librat command-line options (without the scene file). Raises LibratError for
    options that have no libararat equivalent or are malformed; harmless ones become warnings."""
    args = [str(a) for a in args]
    o = LibratOptions(text=list(args))

    def fail(opt: str, msg: str) -> LibratError:
        return LibratError(where, 0, f"{opt}: {msg}")

    def take_int(i: int, opt: str) -> int:
        if i + 1 >= len(args):
            raise fail(opt, "needs an integer argument")
        try:
            return int(args[i + 1])
        except ValueError:
            raise fail(opt, f"needs an integer argument, got '{args[i + 1]}'") from None

    def take_float(i: int, opt: str) -> float:
        if i + 1 >= len(args):
            raise fail(opt, "needs a number")
        try:
            return float(args[i + 1])
        except ValueError:
            raise fail(opt, f"needs a number, got '{args[i + 1]}'") from None

    i = 0
    while i < len(args):
        a = args[i]
        if a.startswith("--"):
            name = a[2:]
        elif a.startswith("-RAT") or a.startswith("-rat"):
            name = a[4:]
        elif a.startswith("-U"):
            if a == "-Useless":
                o.warnings.append(f"{a}: librat's example user option does nothing; ignored")
                i += 1
                continue
            if a == "-UsetSun":
                raise fail(a, "sets librat's sun vector for the stdin ray-tree modes; with a light file the "
                              "light sets the sun; no equivalent here (give --light)")
            raise fail(a, "unknown user option (librat's start program knows -Useless and -UsetSun)")
        elif a.startswith("-") and len(a) > 1:
            name = a[1:]  # librat's old-style options
        else:
            raise fail(a, "unexpected argument (give the scene file as SCENE, not among the librat options)")
        c = name[:1]
        if name.lower().startswith("lidar"):
            raise fail(a, "lidar has no libararat equivalent yet (librat itself reads -RATl... as -RATl, "
                          "the local-coordinates flag; its lidar mode is set in the camera file)")
        if c == "m":
            n = take_int(i, a)
            if n < 1:
                raise fail(a, f"{n}: librat then traces no scattering at all; give N >= 1 "
                              "(libararat's max_order 0 means unlimited)")
            if name != "m":
                o.warnings.append(f"{a}: read as -RATm (librat matches options by their first letter)")
            o.max_order, o.max_order_given = n, True
            i += 2
        elif c == "l":
            o.warnings.append(f"{a}: librat's local-coordinates flag (on by default) has no effect on the "
                              "result; ignored")
            i += 1
        elif c == "r":
            n = take_int(i, a)
            if n < 0:
                raise fail(a, f"{n}: libararat's seed must be >= 0")
            o.seed = n
            i += 2
        elif c == "b":
            if name[:2] == "bl":
                o.black_sky = True
                i += 1
            else:
                take_int(i, a)
                o.warnings.append(f"{a} {args[i + 1]}: librat's vertex block size (memory) has no equivalent; ignored")
                i += 2
        elif c == "s":
            if name == "storeVertex":
                take_int(i, a)
                o.warnings.append(f"{a} {args[i + 1]}: librat's vertex store size (memory) has no equivalent; ignored")
                i += 2
            elif name[:3] == "sen":
                j = i + 1
                files = []
                while j < len(args) and not args[j].startswith("-"):
                    files.append(args[j])
                    j += 1
                if not files:
                    raise fail(a, "needs a waveband file")
                if len(files) > 1:
                    o.warnings.append(f"{a}: librat reads only the first waveband file ({files[0]}); "
                                      f"ignored: {' '.join(files[1:])}")
                o.wavebands = files
                i = j
            elif name == "sun_fov":
                v = take_float(i, a)
                if v != 0:
                    raise fail(a, f"{args[i + 1]}: librat's finite-sun sampling has no verified equivalent; set "
                                  "sun.half_angle_deg in the job yourself (the solar disc is 0.2665 degrees)")
                i += 2
            elif name == "sun_position":
                raise fail(a, "a sun at a finite position (librat's lidar/point-source mode) has no libararat "
                              "equivalent; the sun is a direction (give --light)")
            elif name == "s":
                r = take_int(i, a)
                if i + 2 >= len(args):
                    raise fail(a, "needs ROWS COLS")
                try:
                    cc = int(args[i + 2])
                except ValueError:
                    raise fail(a, f"needs ROWS COLS, got '{args[i + 2]}'") from None
                o.rows_cols = (r, cc)
                i += 3
            elif name == "skymap":
                if i + 1 >= len(args):
                    raise fail(a, "needs a sky map file")
                o.skymap = args[i + 1]
                i += 2
            else:
                raise fail(a, f"unknown librat option (librat knows {_OPTION_HELP})")
        elif c == "d":
            if i + 1 >= len(args) or args[i + 1].startswith("-"):
                raise fail(a, "needs a direct-irradiance file")
            o.direct = args[i + 1]
            i += 2
        elif c == "t":
            if name == "tolerance":
                take_float(i, a)
                o.warnings.append(f"{a} {args[i + 1]}: librat's ray-length tolerance has no equivalent; ignored")
                i += 2
            else:
                o.warnings.append(f"{a}: librat accepts and ignores it; ignored")
                i += 1
        elif c == "h":
            raise fail(a, "librat prints its usage and exits: nothing to convert")
        elif c == "v":
            if i + 1 < len(args) and args[i + 1] in ("0", "1"):
                i += 1
            o.warnings.append(f"{a}: librat's verbose flag; ignored (ararat prints progress unless -q)")
            i += 1
        elif c == "n":
            o.warnings.append(f"{a}: librat interpolates the scene's vertex normals (!n) only with this flag; "
                              "libararat always uses them when the scene has them; nothing to set")
            i += 1
        else:
            raise fail(a, f"unknown librat option (librat knows {_OPTION_HELP})")
    return o


def _librat_file(name: str, env: Optional[str], what: str) -> str:
    """A file as librat opens it: as given (from the current folder), else in $env/."""
    if os.path.isfile(name):
        return os.path.abspath(name)
    if env and os.environ.get(env) and not os.path.isabs(name):
        alt = os.path.join(os.environ[env], name)
        if os.path.isfile(alt):
            return os.path.abspath(alt)
    tail = f" nor in ${env} ({os.environ[env]})" if env and os.environ.get(env) else ""
    raise LibratError(name, 0, f"{what} not found (looked in the current folder{tail})")


def read_wavebands(path: PathLike) -> List[float]:
    """Reads a librat waveband file (src/sensor_rsr.c: every line ``%d %lf``, an index and a
    wavelength in nm; each line is one impulse band). Blank and '#' lines are skipped here
    (librat rejects them). Returns the wavelengths in file order."""
    p = os.fspath(path)
    try:
        with open(p, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise LibratError(p, 0, f"cannot read the waveband file ({e.strerror})") from None
    bands: List[float] = []
    for n, raw in enumerate(lines, start=1):
        s = raw.split("#", 1)[0].split()
        if not s:
            continue
        try:
            int(s[0])
            w = float(s[1])
        except (ValueError, IndexError):
            raise LibratError(p, n, "expected 'index wavelength_nm' (librat reads '%d %lf'), "
                                    f"got '{raw.strip()}'") from None
        if not (math.isfinite(w) and w > 0):
            raise LibratError(p, n, f"wavelength {s[1]}: libararat's bands must be > 0 nm")
        bands.append(w)
    if not bands:
        raise LibratError(p, 0, "no bands in the waveband file")
    if len(bands) > 64:
        raise LibratError(p, 0, f"{len(bands)} bands: libararat renders at most 64 bands per run")
    return bands


def _check_spectrum_file(p: str) -> Tuple[float, float]:
    """Checks a -RATdirect file against libararat's spectrum reader ('wavelength_nm value' rows,
    increasing wavelengths, values >= 0); returns the first row (what librat uses)."""
    try:
        with open(p, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise LibratError(p, 0, f"cannot read the direct-irradiance file ({e.strerror})") from None
    rows: List[Tuple[float, float]] = []
    for n, raw in enumerate(lines, start=1):
        f = raw.split("#", 1)[0].replace(",", " ").replace(";", " ").split()
        if not f:
            continue
        try:
            x, y = float(f[0]), float(f[1])
        except (ValueError, IndexError):
            raise LibratError(p, n, "libararat reads every non-comment line as 'wavelength_nm value' "
                                    "(librat skips lines it cannot read): put '#' before this line") from None
        if rows and not x > rows[-1][0]:
            raise LibratError(p, n, "wavelengths must increase")
        if y < 0:
            raise LibratError(p, n, "negative irradiance")
        rows.append((x, y))
    if not rows:
        raise LibratError(p, 0, "no data rows")
    return rows[0]


def read_stdin_commands(path: PathLike) -> Tuple[Optional[str], Optional[str], List[str]]:
    """Reads librat's standard-input commands (src/start.c): returns (camera file, light file,
    warnings) from '14 camera light' (or '13' = camera.dat light.dat). Codes that only print
    are warnings; codes that trace something else (ray trees, volumes, height maps, ...) are
    errors."""
    p = os.fspath(path)
    try:
        with open(p, encoding="utf-8", errors="replace") as f:
            lines = f.read().splitlines()
    except OSError as e:
        raise LibratError(p, 0, f"cannot read the file ({e.strerror})") from None
    toks: List[Tuple[str, int]] = [(t, n) for n, line in enumerate(lines, start=1) for t in line.split()]
    warnings: List[str] = []
    names = {2: "print sun vectors", 4: "print wavebands", 7: "print materials", 9: "print materials used",
             11: "print the bounding box", 12: "nothing"}
    fatal = {3: "set wavebands by number (use -RATsensor_wavebands)", 5: "read an object file (give SCENE)",
             6: "trace one ray tree", 8: "object/volume statistics", 10: "set verbosity (interactive)",
             15: "orders-format post-processing", 16: "height map"}
    i = 0

    def arg(k: int) -> str:
        if i + k >= len(toks):
            raise LibratError(p, toks[i][1], f"code {toks[i][0]}: missing arguments")
        return toks[i + k][0]

    while i < len(toks):
        t, n = toks[i]
        try:
            code = int(t)
        except ValueError:
            raise LibratError(p, n, f"expected a command code (a number), got '{t}'") from None
        if code == 0:
            return None, None, warnings
        if code in (13, 14):
            cam, light = ("camera.dat", "light.dat") if code == 13 else (arg(1), arg(2))
            rest = toks[i + (1 if code == 13 else 3):]
            if rest:
                warnings.append(f"{p}:{rest[0][1]}: librat exits after code {code}; the commands after it are ignored")
            return cam, light, warnings
        if code == 1:
            k = int(arg(1))
            warnings.append(f"{p}:{n}: code 1 (sun vectors): the light file sets the sun in code 14; ignored")
            i += 2 + 3 * k
            continue
        if code in names:
            warnings.append(f"{p}:{n}: code {code} ({names[code]}): only prints; ignored")
            i += 1
            continue
        raise LibratError(p, n, f"code {code}" + (f" ({fatal[code]})" if code in fatal else "")
                          + ": no libararat equivalent; only '14 camera light' (and '13') convert")
    return None, None, warnings


# --------------------------------------------------------------------------------------------
# Camera geometry, following RATreadACameraFile and RATloadCamera (src/ratFront.c).
# --------------------------------------------------------------------------------------------

def _librat_direction(zenith: float, azimuth: float) -> Tuple[float, float, float]:
    """librat's unit vector from the target towards the camera (or sun): Z rotated about
    X-rotated-by-azimuth by the zenith, i.e. (sin z sin a, -sin z cos a, cos z)."""
    z, a = math.radians(zenith), math.radians(azimuth)
    return (math.sin(z) * math.sin(a), -math.sin(z) * math.cos(a), math.cos(z))


def _clean(x: float, digits: int = 9) -> float:
    """Rounds away float noise (acos(cos 30 deg) = 30.000000000000004) and -0.0."""
    y = round(float(x), digits)
    return 0.0 if y == 0 else y


def _our_angles(d: Sequence[float], librat_azimuth: float) -> Tuple[float, float]:
    """(zenith, azimuth clockwise from north) of the unit vector d."""
    zen = math.degrees(math.acos(max(-1.0, min(1.0, d[2]))))
    if math.hypot(d[0], d[1]) < 1e-12:
        az = (180.0 - librat_azimuth) % 360.0
    else:
        az = math.degrees(math.atan2(d[0], d[1])) % 360.0
    zen, az = _clean(zen), _clean(az) % 360.0
    return zen, _clean(az)


@dataclasses.dataclass
class CameraGeometry:
    """What librat makes of one camera block (in librat's terms, plus libararat's angles)."""

    block: CameraBlock
    kind: str                      # "orthographic" | "perspective" | "diffuse"
    zenith: float                  # librat's (possibly from location/lookAt)
    azimuth: float                 # librat's
    twist: float
    direction: Tuple[float, float, float]   # target -> camera
    view_zenith: float             # libararat
    view_azimuth: float            # libararat, clockwise from north
    location: Tuple[float, float, float]    # librat's focal point
    centre: Tuple[float, float, float]      # the point the central ray passes through
    dims: Tuple[float, float]      # imaging-plane dimensions
    n_pixels: int
    rpp: int
    image_size: Tuple[int, int]    # librat's nS[0] (columns) x nS[1] (rows)
    fov_deg: Optional[float] = None  # perspective: full angle across the columns
    notes: List[str] = dataclasses.field(default_factory=list)
    warnings: List[str] = dataclasses.field(default_factory=list)


def camera_geometry(b: CameraBlock, rows_cols: Optional[Tuple[int, int]] = None,
                    role: str = "camera") -> CameraGeometry:
    """Works out a camera's type, direction, position, footprint and image size as librat does
    (RATreadACameraFile, then RATloadCamera). ``role`` is "camera" or "light"."""
    notes: List[str] = []
    warns: List[str] = []
    focal = 0.0
    ortho = 1
    zoom = 0.0
    # the keys that set the camera type, in file order (later ones win, as in librat)
    typed = sorted((e for e in b.entries.values() if e.key.lower() in (
        "geometry.fieldofview", "geometry.perspective", "geometry.orthographic", "geometry.diffuse",
        "geometry.focallength", "geometry.zoom")), key=lambda e: e.line)
    for e in typed:
        k = e.key.lower()
        if k == "geometry.fieldofview":
            focal = -b.number(e.key, 0.0)
        elif k == "geometry.perspective":
            focal, ortho = 0.0, 0
            if e.values[0].lower() in ("false", "0", "no"):
                warns.append(f"{b.path}:{e.line}: geometry.perspective = {e.values[0]}: librat makes the camera "
                             "perspective whatever the value; converted as perspective")
        elif k == "geometry.orthographic":
            focal, ortho = 0.0, 1
        elif k == "geometry.diffuse":
            focal, ortho = 0.0, -1
        elif k == "geometry.focallength":
            focal, ortho = b.number(e.key, 0.0), 0
        elif k == "geometry.zoom":
            zoom, ortho = b.number(e.key, 0.0), 0
    zen = b.number("geometry.zenith", 0.0)
    az = b.number("geometry.azimuth", 0.0)
    twist = b.number("geometry.twist", 0.0)
    boom = b.number("geometry.boomLength", -1.0)
    ideal_key = "geometry.idealArea" if b.get("geometry.idealArea") else "geometry.dimensionToView"
    do_ideal = b.get(ideal_key) is not None
    ideal = b.number(ideal_key, 0.0)
    ie = b.get(ideal_key)
    if ie is not None and len(set(ie.values)) > 1:
        warns.append(f"{b.path}:{ie.line}: {ideal_key} = {', '.join(ie.values)}: librat uses only the first "
                     f"value (a {ie.values[0]} x {ie.values[0]} square)")
    look = b.vector("geometry.lookAt", 3)
    loc_given = b.vector("geometry.location", 3)
    dims = b.vector("geometry.imagingPlaneDimensions", 2) or [-1.0, -1.0]
    n_pixels = b.integer("samplingCharacteristics.nPixels", -1)
    n_rows = b.integer("samplingCharacteristics.nRows", -1)
    n_cols = b.integer("samplingCharacteristics.nCols", -1)
    rpp = b.integer("samplingCharacteristics.rpp", 1)
    if rows_cols:
        n_rows, n_cols = rows_cols
    if n_pixels == -1:
        n_pixels = n_rows * n_cols if n_rows > 0 and n_cols > 0 else 1
    if n_pixels < 1:
        raise b.error("samplingCharacteristics.nPixels", f"{n_pixels} pixels: give at least 1")
    if rpp < 1:
        raise b.error("samplingCharacteristics.rpp", f"rpp = {rpp}: give at least 1 ray per pixel")

    loc = [0.0, 0.0, 0.0]
    centre: Optional[List[float]] = None
    if look is not None:
        if loc_given is not None:
            v = [loc_given[i] - look[i] for i in range(3)]
            m = math.sqrt(sum(x * x for x in v))
            if m == 0:
                raise b.error("geometry.location", "geometry.location equals geometry.lookAt: no direction")
            v = [x / m for x in v]
            boom = m
            zen = math.degrees(math.acos(max(-1.0, min(1.0, v[2]))))
            az = math.degrees(math.atan2(v[0], -v[1]))
            loc = list(loc_given)
            centre = list(look)
            notes.append(f"zenith {_clean(zen)} and azimuth {_clean(az)} (librat) from geometry.location "
                         "and geometry.lookAt")
        elif boom > 0:
            f = _librat_direction(zen, az)
            loc = [look[i] + boom * f[i] for i in range(3)]
            centre = list(look)
        elif boom == -1 and focal == 0 and zoom == 0:
            centre = [0.0, 0.0, 0.0]  # librat leaves the camera at the origin
            if role == "camera" and any(abs(x) > 0 for x in look):
                warns.append(f"{b.path}:{b.get('geometry.lookAt').line}: librat ignores geometry.lookAt for an "
                             "orthographic camera without geometry.boomLength (its view rays pass through the "
                             "origin): the footprint is centred on the origin as in librat; add "
                             "geometry.boomLength to centre it on lookAt")
        else:
            raise b.error("geometry.lookAt", "geometry.lookAt needs geometry.boomLength (> 0) or geometry.location "
                                            "for this camera (librat reports the same and puts it at the origin)")
    elif boom == -1 and focal == 0 and zoom == 0:
        if loc_given is not None:
            f = _librat_direction(zen, az)
            t = loc_given[2] / f[2] if f[2] != 0 else 1000.0
            loc = list(loc_given)
            centre = [loc_given[i] - t * f[i] for i in range(3)]
        else:
            centre = [0.0, 0.0, 0.0]
    elif loc_given is not None:
        loc = list(loc_given)
    if zoom > 0:
        focal = -math.degrees(2 * math.atan2(1.0, zoom))
    fov: Optional[float] = None
    cz = abs(math.cos(math.radians(zen)))
    if do_ideal:
        if ideal <= 0:
            raise b.error(ideal_key, f"{ideal_key} must be > 0")
        if ortho in (1, -1):
            dims = [ideal, ideal * cz]
        elif boom > 0 and zoom == 0 and focal == 0:
            dims = [1.0, cz]
            focal = boom / ideal
        elif focal < 0 or zoom > 0:
            raise b.error(ideal_key, "geometry.idealArea with geometry.fieldOfView or geometry.zoom: librat "
                                     "recomputes boomLength and the focal length inconsistently here; give the "
                                     "field of view, or idealArea with boomLength, not both")
        elif boom > 0 and focal > 0:
            dims = [focal * ideal / boom, focal * ideal * cz / boom]
    elif focal < 0:
        ortho = 0
        if dims[0] < 0:
            dims[0] = 1.0
        fov_in = -focal
        focal = abs(0.5 * dims[0] / math.tan(math.radians(fov_in / 2)))
        aspect = 1.0
        if dims[1] > 0:
            aspect = dims[0] / dims[1]
        elif n_rows > 0 and n_cols != n_rows:
            aspect = n_cols / n_rows
        dims[1] = dims[0] / aspect
        if look is not None and boom > 0:
            f = _librat_direction(zen, az)
            loc = [look[i] + boom * f[i] for i in range(3)]
            centre = list(look)
        elif loc_given is not None:
            f = _librat_direction(zen, az)
            t = loc_given[2] / f[2] if f[2] != 0 else 1000.0
            loc = list(loc_given)
            centre = [loc_given[i] - t * f[i] for i in range(3)]
    if role == "light" and ortho != 1:
        raise b.error(None, "a " + ("diffuse" if ortho == -1 else "perspective") + " light is librat's finite "
                            "(point) source at a position: libararat's sun is a direction; make the light "
                            "orthographic (no geometry.perspective, fieldOfView, zoom, focalLength or diffuse)")
    if ortho == 1:
        kind = "orthographic"
    elif ortho == -1:
        kind = "diffuse"
    else:
        kind = "perspective"
        if focal <= 0:
            raise b.error(None, "perspective camera without a field of view: give geometry.fieldOfView, "
                                "geometry.zoom, geometry.focalLength with geometry.imagingPlaneDimensions, or "
                                "geometry.idealArea with geometry.boomLength")
        if dims[0] <= 0 or dims[1] <= 0:
            raise b.error("geometry.focalLength", "geometry.focalLength needs geometry.imagingPlaneDimensions "
                                                  "(or geometry.idealArea with geometry.boomLength)")
        fov = math.degrees(2 * math.atan(dims[0] / (2 * focal)))
        if centre is None:
            if loc_given is None and look is None:
                raise b.error(None, "perspective camera without a position: give geometry.lookAt with "
                                    "geometry.boomLength, or geometry.location (librat would put it at the origin)")
            f = _librat_direction(zen, az)
            centre = [loc[i] - f[i] for i in range(3)]
    aspect = abs(dims[0] / dims[1]) if dims[1] != 0 else 1.0
    size = (int(math.sqrt(n_pixels * aspect) + 0.5), int(math.sqrt(n_pixels / aspect) + 0.5))
    size = (max(1, size[0]), max(1, size[1]))
    d = _librat_direction(zen, az)
    vz, va = _our_angles(d, az)
    return CameraGeometry(block=b, kind=kind, zenith=zen, azimuth=az, twist=twist, direction=d,
                          view_zenith=vz, view_azimuth=va, location=tuple(loc), centre=tuple(centre or (0.0, 0.0, 0.0)),
                          dims=(dims[0], dims[1]), n_pixels=n_pixels, rpp=rpp, image_size=size, fov_deg=fov,
                          notes=notes, warnings=warns)


_IGNORED_CAMERA_KEYS = {
    "samplingpattern.form": "the sampling pattern (PSF) over the footprint; libararat samples the target uniformly",
    "samplingpattern.centre": "the PSF centre", "samplingpattern.size": "the PSF grid size",
    "samplingpattern.sd": "the PSF width", "samplingpattern.threshold": "the PSF threshold",
    "samplingpattern.read": "reading a PSF", "samplingpattern.ipimage": "a PSF input image",
    "samplingpattern.samplecountimage": "a PSF diagnostic image", "samplingpattern.opimage": "a PSF diagnostic image",
    "samplingpattern.gridmap": "a PSF diagnostic image", "samplingpattern.modulationmap": "a PSF diagnostic image",
    "result.samplingimage": "the image of the sampling pattern", "result.nscatteredimages": "per-order images",
    "result.scatteredimage": "per-order images", "result.integral.compress": "compression of the results",
}


# --------------------------------------------------------------------------------------------
# The conversion.
# --------------------------------------------------------------------------------------------

@dataclasses.dataclass
class Conversion:
    """A converted job: ``job`` (TOML tables as dicts), ``warnings``, per-key ``comments``
    ("table.key" -> text) and ``header`` lines; :meth:`to_toml` renders it."""

    job: Dict[str, Dict[str, Any]]
    warnings: List[str] = dataclasses.field(default_factory=list)
    comments: Dict[str, str] = dataclasses.field(default_factory=dict)
    header: List[str] = dataclasses.field(default_factory=list)

    def to_toml(self) -> str:
        """The job as TOML text, with the header, defaults and warnings as comments."""
        return to_toml(self)


def _rel(path: str, base: str) -> str:
    """``path`` relative to ``base`` (posix separators), absolute if on another drive."""
    try:
        r = os.path.relpath(os.path.abspath(path), base)
    except ValueError:
        return os.path.abspath(path)
    return r.replace(os.sep, "/")


def _image_name(name: str, where: Tuple[str, int], warnings: List[str], key: str) -> str:
    """librat's image name (HIPS or ENVI by extension) as an EXR/TIFF name."""
    root, ext = os.path.splitext(name)
    if ext.lower() in (".exr", ".tif", ".tiff"):
        return name
    new = root + ".exr"
    warnings.append(f"{where[0]}:{where[1]}: {key} = \"{name}\": libararat writes OpenEXR or TIFF, not HIPS/ENVI; "
                    f"written as {new}")
    return new


def _views_grid(geoms: List[CameraGeometry]) -> Tuple[List[float], List[float]]:
    """(zeniths, azimuths) whose grid (zenith 0 once) is exactly the cameras' views."""
    zs: List[float] = []
    azs: List[float] = []
    for g in geoms:
        if g.view_zenith not in zs:
            zs.append(g.view_zenith)
        if g.view_zenith != 0 and g.view_azimuth not in azs:
            azs.append(g.view_azimuth)
    if not azs:
        azs = [geoms[0].view_azimuth]
    want = {(g.view_zenith, g.view_azimuth if g.view_zenith != 0 else None) for g in geoms}
    grid = {(z, a if z != 0 else None) for z in zs for a in (azs if z != 0 else [None])}
    if want != grid or len(want) != len(geoms):
        listing = ", ".join(f"{os.path.basename(g.block.path)}:{g.block.line} ({g.view_zenith:g}, {g.view_azimuth:g})"
                            for g in geoms)
        raise LibratError(geoms[0].block.path, geoms[0].block.line,
                          "the cameras' views do not form a zenith x azimuth grid (or repeat one), which one "
                          f"libararat brf sensor needs: {listing}; convert them in separate jobs")
    return zs, azs


def _orthographic_target(g: CameraGeometry) -> Tuple[List[float], float, Tuple[int, int], List[str]]:
    """The footprint of an orthographic camera as an axis-aligned target on the plane through
    its centre point, plus the BRF-map size (columns east, rows north) and warnings."""
    warns: List[str] = []
    b = g.block
    cz = math.cos(math.radians(g.zenith))
    along_x = abs(g.dims[0])            # along librat's camera X: (cos a, sin a, 0)
    across = abs(g.dims[1]) / cz        # along the horizontal perpendicular
    k = int(round(g.azimuth / 90.0)) % 2
    off = g.azimuth - 90.0 * round(g.azimuth / 90.0)
    half = (along_x / 2, across / 2) if k == 0 else (across / 2, along_x / 2)
    size = g.image_size if k == 0 else (g.image_size[1], g.image_size[0])
    if abs(off) > 1e-9 and abs(along_x - across) > 1e-9 * max(along_x, across):
        warns.append(f"{b.path}:{b.line}: librat's footprint is rotated by {_clean(off):g} degrees from the x/y "
                     "axes (it follows geometry.azimuth); the target is the axis-aligned rectangle of the same "
                     "size and centre")
    elif abs(off) > 1e-9:
        warns.append(f"{b.path}:{b.line}: librat's square footprint is rotated by {_clean(off):g} degrees (it follows "
                     "geometry.azimuth); the target is the axis-aligned square of the same size and centre")
    if abs(math.remainder(g.twist, 360.0)) > 1e-9:
        warns.append(f"{b.path}:{b.where('geometry.twist')[1]}: geometry.twist = {g.twist:g} rotates librat's "
                     "footprint (and image) about the view axis; libararat's target is not rotated")
    cx, cy, czz = g.centre
    target = [_clean(cx - half[0]), _clean(cy - half[1]), _clean(cx + half[0]), _clean(cy + half[1])]
    return target, _clean(czz), size, warns


def convert(scene: PathLike, cameras: Union[PathLike, Sequence[PathLike]], light: Optional[PathLike] = None,
            options: Sequence[str] = (), matlibs: Sequence[PathLike] = (), job_path: Optional[PathLike] = None,
            stdin: Optional[PathLike] = None) -> Conversion:
    """Converts a librat run to a libararat job.

    scene: the object file (librat's last argument); cameras: one camera file or several (each
    block a camera); light: the light file (None: librat's default overhead sun, with a warning);
    options: librat's command-line options, e.g. ["-RATm", "20", "-RATsensor_wavebands", "wb.dat"];
    matlibs: material libraries for ``scene.materials`` (librat finds them through the scene's
    mtllib and $MATLIB); job_path: where the job will be written (relative paths in the job are
    made relative to its folder; default: the current folder); stdin: a file of librat's
    standard-input commands, read for '14 camera light' when cameras is empty.
    File names inside the options and camera files are read from the current folder (then
    $RSRLIB, $DIRECT_ILLUMINATION, $SKY_ILLUMINATION, $ARARAT_OBJECT), as librat does.
    Raises LibratError; returns a :class:`Conversion`.
    """
    warnings: List[str] = []
    comments: Dict[str, str] = {}
    base = os.path.dirname(os.path.abspath(os.fspath(job_path))) if job_path else os.getcwd()
    opts = parse_options(options)
    warnings += opts.warnings

    if isinstance(cameras, (str, os.PathLike)):
        cam_files: List[str] = [os.fspath(cameras)]
    else:
        cam_files = [os.fspath(c) for c in cameras]
    light_file = os.fspath(light) if light is not None else None
    if stdin is not None:
        s_cam, s_light, w = read_stdin_commands(stdin)
        warnings += w
        if s_cam is None:
            raise LibratError(os.fspath(stdin), 0, "no '14 camera light' command (nothing is traced)")
        if cam_files:
            warnings.append(f"{os.fspath(stdin)}: camera and light given on the command line; the stdin file's "
                            f"'{s_cam} {s_light}' is not used")
        else:
            cam_files = [s_cam]
            if light_file is None:
                light_file = s_light
    if not cam_files:
        raise LibratError("command line", 0, "no camera file (give --camera FILE)")

    # scene and materials
    scene_abs = _librat_file(os.fspath(scene), "ARARAT_OBJECT", "scene file")
    job: Dict[str, Dict[str, Any]] = {"scene": {"objects": _rel(scene_abs, base)}}
    if matlibs:
        libs = []
        for m in matlibs:
            mp = os.fspath(m)
            if not os.path.exists(mp):
                raise LibratError(mp, 0, "material library not found")
            libs.append(_rel(mp, base))
        job["scene"]["materials"] = libs if len(libs) > 1 else libs[0]

    # bands
    if not opts.wavebands:
        raise LibratError("librat options", 0, "no -RATsensor_wavebands: librat then runs one band without a "
                                               "wavelength (its material-order output); libararat needs wavelengths: "
                                               "give -RATsensor_wavebands FILE ('index wavelength_nm' lines)")
    wb = _librat_file(opts.wavebands[0], "RSRLIB", "waveband file (-RATsensor_wavebands)")
    job["spectral"] = {"bands_nm": read_wavebands(wb)}
    comments["spectral.bands_nm"] = f"from {os.path.basename(wb)} (-RATsensor_wavebands): impulse bands"

    # cameras
    geoms: List[CameraGeometry] = []
    for cf in cam_files:
        blocks, w = read_camera_file(cf)
        warnings += w
        for b in blocks:
            g = camera_geometry(b, opts.rows_cols, "camera")
            geoms.append(g)
    for g in geoms:
        b = g.block
        warnings += g.warnings
        for key in ("lidar.nBins", "lidar.binStart", "lidar.binStep", "lidar.pulseStart", "lidar.pulseSD",
                    "lidar.pulseSamples", "lidar.pulseLength", "lidar.pulseForm", "lidar.pulseOPFile",
                    "lidar.pulseIPFile"):
            e = b.get(key)
            if e is not None and not (key == "lidar.nBins" and b.integer(key, 0) == 0):
                raise b.error(key, f"{e.key}: lidar (distance bins, pulses) has no libararat equivalent yet")
        mode = b.text("result.integral.mode")
        if mode is not None:
            if mode.lower() == "distance":
                raise b.error("result.integral.mode", "result.integral.mode = \"distance\" is librat's lidar mode: "
                                                      "no libararat equivalent yet")
            if mode.lower() not in ("waveband", "scattering order"):
                raise b.error("result.integral.mode", f"result.integral.mode \"{mode}\": librat knows \"waveband\", "
                                                      "\"scattering order\" and \"distance\"")
        fmt = b.text("result.integral.format")
        if fmt is not None and fmt.lower() not in ("ascii", "binary"):
            raise b.error("result.integral.format", f"result.integral.format \"{fmt}\": librat knows ascii and binary")
        if g.kind == "diffuse":
            raise b.error("geometry.diffuse", "geometry.diffuse (librat's diffuse camera) has no libararat equivalent")
        ignored = [b.get(k).key for k in _IGNORED_CAMERA_KEYS if b.get(k) is not None]
        if fmt is not None and fmt.lower() == "binary":
            warnings.append(f"{b.path}:{b.where('result.integral.format')[1]}: result.integral.format = \"binary\": "
                            "libararat writes its results as JSON only")
        if ignored:
            warnings.append(f"{b.path}:{b.line}: ignored (no libararat equivalent): " + ", ".join(
                f"{k} ({_IGNORED_CAMERA_KEYS[k.lower()]})" for k in ignored))
    kinds = {g.kind for g in geoms}
    if len(kinds) > 1:
        raise LibratError(geoms[0].block.path, geoms[0].block.line,
                          "orthographic and perspective cameras in one job: a job has one sensor; convert "
                          "them separately")
    sensor: Dict[str, Any] = {}
    sampling: Dict[str, Any] = {}
    output: Dict[str, Any] = {}
    images = [(g, g.block.get("result.image")) for g in geoms if g.block.get("result.image") is not None]
    integrals = [(g, g.block.get("result.integral")) for g in geoms if g.block.get("result.integral") is not None]
    if "perspective" in kinds:
        if len(geoms) > 1:
            raise LibratError(geoms[1].block.path, geoms[1].block.line,
                              "more than one perspective camera: a job renders one; convert each camera separately")
        g = geoms[0]
        b = g.block
        if abs(math.remainder(g.twist, 360.0)) > 1e-9:
            raise b.error("geometry.twist", f"geometry.twist = {g.twist:g}: libararat's perspective camera has no "
                                            "roll (its image 'up' is +z, or north when looking straight down)")
        sensor["type"] = "perspective"
        sensor["position"] = [_clean(x) for x in g.location]
        sensor["look_at"] = [_clean(x) for x in g.centre]
        sensor["fov_deg"] = _clean(g.fov_deg or 0.0)
        sensor["pixels"] = [g.image_size[0], g.image_size[1]]
        sensor["samples_per_pixel"] = g.rpp
        src = f"{os.path.basename(b.path)}:{b.line}"
        comments["sensor.type"] = f"{src}: librat perspective camera"
        comments["sensor.position"] = "librat: geometry.lookAt + geometry.boomLength along (zenith, azimuth)" \
            if b.get("geometry.location") is None else "librat: geometry.location"
        comments["sensor.fov_deg"] = "full angle across the columns"
        comments["sensor.pixels"] = f"librat's image: {g.n_pixels} pixels at its aspect ratio"
        comments["sensor.samples_per_pixel"] = "samplingCharacteristics.rpp"
        if not (0 < sensor["fov_deg"] < 180):
            raise b.error(None, f"field of view {sensor['fov_deg']} degrees: libararat needs (0, 180)")
    else:
        zs, azs = _views_grid(geoms)
        for z, g in ((g.view_zenith, g) for g in geoms):
            if not 0 <= z < 90:
                raise g.block.error("geometry.zenith",
                                    f"view zenith {z:g} degrees: libararat's brf sensor needs [0, 90)")
        targets = []
        for g in geoms:
            t, zr, size, w = _orthographic_target(g)
            warnings += w
            targets.append((t, zr, size, g.n_pixels * g.rpp, g))
        t0 = targets[0]
        for t in targets[1:]:
            if t[0] != t0[0] or t[1] != t0[1]:
                raise LibratError(t[4].block.path, t[4].block.line,
                                  f"this camera's footprint {t[0]} (z = {t[1]}) differs from "
                                  f"{os.path.basename(t0[4].block.path)}:{t0[4].block.line}'s {t0[0]} "
                                  f"(z = {t0[1]}): one job has one target (without geometry.idealArea "
                                  "librat's footprint grows with the zenith)")
            if t[3] != t0[3]:
                raise LibratError(t[4].block.path, t[4].block.line,
                                  f"this camera traces {t[3]} rays (nPixels x rpp), "
                                  f"{os.path.basename(t0[4].block.path)}:{t0[4].block.line} traces {t0[3]}: "
                                  "one job has one rays_per_view")
        sensor["type"] = "brf"
        sensor["view_zenith_deg"] = zs
        sensor["view_azimuth_deg"] = azs
        sensor["target"] = t0[0]
        sensor["reference_z"] = t0[1]
        names = ", ".join(f"{os.path.basename(g.block.path)}:{g.block.line}" for g in geoms)
        comments["sensor.type"] = f"{names}: librat orthographic camera" + ("s" if len(geoms) > 1 else "")
        comments["sensor.view_azimuth_deg"] = "librat geometry.azimuth " + ", ".join(
            f"{_clean(g.azimuth):g}" for g in geoms) + " -> 180 - a (clockwise from north)"
        comments["sensor.target"] = "librat's footprint: geometry.idealArea square" if geoms[0].block.get(
            "geometry.idealArea") or geoms[0].block.get("geometry.dimensionToView") else \
            "librat's footprint: no geometry.idealArea, its default 1 x 1/cos(zenith) imaging plane"
        comments["sensor.reference_z"] = "the plane through librat's lookAt, where the footprint is defined"
        if not geoms[0].block.get("geometry.idealArea") and not geoms[0].block.get("geometry.dimensionToView") \
                and not geoms[0].block.get("geometry.imagingPlaneDimensions"):
            warnings.append(f"{geoms[0].block.path}:{geoms[0].block.line}: no geometry.idealArea: librat's "
                            "footprint is its default imaging plane, 1 x 1/cos(zenith) scene units; add "
                            "geometry.idealArea for a footprint of your choice")
        sampling["rays_per_view"] = t0[3]
        comments["sampling.rays_per_view"] = "samplingCharacteristics.nPixels x rpp"
        if images:
            sensor["pixels"] = [t0[2][0], t0[2][1]]
            if len({t[2] for t in targets}) > 1:
                warnings.append("result.image: librat's image size depends on each camera's zenith; libararat's BRF "
                                f"maps all have the first camera's {t0[2][0]} x {t0[2][1]} pixels")
            comments["sensor.pixels"] = "librat's image size (columns east, rows north here)"
            if any(abs(math.remainder(g.azimuth, 360.0)) > 1e-9 for g in geoms):
                warnings.append("result.image: libararat's BRF maps have columns east and rows north (top row north); "
                                "librat's images follow each camera's axes (columns along (cos a, sin a, 0) for "
                                "geometry.azimuth a), so they are rotated relative to each other")
    if images:
        g, e = images[0]
        name = _image_name(e.values[0], (g.block.path, e.line), warnings, "result.image")
        output["image"] = _rel(name, base)
        if len(images) > 1 and len({i[1].values[0] for i in images}) > 1:
            warnings.append(f"result.image: the cameras name different images; libararat writes one per view, "
                            f"named from the first ({output['image']}) as <stem>_vza<z>_vaa<a><ext>")
    if integrals:
        g, e = integrals[0]
        output["json"] = _rel(e.values[0] + ".json", base)
        comments["output.json"] = (f"librat's result.integral \"{e.values[0]}\" (.direct/.diffuse ASCII): here one "
                                   "JSON with single/multiple and by-order terms")
        if len({i[1].values[0] for i in integrals}) > 1:
            warnings.append("result.integral: the cameras name different result files; all views go to "
                            f"{output['json']}")

    # the light
    sun: Dict[str, Any] = {}
    if light_file is None:
        warnings.append("no light file: librat's default sun vector (0, 0, 1) is overhead; sun.zenith_deg = 0")
        sun["zenith_deg"] = 0.0
        sun["azimuth_deg"] = 0.0
        comments["sun.zenith_deg"] = "no light file: librat's default sun (0, 0, 1)"
    else:
        lblocks, w = read_camera_file(light_file)
        warnings += w
        if len(lblocks) > 1:
            raise LibratError(light_file, lblocks[1].line, "more than one light: libararat has one sun")
        lb = lblocks[0]
        lg = camera_geometry(lb, None, "light")
        warnings += lg.warnings
        for k in list(lb.entries):
            if k.startswith("lidar."):
                raise lb.error(k, f"{lb.entries[k].key}: lidar pulses have no libararat equivalent yet")
        if not 0 <= lg.view_zenith < 90:
            raise lb.error("geometry.zenith", f"sun zenith {lg.view_zenith:g} degrees: libararat needs [0, 90)")
        unused = [lb.entries[k].key for k in lb.entries if k not in (
            "camera.name", "geometry.zenith", "geometry.azimuth", "geometry.lookat", "geometry.location",
            "geometry.orthographic", "geometry.boomlength") and not (k == "geometry.twist" and lg.twist == 0)]
        if unused:
            warnings.append(f"{lb.path}:{lb.line}: the light's direction is all libararat uses; ignored: "
                            + ", ".join(unused))
        sun["zenith_deg"] = lg.view_zenith
        sun["azimuth_deg"] = lg.view_azimuth
        comments["sun.azimuth_deg"] = (f"{os.path.basename(lb.path)}: librat geometry.azimuth {_clean(lg.azimuth):g}"
                                       f" -> 180 - a (clockwise from north)")
    if opts.direct:
        dp = _librat_file(opts.direct, "DIRECT_ILLUMINATION", "direct-irradiance file (-RATdirect)")
        first = _check_spectrum_file(dp)
        sun["irradiance"] = _rel(dp, base)
        comments["sun.irradiance"] = "-RATdirect: normal-incidence irradiance spectrum (librat stores it / pi)"
        if not opts.skymap:
            warnings.append(f"-RATdirect {opts.direct}: without a sky map librat uses only the file's first row "
                            f"({first[1]:g} at {first[0]:g} nm) for every band; libararat uses the whole spectrum "
                            f"(--set sun.irradiance={first[1]:g} reproduces librat)")
    else:
        sun["irradiance"] = math.pi
        comments["sun.irradiance"] = "librat's default sun: radiance term 1 = E/pi, so E = pi (normal incidence)"

    # sky
    if opts.black_sky:
        job["sky"] = {"radiance": 0.0}
        comments["sky.radiance"] = "-RATblack (libararat's default is also 0)"
    elif opts.skymap:
        sp = _librat_file(opts.skymap, "SKY_ILLUMINATION", "sky map (-RATskymap)")
        job["sky"] = {"radiance": _rel(sp, base)}
        comments["sky.radiance"] = "-RATskymap: CONVERT FIRST (see the warning)"
        warnings.append(f"-RATskymap {opts.skymap}: librat's sky map is a HIPS image with rows = zenith 0..90 degrees "
                        "and columns = azimuth anticlockwise from east relative to the sun's (the sun at the centre "
                        "column), one frame per wavelength; libararat reads EXR/TIFF/HDR with rows = zenith 0..90 and "
                        "columns = absolute azimuth clockwise from north, one channel per band: convert it and point "
                        "sky.radiance at the result before rendering")
    else:
        job["sky"] = {"radiance": 1.0}
        comments["sky.radiance"] = "librat's default sky: uniform radiance 1 (libararat's default is 0)"

    job["sun"] = sun
    job["sensor"] = sensor
    sampling["max_order"] = opts.max_order
    comments["sampling.max_order"] = (f"-RATm {opts.max_order}" if opts.max_order_given else
                                      "librat's default -RATm 1: first order only (libararat's default 0 = unlimited)")
    if opts.seed is not None:
        sampling["seed"] = opts.seed
        comments["sampling.seed"] = "-RATr (a different generator: the same seed gives other samples than librat)"
    job["sampling"] = sampling
    if output:
        job["output"] = output
    order = ["scene", "spectral", "sun", "sky", "sensor", "sampling", "output"]
    job = {k: job[k] for k in order if k in job}

    header = [
        "libararat job converted from a librat run by ararat.librat (scripts/librat2job); see docs/librat.md",
        f"  scene:   {_rel(scene_abs, base)}",
        "  camera:  " + ", ".join(_rel(c, base) for c in cam_files),
        f"  light:   {_rel(light_file, base) if light_file else '(none)'}",
        f"  options: {' '.join(opts.text) if opts.text else '(none)'}",
        "",
        "librat's defaults differ from libararat's; they are written out explicitly below:",
        "  sky    librat: uniform sky radiance 1 unless -RATblack;  libararat default: sky.radiance = 0",
        "  orders librat: -RATm 1 (first order only);              libararat default: max_order = 0 (unlimited)",
        "  sun    librat: normal irradiance pi unless -RATdirect;  libararat default: sun.irradiance = 1",
        "  angles librat azimuth a puts the camera/sun at (sin z sin a, -sin z cos a, cos z); libararat's",
        "         azimuth is clockwise from north: 180 - a (the hot spot stays where it was)",
        "  output librat writes <result.integral>.direct/.diffuse (ASCII) and HIPS images; libararat one",
        "         results JSON (brf = HDRF with a sky, single/multiple and by-order terms) and EXR/TIFF images",
    ]
    return Conversion(job=job, warnings=warnings, comments=comments, header=header)


def convert_text(camera: str, light: Optional[str] = None, options: Sequence[str] = ("-RATsensor_wavebands", "-"),
                 bands_nm: Sequence[float] = (550.0,), scene: str = "scene.obj") -> Conversion:
    """Converts camera (and light) *text* without files, for quick checks: the scene is named
    but not opened and the bands are given directly. Raises LibratError."""
    parse_camera_text(camera, "<camera>")
    if light is not None:
        parse_camera_text(light, "<light>")
    tmp = tempfile.mkdtemp(prefix="librat2job_")

    def named(text: str) -> str:
        for f, n in (("camera.dat", "<camera>"), ("light.dat", "<light>"), ("wavebands.dat", "<bands>")):
            text = text.replace(os.path.join(tmp, f), n)
        return text
    try:
        paths = {}
        for name, text in (("camera.dat", camera), ("light.dat", light), ("wavebands.dat",
                           "".join(f"{i} {b}\n" for i, b in enumerate(bands_nm))), (scene, "")):
            if text is None:
                continue
            p = os.path.join(tmp, os.path.basename(name))
            with open(p, "w", encoding="utf-8") as f:
                f.write(text)
            paths[name] = p
        opts = [paths["wavebands.dat"] if a == "-" else a for a in options]
        try:
            c = convert(paths[scene], paths["camera.dat"], paths.get("light.dat"), opts,
                        job_path=os.path.join(tmp, "job.toml"))
        except LibratError as e:
            raise LibratError(named(e.path), e.line, named(e.message)) from None
        c.job["scene"]["objects"] = scene
        c.warnings = [named(w) for w in c.warnings]
        c.header = [named(h) for h in c.header]
        return c
    finally:
        for f in os.listdir(tmp):
            os.remove(os.path.join(tmp, f))
        os.rmdir(tmp)


# --------------------------------------------------------------------------------------------
# TOML output and the command line.
# --------------------------------------------------------------------------------------------

def _toml_value(v: Any) -> str:
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, int):
        return str(v)
    if isinstance(v, float):
        if not math.isfinite(v):
            raise ValueError("non-finite number in the job")
        return repr(v)
    if isinstance(v, str):
        out = '"'
        for ch in v:
            if ch in '"\\':
                out += "\\" + ch
            elif ord(ch) < 0x20 or ch == "\x7f":
                out += f"\\u{ord(ch):04x}"
            else:
                out += ch
        return out + '"'
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(_toml_value(x) for x in v) + "]"
    raise TypeError(f"cannot write {type(v).__name__} to TOML")


def to_toml(conv: Conversion) -> str:
    """Renders a Conversion as TOML text: header and warnings as '#' comments, then the tables,
    each key with its origin as an end-of-line comment."""
    lines = ["# " + h if h else "#" for h in conv.header]
    if conv.warnings:
        lines.append("#")
        lines.append(f"# {len(conv.warnings)} warning(s): librat behaviour that is approximated or ignored:")
        for w in conv.warnings:
            lines.append("#   - " + w.replace("\n", " "))
    for table, kv in conv.job.items():
        lines.append("")
        lines.append(f"[{table}]")
        for k, v in kv.items():
            text = f"{k} = {_toml_value(v)}"
            c = conv.comments.get(f"{table}.{k}")
            lines.append(f"{text}  # {c}" if c else text)
    return "\n".join(lines) + "\n"


def write_job(conv: Conversion, path: PathLike) -> None:
    """Writes the job's TOML atomically: a temporary file in the same folder, then a rename, so
    an existing file is replaced only by a complete one."""
    p = os.path.abspath(os.fspath(path))
    folder = os.path.dirname(p)
    os.makedirs(folder, exist_ok=True)
    text = to_toml(conv)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(p) + ".", suffix=".tmp", dir=folder)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, p)
    except BaseException:
        try:
            os.remove(tmp)
        except OSError:
            pass
        raise


_EPILOG = """\
librat options go after '--', exactly as on librat's command line (without the scene file):
  -RATm N                  sampling.max_order = N      (librat default 1; libararat default 0 = unlimited)
  -RATblack                sky.radiance = 0            (librat default: uniform sky radiance 1)
  -RATsensor_wavebands F   spectral.bands_nm from F    ('index wavelength_nm' lines; required)
  -RATdirect F             sun.irradiance = "F"        (default: pi, librat's sun)
  -RATskymap F             sky.radiance = "F"          (must be converted to EXR/TIFF first: a warning says how)
  -RATr SEED               sampling.seed = SEED
  -RATs ROWS COLS          image rows and columns for cameras without nPixels
  -RATl -RATn -RATv -RATtolerance -RATblockSize -RATstoreVertex: no effect here (warnings)
  -RATsun_position, -RATlidar..., non-zero -RATsun_fov: errors (no equivalent)

Camera file: orthographic camera -> sensor.type = "brf" (zenith z, azimuth 180 - a; idealArea and
lookAt -> sensor.target; nPixels x rpp -> sampling.rays_per_view; result.image -> output.image);
perspective camera -> sensor.type = "perspective" (position = lookAt + boomLength along the view,
fov, pixels, samples_per_pixel). Light file -> [sun] zenith/azimuth. lidar.* and
result.integral.mode = "distance" are errors. Every approximation is a warning, printed and
written at the top of the job. Full tables: docs/librat.md.

Example (from the repository root):
  scripts/librat2job data/examples/plane/plane.obj --camera data/examples/librat/cam_ortho.dat \\
      --light data/examples/librat/light.dat -o out/librat/job.toml \\
      -- -RATm 5 -RATsensor_wavebands data/examples/librat/wavebands.dat
  build/bin/ararat render out/librat/job.toml -o out/librat/result.json

Exit status: 0 done, 1 bad or unconvertible input (one line 'file:line: message'; the output
file is not touched), 2 usage error.
"""


def main(argv: Optional[Sequence[str]] = None) -> int:
    """Command line: ``librat2job SCENE --camera CAM [--light LIGHT] [--matlib LIB] [-o JOB]
    [-- librat options]``. Returns the exit status (0 ok, 1 bad input, 2 usage)."""
    argv = list(sys.argv[1:] if argv is None else argv)
    if "--" in argv:
        k = argv.index("--")
        ours, rat = argv[:k], argv[k + 1:]
    else:
        ours, rat = argv, []
    parser = argparse.ArgumentParser(
        prog="librat2job",
        description="Convert a librat run (scene, camera and light files, command-line options) to a "
                    "libararat job file (TOML) for `ararat render`.",
        epilog=_EPILOG, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("scene", metavar="SCENE", help="the librat object file (librat's last argument)")
    parser.add_argument("--camera", action="append", default=[], metavar="CAM",
                        help="librat camera file (repeatable: orthographic cameras must form a zenith x azimuth grid)")
    parser.add_argument("--light", metavar="LIGHT",
                        help="librat light file (default: librat's overhead sun, with a warning)")
    parser.add_argument("--matlib", action="append", default=[], metavar="LIB",
                        help="material library for scene.materials (repeatable; default: the scene's mtllib)")
    parser.add_argument("--stdin", metavar="FILE",
                        help="librat's standard-input commands: the camera and light of '14 camera light'")
    parser.add_argument("-o", "--output", metavar="JOB", help="job file to write (default: print to stdout)")
    parser.add_argument("-q", "--quiet", action="store_true", help="do not print the warnings on stderr")
    stray = [a for a in ours if a.startswith("-RAT") or a.startswith("-rat")]
    if stray:
        parser.print_usage(sys.stderr)
        print("librat2job: error: put librat options after '--' "
              f"(e.g. librat2job SCENE --camera CAM -- {stray[0]} ...)", file=sys.stderr)
        return 2
    try:
        a = parser.parse_args(ours)
    except SystemExit as e:
        return int(e.code or 0)
    if not a.camera and not a.stdin:
        parser.print_usage(sys.stderr)
        print("librat2job: error: give --camera CAM (or --stdin FILE with '14 camera light')", file=sys.stderr)
        return 2
    try:
        conv = convert(a.scene, a.camera, a.light, rat, a.matlib, job_path=a.output, stdin=a.stdin)
        if not a.quiet:
            for w in conv.warnings:
                print(f"librat2job: warning: {w}", file=sys.stderr)
        if a.output:
            write_job(conv, a.output)
            if not a.quiet:
                print(f"librat2job: wrote {a.output}", file=sys.stderr)
        else:
            sys.stdout.write(conv.to_toml())
    except LibratError as e:
        print(f"librat2job: {e}", file=sys.stderr)
        return 1
    except OSError as e:
        print(f"librat2job: {e.filename or a.output}: {e.strerror}", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
