#!/usr/bin/env python3
"""Writes the bundled demo canopy (data/examples/canopy/canopy.obj): a Poisson canopy of
two-sided discs (independent uniform positions, spherical leaf angles) over a ground plane.

    .venv/bin/python scripts/make_canopy.py [--lai 2.5] [--radius 0.08] [--tile 6] [--seed 1] [-o FILE]
"""
import argparse
import os

import numpy as np

import importlib.util  # noqa: E402

# ararat/scenes.py is pure Python: load it without the compiled module
_spec = importlib.util.spec_from_file_location(
    "ararat_scenes", os.path.join(os.path.dirname(__file__), "..", "bindings", "python", "ararat", "scenes.py"))
_scenes = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(_scenes)
write_discs = _scenes.write_discs

p = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
p.add_argument("--lai", type=float, default=2.5)
p.add_argument("--radius", type=float, default=0.08)
p.add_argument("--tile", type=float, default=6.0)
p.add_argument("--bottom", type=float, default=0.2)
p.add_argument("--top", type=float, default=2.2)
p.add_argument("--seed", type=int, default=1)
p.add_argument("-o", "--output", default=os.path.join(os.path.dirname(__file__), "..", "data", "examples", "canopy", "canopy.obj"))
a = p.parse_args()
n = int(round(a.lai * a.tile**2 / (np.pi * a.radius**2)))
rng = np.random.default_rng(a.seed)
centres = np.column_stack([rng.uniform(0, a.tile, n), rng.uniform(0, a.tile, n), rng.uniform(a.bottom, a.top, n)])
cos_t = rng.uniform(0, 1, n)  # spherical leaf-angle distribution: normals uniform on the hemisphere
phi = rng.uniform(0, 2 * np.pi, n)
sin_t = np.sqrt(1 - cos_t**2)
normals = np.column_stack([sin_t * np.cos(phi), sin_t * np.sin(phi), cos_t])
write_discs(a.output, centres, normals, a.radius, material="leaf", ground_material="soil", mtllib="canopy.matlib")
print(f"{a.output}: {n} discs, LAI {a.lai}, tile {a.tile} m")
