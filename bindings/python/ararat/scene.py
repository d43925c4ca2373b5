"""Scenes made from numpy arrays: :class:`Scene` (docs/python.md, "Scenes from numpy").

A :class:`Scene` holds what the scene reader makes of an extended-Wavefront file and its
material libraries (the C++ ``SceneDescription``), filled from arrays: discs, triangles,
spheres, cylinders, planes, DEMs from 2-D arrays, groups, prototypes and clones, and materials
from spectra. :func:`ararat.render` renders it directly (``ararat.render(job, scene=s)``); it is
built once and the build is kept until the scene changes, so renders at other sun or view
angles, bands or ray counts reuse it. ``Scene.read`` reads scene files; ``Scene.write`` writes
the dialect.
"""
from __future__ import annotations

import os
from typing import Any, Dict, Iterable, List, Optional, Sequence, Tuple, Union

import numpy as np

from . import _ararat
from ._errors import GeometryError

ArrayLike = Union[Sequence[float], np.ndarray]


class Group(int):
    """A group of a :class:`Scene` (an index; 0 is the scene's root). ``name``: its name."""

    def __new__(cls, index: int, name: str = "", definition: bool = False):
        g = super().__new__(cls, index)
        g.name = name
        g.definition = definition
        return g

    def __repr__(self) -> str:
        kind = "definition" if self.definition else "group"
        return f"<ararat.Group {int(self)}: {kind} {self.name!r}>"


def _rows(a: Any, k: int, what: str) -> np.ndarray:
    x = np.ascontiguousarray(np.asarray(a, dtype=float))
    if x.ndim == 1 and x.size == k:
        x = x.reshape(1, k)
    if x.ndim != 2 or x.shape[1] != k:
        raise GeometryError(f"{what} must be an array of shape (N, {k}) (got shape {np.shape(a)})")
    return x


def _group(g: Optional[int]) -> int:
    return 0 if g is None else int(g)


def transforms(translations: Optional[ArrayLike] = None, rotate_z_deg: Optional[ArrayLike] = None,
               scale: Optional[ArrayLike] = None, n: Optional[int] = None) -> np.ndarray:
    """(N, 4, 4) affine matrices p -> R_z S p + t, as :meth:`Scene.clones` takes them:
    ``translations`` (N, 3), ``rotate_z_deg`` (N,) or a number (counter-clockwise about +z, the
    dialect's ``Rz``), ``scale`` (N,), (N, 3) or a number. N comes from the arrays, or ``n``.

    >>> transforms(translations=[[1, 2, 3]], rotate_z_deg=90).round(12)[0]
    array([[ 0., -1.,  0.,  1.],
           [ 1.,  0.,  0.,  2.],
           [ 0.,  0.,  1.,  3.],
           [ 0.,  0.,  0.,  1.]])
    """
    t = None if translations is None else _rows(translations, 3, "translations")
    r = None if rotate_z_deg is None else np.asarray(rotate_z_deg, dtype=float)
    sc = None if scale is None else np.asarray(scale, dtype=float)
    counts = {len(t)} if t is not None else set()
    if r is not None and r.ndim > 0:
        counts.add(r.size)
    if sc is not None and sc.ndim > 0:
        counts.add(len(sc))
    if n is not None:
        counts.add(int(n))
    if len(counts) > 1:
        raise GeometryError(f"transforms: the arrays give different counts {sorted(counts)}")
    count = counts.pop() if counts else 1
    a = np.radians(np.broadcast_to(0.0 if r is None else r.ravel() if r.ndim else r, (count,)))
    if sc is None:
        s3 = np.ones((count, 3))
    elif sc.ndim == 2:
        s3 = _rows(sc, 3, "scale")
    else:
        s3 = np.repeat(np.broadcast_to(sc.ravel() if sc.ndim else sc, (count,))[:, None], 3, axis=1)
    if not np.all(np.isfinite(s3)) or np.any(s3 == 0):
        raise GeometryError("transforms: scale factors must be finite and non-zero")
    m = np.zeros((count, 4, 4))
    c, s = np.cos(a), np.sin(a)
    m[:, 0, 0], m[:, 0, 1] = c * s3[:, 0], -s * s3[:, 1]
    m[:, 1, 0], m[:, 1, 1] = s * s3[:, 0], c * s3[:, 1]
    m[:, 2, 2] = s3[:, 2]
    m[:, 3, 3] = 1.0
    if t is not None:
        m[:, :3, 3] = t
    return m


