"""Scene generators (all seeded) and writers: ``ararat.scenes`` (docs/python.md, "Generators").

- :func:`homogeneous_canopy`: RAMI-style homogeneous disc canopies;
- :func:`floating_spheres`: heterogeneous canopies of spherical crowns;
- :func:`maize_field`: a maize-like row crop of cloned plant models (:func:`maize_plant`);
- :func:`leaf_normals` / :func:`leaf_inclinations`: leaf angle distributions;
- :func:`write_discs`: discs straight to a scene file.

Each returns an :class:`ararat.Scene` with ``tile`` (the periodic tile) and ``params`` (the
parameters used, the leaf counts and the exact LAI of what was made).
"""
from __future__ import annotations

import os
from typing import Any, Dict, List, Mapping, Sequence, Tuple, Union

import numpy as np

from ._errors import GeometryError
from .scene import Scene


def write_discs(path, centres, normals, radii, material="leaf", ground_material="soil", mtllib=None):
    """Writes discs (and optionally a ground plane z = 0) as an extended-Wavefront scene.

    centres, normals: (N, 3) arrays (normals need not be unit); radii: scalar or (N,) array.
    ground_material: material of the plane z = 0, or None for no ground.
    mtllib: material library named in the file (`mtllib`), or None.
    The file is written to a temporary name and renamed, so a failure leaves no partial file.
    Numbers are written exactly (the shortest text that reads back as the same double).

    >>> import numpy as np, tempfile, os
    >>> p = os.path.join(tempfile.mkdtemp(), "d.obj")
    >>> write_discs(p, np.array([[0, 0, 1.0]]), np.array([[0, 0, 1.0]]), 0.1)
    >>> open(p).read().count("disc")
    1
    """
    c = np.asarray(centres, dtype=float).reshape(-1, 3)
    n = np.asarray(normals, dtype=float).reshape(-1, 3)
    r = np.broadcast_to(np.asarray(radii, dtype=float), (len(c),))
    if len(n) != len(c):
        raise ValueError("centres and normals must have the same length")
    if not np.all(np.isfinite(c)) or not np.all(np.isfinite(n)) or not np.all(r > 0):
        raise ValueError("coordinates must be finite and radii > 0")
    if np.any(np.linalg.norm(n, axis=1) == 0):
        raise ValueError("zero-length normal")
    lines = []
    if mtllib:
        lines.append(f"mtllib {mtllib}")
    if ground_material:
        lines += ["v 0 0 1", "v 0 0 0", f"usemtl {ground_material}", "plane -2 -1"]
    lines.append(f"usemtl {material}")
    body = []
    for (cx, cy, cz), (nx, ny, nz), rr in zip(c.tolist(), n.tolist(), r.tolist()):
        # repr: the shortest text that reads back as the same double (the file is exact)
        body.append(f"v {cx!r} {cy!r} {cz!r}\nv {nx!r} {ny!r} {nz!r}\ndisc -2 -1 {rr!r}")
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        f.write("\n".join(lines + body) + "\n")
    os.replace(tmp, path)


# ---- generators (all seeded: the same arguments give the same scene) -------------------------

#: Leaf inclination densities g(theta) over [0, pi/2] (de Wit 1965; theta: the angle between the
#: leaf normal and the zenith), each integrating to 1.
LEAF_ANGLE_DISTRIBUTIONS = {
    "spherical": lambda t: np.sin(t),
    "uniform": lambda t: np.full_like(t, 2 / np.pi),
    "planophile": lambda t: 2 / np.pi * (1 + np.cos(2 * t)),
    "erectophile": lambda t: 2 / np.pi * (1 - np.cos(2 * t)),
    "plagiophile": lambda t: 2 / np.pi * (1 - np.cos(4 * t)),
    "extremophile": lambda t: 2 / np.pi * (1 + np.cos(4 * t)),
}


