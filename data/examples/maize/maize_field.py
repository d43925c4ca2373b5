#!/usr/bin/env python3
"""The flagship example: a maize field as in the seed study of ARARAT (Lewis and Muller 1992),
made, measured, rendered and plotted from Python in about a minute (docs/python.md).

    python data/examples/maize/maize_field.py [--out DIR] [--rays N] [--seed K] [--no-preview]

1. Generates the field with ararat.scenes.maize_field: 144 plants cloned from 5 plant models
   (leaves as folded triangle strips along curved midribs, stems as cylinders), rows 0.75 m
   apart, plants 0.2 m apart in the row: about 120 000 triangles rendered from about 4 100
   stored, as the seed's 120 000 primitives for 142 plants. The field repeats periodically.
2. Computes its structure (LAI, leaf-angle distribution) with Scene.canopy.
3. Renders at 550 nm under the seed's sun (zenith 45.77 degrees, 57.4 degrees from the rows):
   the principal-plane BRF, split into single and multiple scattering (all orders), and the BRF
   over the view hemisphere (zeniths 5 .. 75 by 10, azimuths every 30 degrees). The field is
   built once and both renders use it.
4. Writes the results JSON, a NetCDF of the hemisphere (xarray), a principal-plane plot, a polar
   plot and a picture of the scene (VTK), and prints the path of each.
"""
import argparse
import json
import os
import sys
import time

import numpy as np

import ararat
from ararat import scenes


def main(argv=None):
    p = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    p.add_argument("--out", default=os.path.join("out", "maize"), help="output folder (default out/maize)")
    p.add_argument("--rays", type=int, default=40000, help="camera paths per view (default 40000)")
    p.add_argument("--seed", type=int, default=1, help="seed of the field and of the render")
    p.add_argument("--threads", type=int, default=0, help="threads (default: all cores)")
    p.add_argument("--no-preview", action="store_true", help="no scene picture (needs VTK and a display or Xvfb)")
    a = p.parse_args(argv)
    os.makedirs(a.out, exist_ok=True)
    t0 = time.perf_counter()

    # 1. The field. Its rows run along y; the seed's rows ran at azimuth 170 degrees under a sun
    # at azimuth 112.6, so the sun is put at 112.6 - 170 (mod 360) relative to the rows.
    field = scenes.maize_field(seed=a.seed)
    built = field.build(threads=a.threads)
    print(f"field: {field.params['plants']} plants from {field.params['models']} models, "
          f"{built['instanced_primitives']} primitives rendered from {built['stored_primitives']} stored "
          f"({built['memory_bytes'] / 2**20:.1f} MiB, built in {built['build_seconds']:.2f} s)")

    # 2. Its structure.
    c = field.canopy(leaf_materials=["leaf"])
    print(f"LAI {c['lai']:.3f} (leaves only; exact {field.params['lai_exact']:.3f}), mean leaf angle "
          f"{c['mean_leaf_angle_deg']:.1f} deg, plant density {field.params['plant_density']:.2f} per m^2")

    # 3. The job: 550 nm, the seed's sun, all scattering orders, the field repeated.
    job = ararat.Job()
    job.spectral.bands_nm = [550]
    job.sun.zenith_deg = 45.77
    job.sun.azimuth_deg = (112.6 - 170.0) % 360.0
    job.scene.periodic = True
    job.scene.tile = list(field.tile)
    job.sampling.rays_per_view = a.rays
    job.sampling.max_order = 0
    job.sampling.seed = a.seed

    sweep = ararat.principal_plane(job, np.arange(-75, 76, 5), threads=a.threads, scene=field)
    i0 = int(np.argmin(np.abs(sweep.view_zenith_deg)))
    hs = int(np.argmin(np.abs(sweep.view_zenith_deg - 45)))
    single = sweep.single_uncollided + sweep.single_collided
    print(f"principal plane at 550 nm: nadir BRF {sweep.brf[i0, 0]:.4f} +- {sweep.stderr[i0, 0]:.4f} "
          f"(single {single[i0, 0]:.4f}, multiple {sweep.multiple[i0, 0]:.4f}); "
          f"near the hot spot (+45) {sweep.brf[hs, 0]:.4f} +- {sweep.stderr[hs, 0]:.4f}")

    hemi = job.copy()
    hemi.sensor.view_zenith_deg = list(range(5, 80, 10))
    hemi.sensor.view_azimuth_deg = list(range(0, 360, 30))
    hemi.sampling.rays_per_view = max(1000, a.rays // 4)
    res = ararat.render(hemi, threads=a.threads, scene=field)
    print(f"hemisphere: {len(res.view_zenith_deg)} views, BRF {res.brf.min():.4f} .. {res.brf.max():.4f}, "
          f"largest relative standard error {np.max(res.stderr / res.brf):.3f}")

    # 4. Files.
    files = {}
    files["results (principal plane)"] = sweep.result.write_json(os.path.join(a.out, "maize_principal_plane.json"))
    files["results (hemisphere)"] = res.write_json(os.path.join(a.out, "maize_hemisphere.json"))
    try:
        files["NetCDF (hemisphere)"] = res.to_netcdf(os.path.join(a.out, "maize_hemisphere.nc"))
    except ImportError as e:
        print(f"no NetCDF: {e}", file=sys.stderr)
    try:
        files["principal-plane plot"] = ararat.plot_sweep(
            sweep, os.path.join(a.out, "maize_principal_plane.png"),
            title=f"maize field, LAI {c['lai']:.2f}, 550 nm, sun zenith 45.77 deg")
        files["polar plot"] = ararat.plot_polar(res, os.path.join(a.out, "maize_polar.png"),
                                                title="maize field: BRF at 550 nm over the view hemisphere")
    except ImportError as e:
        print(f"no plots: {e}", file=sys.stderr)
    if not a.no_preview:
        try:
            field.preview(os.path.join(a.out, "maize_scene.png"), width=960, height=640, view_zenith_deg=60,
                          view_azimuth_deg=200)
            files["scene preview"] = os.path.join(a.out, "maize_scene.png")
        except ararat.Error as e:
            print(f"no scene preview: {e}", file=sys.stderr)
    with open(os.path.join(a.out, "maize_canopy.json"), "w") as f:
        json.dump({k: (v.tolist() if isinstance(v, np.ndarray) else v) for k, v in c.items()}, f, indent=1)
    files["canopy structure"] = os.path.join(a.out, "maize_canopy.json")
    print(f"done in {time.perf_counter() - t0:.1f} s")
    for k, v in files.items():
        print(f"{k + ':':28s} {v}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