class Scene:
    """A scene in memory (the C++ ``SceneDescription``), filled from numpy arrays.

    Materials first (:meth:`material`, or :meth:`read_materials` / :meth:`parse_materials` for
    any material-library keyword), then primitives naming them. Every method checks its input
    and raises :class:`ararat.GeometryError` (a bad array, an unknown material or group) with the
    scene unchanged. ``WHITE`` and ``TRANSPARENT`` exist from the start, as in scene files.

    >>> import ararat, numpy as np
    >>> s = ararat.Scene("two leaves")
    >>> s.material("leaf", reflectance=0.45, transmittance=0.45)
    >>> s.material("soil", reflectance=0.2, ground=True)
    >>> s.plane(material="soil")
    >>> s.discs([[0, 0, 1], [0.5, 0, 1.2]], [[0, 0, 1], [0, 1, 1]], 0.1, material="leaf")
    >>> s.counts["discs"], s.counts["planes"]
    (2, 1)
    """

    def __init__(self, name: str = "<scene>", _native: Optional["_ararat.NativeScene"] = None) -> None:
        self._native = _native if _native is not None else _ararat.NativeScene(name)
        #: a periodic tile (x0, y0, x1, y1) the generator suggests, or None (set job.scene.tile)
        self.tile: Optional[Tuple[float, float, float, float]] = None
        #: the generator's parameters, as it used them ({} for a scene built by hand)
        self.params: Dict[str, Any] = {}

    # ---- files ---------------------------------------------------------------------------------

    @classmethod
    def read(cls, path: Union[str, "os.PathLike[str]"], materials: Iterable[str] = ()) -> "Scene":
        """Reads an object file with its ``mtllib`` and ``#include`` files, after the material
        libraries ``materials`` (as ``scene.materials`` of a job)."""
        return cls(_native=_ararat.NativeScene.read(os.fspath(path), [os.fspath(m) for m in materials]))

    def write(self, path: Union[str, "os.PathLike[str]"], matlib: Optional[str] = None, relative: bool = True,
              precision: int = 17) -> List[str]:
        """Writes the scene in the extended Wavefront dialect (docs/scene-format.md, "Writing
        scenes"): the object file ``path``, its material library (``matlib``; default: ``path``
        with the extension ``.matlib``), tabulated spectra and material maps beside the library,
        and each DEM made from an array as a GeoTIFF ``STEM.demK.tif`` beside the object file.
        Files are named relative to the file naming them (``relative``) or absolute. Numbers are
        exact (``precision`` 17 digits; fewer rounds the vertex coordinates). Every file goes to a
        temporary first and is renamed when all are complete. Returns the files written.
        ``Scene.read(path)`` gives this scene back: the same description, so the same renders to
        the last bit. Missing parent folders are made."""
        for f in (path, matlib):
            if f is not None and os.path.dirname(os.fspath(f)):
                os.makedirs(os.path.dirname(os.fspath(f)), exist_ok=True)
        return list(self._native.write(os.fspath(path), "" if matlib is None else os.fspath(matlib), bool(relative),
                                       int(precision)))

    def read_materials(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Loads a material library file (every keyword of docs/scene-format.md)."""
        self._native.read_materials(os.fspath(path))

    def parse_materials(self, text: str, name: str = "<materials>") -> None:
        """Loads material-library text; file names in it resolve from the current folder."""
        self._native.parse_materials(text, name)

    # ---- materials -----------------------------------------------------------------------------

    def material(self, name: str, reflectance: Union[float, ArrayLike] = 0.0,
                 transmittance: Union[float, ArrayLike] = 0.0, wavelengths_nm: Optional[ArrayLike] = None,
                 ground: bool = False, p_transmit: Optional[float] = None) -> None:
        """A bi-Lambertian material (the matlib's ``srm``): ``reflectance`` and
        ``transmittance`` as numbers, or as spectra over ``wavelengths_nm`` (strictly increasing,
        linear between points, constant beyond the ends). ``ground``: its surfaces are ground
        (the single-uncollided tally). ``p_transmit``: the probability of sampling transmission
        (default tau / (rho + tau))."""
        wl = np.zeros(1) if wavelengths_nm is None else np.asarray(wavelengths_nm, dtype=float)
        rho = np.asarray(reflectance, dtype=float)
        tau = np.asarray(transmittance, dtype=float)
        if wavelengths_nm is None and (rho.size > 1 or tau.size > 1):
            raise GeometryError(f"material '{name}': spectra need wavelengths_nm")
        if wavelengths_nm is not None:
            rho = np.broadcast_to(rho, wl.shape).copy()
            tau = np.broadcast_to(tau, wl.shape).copy()
        self._native.srm(name, wl, rho, tau, bool(ground), -1.0 if p_transmit is None else float(p_transmit))

    @property
    def materials(self) -> List[str]:
        """Names of the defined materials, in order (the built-ins first)."""
        return list(self._native.material_names())

    # ---- groups --------------------------------------------------------------------------------

    def group(self, name: str = "", parent: Optional[int] = None, transform: Optional[ArrayLike] = None) -> Group:
        """A box (``!{ ... !}``) inside ``parent`` (default: the root), with an optional 4 x 4
        affine ``transform`` (the dialect's ``transformation_matrix``). Returns it, to pass as
        ``group=`` to primitives."""
        m = None if transform is None else np.ascontiguousarray(np.asarray(transform, dtype=float)).reshape(16)
        return Group(self._native.group(name, _group(parent), False, m), name)

    def define(self, name: str, parent: Optional[int] = None) -> Group:
        """A prototype (``#define`` box) named ``name``: rendered only through :meth:`clones`."""
        return Group(self._native.group(name, _group(parent), True, None), name, True)

    def clones(self, prototype: Union[str, Group], matrices: Optional[ArrayLike] = None, *,
               translations: Optional[ArrayLike] = None, rotate_z_deg: Optional[ArrayLike] = None,
               scale: Optional[ArrayLike] = None, group: Optional[int] = None) -> None:
        """Instances of a prototype: ``matrices`` (N, 4, 4) prototype -> scene, or
        ``translations`` / ``rotate_z_deg`` / ``scale`` (see :func:`transforms`)."""
        name = prototype.name if isinstance(prototype, Group) else str(prototype)
        if matrices is None:
            matrices = transforms(translations, rotate_z_deg, scale)
        elif translations is not None or rotate_z_deg is not None or scale is not None:
            raise GeometryError("clones: give matrices or translations/rotate_z_deg/scale, not both")
        self._native.clones(name, np.asarray(matrices, dtype=float), _group(group))

    # ---- primitives ----------------------------------------------------------------------------

    def triangles(self, vertices: ArrayLike, faces: ArrayLike, material: str, group: Optional[int] = None,
                  normals: Optional[ArrayLike] = None, uv: Optional[ArrayLike] = None) -> None:
        """Facets: ``vertices`` (N, 3), ``faces`` (M, 3) 0-based indices into them; optional
        per-vertex shading ``normals`` (N, 3) and surface coordinates ``uv`` (N, 2)."""
        self._native.triangles(_rows(vertices, 3, "vertices"), np.asarray(faces, dtype=np.int64),
                               material, _group(group),
                               None if normals is None else _rows(normals, 3, "normals"),
                               None if uv is None else _rows(uv, 2, "uv"))

    def discs(self, centres: ArrayLike, normals: ArrayLike, radii: Union[float, ArrayLike], material: str,
              group: Optional[int] = None) -> None:
        """Flat discs (the usual leaf): ``centres`` and ``normals`` (N, 3), ``radii`` (N,) or a
        number."""
        self._native.discs(_rows(centres, 3, "centres"), _rows(normals, 3, "normals"),
                           np.asarray(radii, dtype=float), material, _group(group))

    def spheres(self, centres: ArrayLike, radii: Union[float, ArrayLike], material: str,
                group: Optional[int] = None) -> None:
        """Spheres: ``centres`` (N, 3), ``radii``."""
        self._native.spheres(_rows(centres, 3, "centres"), np.asarray(radii, dtype=float), material, _group(group))

    def cylinders(self, bases: ArrayLike, tops: ArrayLike, radii: Union[float, ArrayLike], material: str,
                  capped: bool = False, group: Optional[int] = None) -> None:
        """Cylinders from ``bases`` to ``tops`` (N, 3): open (``cyl``) or ``capped``
        (``ccyl``)."""
        self._native.cylinders(_rows(bases, 3, "bases"), _rows(tops, 3, "tops"), np.asarray(radii, dtype=float),
                               bool(capped), material, _group(group))

    def plane(self, point: ArrayLike = (0.0, 0.0, 0.0), normal: ArrayLike = (0.0, 0.0, 1.0), *, material: str,
              group: Optional[int] = None) -> None:
        """An infinite plane through ``point`` with ``normal`` (default: the ground z = 0)."""
        self._native.plane(_rows(point, 3, "point"), _rows(normal, 3, "normal"), material, _group(group))

    def dem(self, heights: ArrayLike, geotransform: Sequence[float], material: str, *,
            crs: Union[None, int, str] = None, fill: Optional[float] = None, vertical_scale: float = 1.0,
            name: str = "<array>", group: Optional[int] = None) -> None:
        """A DEM from a 2-D array of heights (rows first, north-up when ``dy`` < 0; NaN: no
        data, a hole) and GDAL's ``geotransform`` (x0, dx, 0, y0, 0, dy): pixel (col, row) covers
        [x0 + col dx, x0 + (col + 1) dx] x [y0 + row dy, y0 + (row + 1) dy], its height sampled at
        the pixel centre, as for a GeoTIFF (docs/terrain.md). ``crs``: an EPSG code or WKT (for
        the GeoTIFF BRF maps). ``fill``: the height of no-data samples instead of holes."""
        h = np.ascontiguousarray(np.asarray(heights, dtype=float))
        wkt = ""
        if isinstance(crs, (int, np.integer)):
            if not hasattr(_ararat, "crs_wkt_from_epsg"):
                raise GeometryError("an EPSG code needs the GDAL adapter; give the CRS as WKT")
            wkt = _ararat.crs_wkt_from_epsg(int(crs))
        elif crs is not None:
            wkt = str(crs)
        self._native.dem(h, [float(g) for g in geotransform], material, _group(group), wkt,
                         float("nan") if fill is None else float(fill), float(vertical_scale), name)

    # ---- what it holds -------------------------------------------------------------------------

    @property
    def name(self) -> str:
        """Stands for the scene file in messages and in the results."""
        return self._native.name

    @property
    def counts(self) -> Dict[str, int]:
        """Vertices, primitives of each type, groups, clones and materials."""
        return dict(self._native.counts())

    @property
    def files(self) -> List[str]:
        """Every file read (Scene.read)."""
        return list(self._native.files)

    @property
    def warnings(self) -> List[str]:
        return list(self._native.warnings)

    def build(self, threads: int = 0) -> Dict[str, Any]:
        """Builds the scene for tracing now (else the first render does), and returns the
        build's figures (seconds, stored and instanced primitives, bytes). The build is kept
        until the scene changes."""
        return dict(self._native.build(int(threads)))

    @property
    def is_built(self) -> bool:
        return bool(self._native.is_built)

    def canopy(self, tile: Optional[Sequence[float]] = None, ground_materials: Iterable[str] = (),
               leaf_materials: Iterable[str] = (), angle_bins: int = 18, layers: int = 20,
               z_range: Optional[Sequence[float]] = None) -> Dict[str, Any]:
        """The canopy structure, as ``ararat lai --json`` gives it (docs/tools.md): ``lai``
        (one-sided leaf area over the ground area; ground surfaces excluded), ``leaf_area``,
        ``ground_area``, per-``materials`` figures, the leaf-area-density profile ``lad``
        (m^2/m^3 per layer from ``z_lo`` by ``dz``) and the leaf-angle histogram
        ``angle_fraction`` (``angle_bins`` bins over 0..90 degrees), ``mean_leaf_angle_deg``.
        ``tile``: the ground rectangle (default: :attr:`tile`, else the scene's footprint)."""
        t = tile if tile is not None else self.tile
        return dict(self._native.canopy(None if t is None else [float(v) for v in t], list(ground_materials),
                                        list(leaf_materials), int(angle_bins), int(layers),
                                        None if z_range is None else [float(v) for v in z_range]))

    def lai(self, tile: Optional[Sequence[float]] = None, **kw: Any) -> float:
        """Leaf area index: :meth:`canopy` ``["lai"]``."""
        return float(self.canopy(tile, **kw)["lai"])

    def export_vtk(self, path: Union[str, "os.PathLike[str]"], keep_instances: bool = False,
                   segments: int = 24) -> Dict[str, Any]:
        """Writes the scene for ParaView (as ``ararat export``): a ``.vtp`` with the clones
        expanded, or a ``.vtm`` keeping them as instances (``keep_instances``)."""
        if not getattr(_ararat, "has_vtk", False):
            raise GeometryError("this build has no VTK adapter")
        return dict(self._native.export_vtk(os.fspath(path), bool(keep_instances), int(segments)))

    def preview(self, png: Union[str, "os.PathLike[str]"], width: int = 1024, height: int = 768,
                view_zenith_deg: float = 55.0, view_azimuth_deg: float = 200.0, perspective: bool = False,
                legend: bool = True) -> Dict[str, Any]:
        """Renders a picture of the scene (materials coloured) to a PNG, offscreen, as
        ``ararat preview``. Without a display, a private Xvfb server is started for the Python
        process (once; ``xvfb`` must be installed)."""
        if not getattr(_ararat, "has_vtk", False):
            raise GeometryError("this build has no VTK adapter")
        from ._display import ensure_display

        ensure_display()
        return dict(self._native.preview(os.fspath(png), int(width), int(height), float(view_zenith_deg),
                                         float(view_azimuth_deg), bool(perspective), bool(legend)))

    def __repr__(self) -> str:
        c = self.counts
        prims = ", ".join(f"{c[k]} {k}" for k in ("triangles", "discs", "spheres", "cylinders", "ellipsoids",
                                                  "spheroids", "planes", "dems") if c[k])
        return f"<ararat.Scene {self.name!r}: {prims or 'empty'}; {c['clones']} clones, {len(self.materials)} materials>"