def leaf_inclinations(distribution: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """``n`` leaf-normal zenith angles (radians) drawn from g(theta) of
    :data:`LEAF_ANGLE_DISTRIBUTIONS` (or "horizontal": all 0), exactly, by rejection from a
    uniform angle (the densities are at most 4/pi)."""
    if distribution == "horizontal":
        return np.zeros(n)
    if distribution not in LEAF_ANGLE_DISTRIBUTIONS:
        raise GeometryError(f"unknown leaf angle distribution '{distribution}' (one of: horizontal, "
                            + ", ".join(LEAF_ANGLE_DISTRIBUTIONS) + ")")
    g = LEAF_ANGLE_DISTRIBUTIONS[distribution]
    out = np.empty(0)
    while out.size < n:
        m = max(64, int(1.4 * (n - out.size)) + 16)
        t = rng.uniform(0, np.pi / 2, m)
        keep = rng.uniform(0, 4 / np.pi, m) < g(t)
        out = np.concatenate([out, t[keep]])
    return out[:n]


def leaf_normals(distribution: str, n: int, rng: np.random.Generator) -> np.ndarray:
    """(n, 3) unit normals in the upper hemisphere: zenith from :func:`leaf_inclinations`,
    azimuth uniform."""
    t = leaf_inclinations(distribution, n, rng)
    p = rng.uniform(0, 2 * np.pi, n)
    return np.column_stack([np.sin(t) * np.cos(p), np.sin(t) * np.sin(p), np.cos(t)])


def _tile(size: Union[float, Sequence[float]]) -> Tuple[float, float, float, float]:
    if np.ndim(size) == 0:
        size = (float(size), float(size))
    size = [float(v) for v in size]
    if len(size) == 2:
        size = [0.0, 0.0, size[0], size[1]]
    if len(size) != 4 or not (size[2] > size[0] and size[3] > size[1]):
        raise GeometryError(f"tile: a size, (width, depth) or (x0, y0, x1, y1) with x1 > x0, y1 > y0 (got {size})")
    return tuple(size)  # type: ignore[return-value]


def _optics(scene: Scene, name: str, optics: Union[str, float, Sequence[float], Mapping[str, Any]], ground: bool = False):
    """A material from (rho, tau), rho, a dict of Scene.material's arguments, or an existing name."""
    if isinstance(optics, str):
        if optics not in scene.materials:
            raise GeometryError(f"material '{optics}' is not defined in the scene")
        return optics
    if isinstance(optics, Mapping):
        scene.material(name, ground=ground, **optics)
    elif np.ndim(optics) == 0:
        scene.material(name, reflectance=float(optics), ground=ground)
    else:
        rho, tau = optics
        scene.material(name, reflectance=rho, transmittance=tau, ground=ground)
    return name


def homogeneous_canopy(lai: float = 3.0, height: float = 1.0, bottom: float = 0.0, leaf_radius: float = 0.05,
                       leaf_angles: str = "spherical", tile: Union[float, Sequence[float]] = 10.0,
                       leaf: Union[str, float, Sequence[float], Mapping[str, Any]] = (0.45, 0.45),
                       soil: Union[None, str, float, Mapping[str, Any]] = 0.2, seed: int = 1,
                       name: str = "homogeneous disc canopy") -> Scene:
    """A RAMI-style homogeneous canopy: disc leaves of radius ``leaf_radius`` with centres
    uniform (a Poisson canopy; overlaps allowed) in the layer ``bottom`` < z < ``height`` over
    the ``tile``, ``round(lai * tile area / (pi r^2))`` of them, normals from ``leaf_angles``
    (:data:`LEAF_ANGLE_DISTRIBUTIONS` or "horizontal"), optics ``leaf`` = (reflectance,
    transmittance) and a Lambertian ground plane z = 0 of reflectance ``soil`` (None: none).
    The scene's ``tile`` is the periodic tile to render it with (``job.scene.periodic = True``,
    ``job.scene.tile = scene.tile``); ``params`` holds every parameter and the leaf count.

    >>> s = homogeneous_canopy(lai=2, tile=2, leaf_radius=0.1, seed=3)
    >>> s.counts["discs"], s.params["leaves"]   # round(2 * 4 / (pi 0.1^2))
    (255, 255)
    """
    if not (lai > 0 and leaf_radius > 0 and height > bottom >= 0):
        raise GeometryError("homogeneous_canopy: lai > 0, leaf_radius > 0 and height > bottom >= 0")
    t = _tile(tile)
    area = (t[2] - t[0]) * (t[3] - t[1])
    n = int(round(lai * area / (np.pi * leaf_radius ** 2)))
    if n < 1 or n > 50_000_000:
        raise GeometryError(f"homogeneous_canopy: {n} leaves (check lai, tile and leaf_radius)")
    rng = np.random.default_rng(seed)
    c = np.column_stack([rng.uniform(t[0], t[2], n), rng.uniform(t[1], t[3], n), rng.uniform(bottom, height, n)])
    nrm = leaf_normals(leaf_angles, n, rng)
    s = Scene(name)
    leaf_m = _optics(s, "leaf", leaf)
    if soil is not None:
        s.plane(material=_optics(s, "soil", soil, ground=True))
    s.discs(c, nrm, leaf_radius, material=leaf_m)
    s.tile = t
    s.params = dict(generator="homogeneous_canopy", lai=lai, height=height, bottom=bottom, leaf_radius=leaf_radius,
                    leaf_angles=leaf_angles, tile=t, leaves=n, seed=seed,
                    lai_exact=n * np.pi * leaf_radius ** 2 / area)
    return s


def floating_spheres(crowns: int = 15, crown_radius: float = 10.0, crown_lai: float = 5.0,
                     leaf_radius: float = 0.1, leaf_angles: str = "spherical",
                     tile: Union[float, Sequence[float]] = 100.0, crown_z: Tuple[float, float] = (15.0, 35.0),
                     leaf: Union[str, float, Sequence[float], Mapping[str, Any]] = (0.45, 0.45),
                     soil: Union[None, str, float, Mapping[str, Any]] = 0.2, seed: int = 1,
                     overlap: bool = False, name: str = "floating spheres") -> Scene:
    """A heterogeneous "floating spheres" canopy (as RAMI's HET cases): ``crowns`` spherical
    crowns of radius ``crown_radius``, centres uniform over the tile (wholly inside it) at
    heights in ``crown_z``, not overlapping each other unless ``overlap``; each holds disc
    leaves with centres uniform in its volume, ``round(crown_lai * pi R^2 / (pi r^2))`` of them
    (``crown_lai``: one-sided leaf area over the crown's projected area), normals from
    ``leaf_angles``. The scene LAI is crowns * crown_lai * pi R^2 / tile area.

    >>> s = floating_spheres(crowns=2, crown_radius=1, crown_lai=1, leaf_radius=0.1, tile=10, crown_z=(2, 3))
    >>> s.counts["discs"], s.params["leaves_per_crown"]
    (200, 100)
    """
    t = _tile(tile)
    R = float(crown_radius)
    if not (crowns >= 1 and R > 0 and crown_lai > 0 and leaf_radius > 0):
        raise GeometryError("floating_spheres: crowns >= 1, crown_radius, crown_lai and leaf_radius > 0")
    if t[2] - t[0] < 2 * R or t[3] - t[1] < 2 * R or not (crown_z[1] >= crown_z[0] >= R):
        raise GeometryError("floating_spheres: the tile must hold a crown, and crown_z = (lo, hi) with hi >= lo >= radius")
    rng = np.random.default_rng(seed)
    centres: List[np.ndarray] = []
    for _ in range(200_000):
        if len(centres) == crowns:
            break
        p = np.array([rng.uniform(t[0] + R, t[2] - R), rng.uniform(t[1] + R, t[3] - R), rng.uniform(*crown_z)])
        if overlap or all(np.linalg.norm(p - q) >= 2 * R for q in centres):
            centres.append(p)
    if len(centres) < crowns:
        raise GeometryError(f"floating_spheres: cannot place {crowns} non-overlapping crowns in the tile")
    per = int(round(crown_lai * R ** 2 / leaf_radius ** 2))
    s = Scene(name)
    leaf_m = _optics(s, "leaf", leaf)
    if soil is not None:
        s.plane(material=_optics(s, "soil", soil, ground=True))
    all_c = []
    for cc in centres:
        d = rng.normal(size=(per, 3))
        d /= np.linalg.norm(d, axis=1)[:, None]
        all_c.append(cc + d * (R * rng.uniform(0, 1, per) ** (1 / 3))[:, None])
    c = np.concatenate(all_c)
    s.discs(c, leaf_normals(leaf_angles, len(c), rng), leaf_radius, material=leaf_m)
    area = (t[2] - t[0]) * (t[3] - t[1])
    s.tile = t
    s.params = dict(generator="floating_spheres", crowns=crowns, crown_radius=R, crown_lai=crown_lai,
                    leaf_radius=leaf_radius, leaf_angles=leaf_angles, tile=t, crown_z=tuple(crown_z), seed=seed,
                    leaves_per_crown=per, crown_centres=np.array(centres),
                    lai_exact=crowns * per * np.pi * leaf_radius ** 2 / area)
    return s


def maize_plant(rng: np.random.Generator, height: float = 1.0, leaves: int = 10, leaf_length: float = 0.45,
                leaf_width: float = 0.05, base_angle_deg: float = 30.0, tip_angle_deg: float = 80.0,
                angle_modulation: float = 1.0, segments: int = 21, fold_deg: float = 20.0,
                stem_radius: float = 0.012, jitter: float = 0.1) -> Dict[str, np.ndarray]:
    """One maize-like plant at the origin: a stem (a cylinder from z = 0 to ``height``) and
    ``leaves`` leaves inserted at heights spread over the upper 80 % of the stem, in two ranks
    (azimuths alternating by 180 degrees, with a random twist). A leaf is a strip of 4 triangles
    per segment along a curved midrib: the midrib's angle from the vertical goes from
    ``base_angle_deg`` at the stem to ``tip_angle_deg`` at the tip, both times
    ``angle_modulation`` (the seed study's leaf-angle modulation: < 1 is more erect) and capped
    at 175 degrees; its width follows a maize-leaf outline of maximum ``leaf_width``, folded by
    ``fold_deg`` about the midrib. Lengths peak in the middle leaves. ``jitter``: relative random
    variation of lengths and angles. Returns ``vertices``, ``faces`` (the leaves) and the stem's
    ``stem_top``; ``leaf_area`` (one-sided, exact for the triangles)."""
    verts: List[np.ndarray] = []
    faces: List[np.ndarray] = []
    nv = 0
    u = np.linspace(0.0, 1.0, segments + 1)
    # width profile: narrow at the collar, widest near 40 %, a point at the tip
    w = np.sin(np.pi * np.clip(u, 0, 1) ** 0.8) ** 0.7
    w[0] = max(w[1] * 0.5, 0.15)
    w[-1] = 0.0
    phase = rng.uniform(0, 2 * np.pi)
    for k in range(leaves):
        z0 = height * (0.2 + 0.8 * (k + 0.5) / leaves)
        rel = 0.55 + 0.45 * np.sin(np.pi * (k + 0.5) / leaves)  # middle leaves longest
        L = leaf_length * rel * (1 + jitter * rng.uniform(-1, 1))
        a0 = np.radians(min(175.0, base_angle_deg * angle_modulation * (1 + jitter * rng.uniform(-1, 1))))
        a1 = np.radians(min(175.0, tip_angle_deg * angle_modulation * (1 + jitter * rng.uniform(-1, 1))))
        az = phase + np.pi * k + rng.normal(0, 0.25)
        ang = a0 + (a1 - a0) * u  # angle from the vertical along the midrib
        ds = L / segments
        # midrib in the leaf's vertical plane (x: outwards, z: up)
        dx = np.sin(ang[:-1] * 0.5 + ang[1:] * 0.5) * ds
        dz = np.cos(ang[:-1] * 0.5 + ang[1:] * 0.5) * ds
        mx = np.concatenate([[stem_radius], stem_radius + np.cumsum(dx)])
        mz = np.concatenate([[z0], z0 + np.cumsum(dz)])
        # the blade: the midrib's edges at +-width/2, across (y), folded up by fold_deg
        half = 0.5 * leaf_width * w * (1 + 0.5 * jitter * rng.uniform(-1, 1))
        f = np.radians(fold_deg)
        # the across direction folds towards the leaf's upper side (its normal in the xz plane)
        ux, uz = -np.cos(ang), np.sin(ang)  # upper normal of the midrib in the xz plane
        left = np.column_stack([mx + half * np.sin(f) * ux, half * np.cos(f), mz + half * np.sin(f) * uz])
        right = np.column_stack([mx + half * np.sin(f) * ux, -half * np.cos(f), mz + half * np.sin(f) * uz])
        mid = np.column_stack([mx, np.zeros_like(mx), mz])
        pts = np.concatenate([mid, left, right])  # 3 (segments + 1) points
        ca, sa = np.cos(az), np.sin(az)
        rot = np.array([[ca, -sa, 0], [sa, ca, 0], [0, 0, 1]])
        pts = pts @ rot.T
        n1 = segments + 1
        i = np.arange(segments)
        m0, m1, l0, l1, r0, r1 = i, i + 1, n1 + i, n1 + i + 1, 2 * n1 + i, 2 * n1 + i + 1
        tri = np.concatenate([np.column_stack([m0, l0, l1]), np.column_stack([m0, l1, m1]),
                              np.column_stack([m0, r1, r0]), np.column_stack([m0, m1, r1])])
        verts.append(pts)
        faces.append(tri + nv)
        nv += len(pts)
    V = np.concatenate(verts)
    F = np.concatenate(faces)
    # drop the degenerate triangles at the tip (zero width)
    a = np.linalg.norm(np.cross(V[F[:, 1]] - V[F[:, 0]], V[F[:, 2]] - V[F[:, 0]]), axis=1) * 0.5
    F = F[a > 1e-12]
    a = a[a > 1e-12]
    return {"vertices": V, "faces": F, "stem_top": np.array([0.0, 0.0, height]), "stem_radius": stem_radius,
            "leaf_area": float(a.sum())}


def maize_field(rows: int = 8, plants_per_row: int = 18, row_spacing: float = 0.75, plant_spacing: float = 0.2,
                row_azimuth_deg: float = 0.0, models: int = 5, height: float = 1.0, leaves: int = 10,
                leaf_length: float = 0.45, leaf_width: float = 0.05, angle_modulation: float = 1.0,
                base_angle_deg: float = 30.0, tip_angle_deg: float = 80.0, segments: int = 21,
                fold_deg: float = 20.0, jitter: float = 0.1, position_jitter: float = 0.02, leaf: Union[str, float, Sequence[float], Mapping[str, Any]] = (0.10, 0.07),
                stem: Union[None, str, float, Sequence[float], Mapping[str, Any]] = (0.1, 0.0),
                soil: Union[None, str, float, Mapping[str, Any]] = 0.15, seed: int = 1,
                name: str = "maize field") -> Scene:
    """A maize-like row crop, as in the sensitivity study of Lewis and Muller (1992): ``models``
    plant models (:func:`maize_plant`, each its own random leaves) as ``#define`` prototypes,
    cloned ``rows`` x ``plants_per_row`` times, each clone one of the models at random, turned
    by a random azimuth and shifted by up to ``position_jitter`` m. Rows are ``row_spacing``
    apart and run along ``row_azimuth_deg`` (clockwise from north, +y, as the job's angles);
    plants are ``plant_spacing`` apart in the row (plant density 1 / (row_spacing *
    plant_spacing) per m^2). ``angle_modulation`` multiplies every leaf's base and tip angles
    (< 1: more erect); ``fold_deg`` and ``jitter`` are :func:`maize_plant`'s. The field's ``tile`` (rows * row_spacing by plants_per_row *
    plant_spacing, centred on the origin) repeats it exactly when the rows run along x or y
    (``row_azimuth_deg`` a multiple of 90); for other azimuths ``tile`` is None (turn the sun
    and views by -row_azimuth_deg instead, or render a finite field). Optics: ``leaf`` and
    ``stem`` (reflectance, transmittance), ``soil`` reflectance (a ground plane z = 0).

    The defaults (about 120 000 triangles from 5 models of about 840 each, LAI about 1) are the
    seed study's field of 142 plants; ``params`` holds the plant density and the exact LAI.
    """
    if rows < 1 or plants_per_row < 1 or models < 1 or not (row_spacing > 0 and plant_spacing > 0):
        raise GeometryError("maize_field: rows, plants_per_row, models >= 1; row_spacing, plant_spacing > 0")
    rng = np.random.default_rng(seed)
    s = Scene(name)
    leaf_m = _optics(s, "leaf", leaf)
    stem_m = None if stem is None else _optics(s, "stem", stem)
    if soil is not None:
        s.plane(material=_optics(s, "soil", soil, ground=True))
    areas = []
    for k in range(models):
        g = s.define(f"maize{k + 1}")
        p = maize_plant(rng, height=height, leaves=leaves, leaf_length=leaf_length, leaf_width=leaf_width,
                        base_angle_deg=base_angle_deg, tip_angle_deg=tip_angle_deg,
                        angle_modulation=angle_modulation, segments=segments, fold_deg=fold_deg, jitter=jitter)
        s.triangles(p["vertices"], p["faces"], material=leaf_m, group=g)
        if stem_m is not None:
            s.cylinders([0, 0, 0], p["stem_top"], p["stem_radius"], material=stem_m, group=g)
        areas.append(p["leaf_area"])
    wx, wy = rows * row_spacing, plants_per_row * plant_spacing
    i, j = np.meshgrid(np.arange(rows), np.arange(plants_per_row), indexing="ij")
    across = (i.ravel() + 0.5) * row_spacing - wx / 2 + rng.uniform(-position_jitter, position_jitter, i.size)
    along = (j.ravel() + 0.5) * plant_spacing - wy / 2 + rng.uniform(-position_jitter, position_jitter, i.size)
    # rows along the azimuth a (clockwise from +y): along-row direction (sin a, cos a)
    a = np.radians(row_azimuth_deg)
    x = along * np.sin(a) + across * np.cos(a)
    y = along * np.cos(a) - across * np.sin(a)
    which = rng.integers(0, models, i.size)
    spin = rng.uniform(0, 360, i.size)
    for k in range(models):
        sel = which == k
        if np.any(sel):
            s.clones(f"maize{k + 1}", translations=np.column_stack([x[sel], y[sel], np.zeros(sel.sum())]),
                     rotate_z_deg=spin[sel])
    aligned = abs(np.remainder(row_azimuth_deg, 90.0)) < 1e-9 or abs(np.remainder(row_azimuth_deg, 90.0) - 90) < 1e-9
    even = int(round(np.remainder(row_azimuth_deg, 180.0) / 90.0)) % 2 == 0  # rows along y
    if aligned:
        hx, hy = (wx / 2, wy / 2) if even else (wy / 2, wx / 2)
        s.tile = (-hx, -hy, hx, hy)
    ground = wx * wy
    leaf_area = float(sum(areas[w] for w in which))
    s.params = dict(generator="maize_field", rows=rows, plants_per_row=plants_per_row, plants=int(i.size),
                    row_spacing=row_spacing, plant_spacing=plant_spacing, row_azimuth_deg=row_azimuth_deg,
                    models=models, height=height, leaves=leaves, leaf_length=leaf_length, leaf_width=leaf_width,
                    angle_modulation=angle_modulation, base_angle_deg=base_angle_deg, tip_angle_deg=tip_angle_deg,
                    segments=segments, fold_deg=fold_deg, jitter=jitter, seed=seed, plant_density=1.0 / (row_spacing * plant_spacing),
                    model_leaf_area=areas, model_of_plant=which, plant_xy=np.column_stack([x, y]),
                    field_area=ground, lai_exact=leaf_area / ground)
    return s
