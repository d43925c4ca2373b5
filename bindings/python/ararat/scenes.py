"""Scene builders that take numpy arrays and write the extended Wavefront dialect."""
from __future__ import annotations

import os

import numpy as np


def write_discs(path, centres, normals, radii, material="leaf", ground_material="soil", mtllib=None):
    """Writes discs (and optionally a ground plane z = 0) as an extended-Wavefront scene.

    centres, normals: (N, 3) arrays (normals need not be unit); radii: scalar or (N,) array.
    ground_material: material of the plane z = 0, or None for no ground.
    mtllib: material library named in the file (`mtllib`), or None.
    The file is written to a temporary name and renamed, so a failure leaves no partial file.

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
    for (cx, cy, cz), (nx, ny, nz), rr in zip(c, n, r):
        body.append(f"v {cx:.9g} {cy:.9g} {cz:.9g}\nv {nx:.9g} {ny:.9g} {nz:.9g}\ndisc -2 -1 {rr:.9g}")
    tmp = f"{path}.tmp{os.getpid()}"
    with open(tmp, "w") as f:
        f.write("\n".join(lines + body) + "\n")
    os.replace(tmp, path)
