"""Python bindings: job model, render returning numpy arrays, errors as ararat.Error."""
import math
import os
import threading

import numpy as np
import pytest

import ararat

SRC = os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PLANE = os.path.join(SRC, "data", "examples", "plane", "job.toml")


def test_load_and_render_plane_exact():
    job = ararat.load_job(PLANE, set=["sampling.rays_per_view=500", "sun.zenith_deg=50"])
    assert job.sun.zenith_deg == 50
    res = ararat.render(job, threads=1)
    assert res["brf"].shape == (len(res["view_zenith_deg"]), 2)
    np.testing.assert_allclose(res["brf"], 0.3, rtol=1e-5)  # Lambertian plane: exact
    assert np.all(res["stderr"] < 1e-6)
    assert res["bands_nm"].tolist() == [650, 860]
    assert '"ararat_version"' in res["json"]


def test_job_built_in_python_matches_loaded_job(tmp_path):
    job = ararat.Job()
    job.scene.objects = os.path.join(SRC, "data", "examples", "plane", "plane.obj")
    job.spectral.bands_nm = [550.0]
    job.sun.zenith_deg = 10.0
    job.sensor.view_zenith_deg = [0.0, 40.0]
    job.sensor.view_azimuth_deg = [90.0]
    job.sensor.target = (-1.0, -1.0, 1.0, 1.0)
    job.sampling.rays_per_view = 200
    job.output.json = str(tmp_path / "r.json")
    res = ararat.render(job)
    np.testing.assert_allclose(res["brf"][:, 0], 0.3, rtol=1e-5)
    assert (tmp_path / "r.json").exists()


def test_bad_job_raises_with_location(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[scene]\nobjects = "nothere.obj"\n[spectral]\nbands_nm = [650]\n')
    with pytest.raises(ararat.Error, match=r"bad.toml:2: scene.objects: file not found"):
        ararat.load_job(str(p))
    with pytest.raises(ararat.Error, match=r"did you mean 'zenith_deg'"):
        ararat.load_job(PLANE, set=["sun.zenit_deg=3"])


def test_write_discs_and_sphere_projected_area(tmp_path):
    # A single black horizontal disc over a white ground, sun and view at nadir (the hot spot):
    # rays that miss the disc meet sunlit ground (BRF 1), rays that hit it see black, so
    # BRF = 1 - pi r^2 / A within 4 binomial standard errors.
    scene = tmp_path / "d.obj"
    ararat.write_discs(str(scene), [[0, 0, 1.0]], [[0, 0, 1.0]], 0.5, material="black", ground_material="white")
    (tmp_path / "m.matlib").write_text("srm black 0\nsrm white 1\n")
    job = ararat.parse_job(
        "[scene]\nobjects = 'd.obj'\nmaterials = 'm.matlib'\n[spectral]\nbands_nm = [550]\n"
        "[sun]\nzenith_deg = 0.0\n[sensor]\ntarget = [-1, -1, 1, 1]\n"
        "[sampling]\nrays_per_view = 20000\nmax_order = 1\n",
        str(tmp_path / "job.toml"))
    res = ararat.render(job)
    expect = 1 - math.pi * 0.25 / 4
    assert res["stderr"][0, 0] > 0
    assert abs(res["brf"][0, 0] - expect) < 4 * res["stderr"][0, 0]


def test_render_releases_the_gil():
    job = ararat.load_job(os.path.join(SRC, "data", "examples", "canopy", "job.toml"),
                          set=["sampling.rays_per_view=3000"])
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    res = ararat.render(job, threads=1)
    stop.set()
    t.join()
    assert res["stats"]["seconds"] > 0.05
    assert len(ticks) > 10  # the ticker ran while C++ was tracing


def test_principal_plane_sweep_and_plot(tmp_path):
    job = ararat.load_job(os.path.join(SRC, "data", "examples", "canopy", "job.toml"),
                          set=["sampling.rays_per_view=2000"])
    sweep = ararat.principal_plane(job, [-45, 0, 30, 45])
    assert sweep["brf"].shape == (4, 2)
    # the hot spot (+30 = the sun's zenith on its side) is brighter than the opposite view
    assert sweep["brf"][2, 1] > sweep["brf"][0, 1] * 0.9
    out = ararat.plot_sweep(sweep, str(tmp_path / "pp.png"))
    assert os.path.getsize(out) > 1000


def _rpv_brf(rho0, k, theta, rhoc, wi, wo):
    """Rahman-Pinty-Verstraete BRF written out independently (docs/reflectance-models.md):
    wi towards the sun, wo towards the viewer, both unit vectors with z up."""
    mi, mo = wi[2], wo[2]
    cos_g = float(np.dot(wi, wo))
    f = (1 - theta**2) / (1 + 2 * theta * cos_g + theta**2) ** 1.5
    big_g = np.linalg.norm(wi[:2] / mi - wo[:2] / mo)
    return rho0 * (mi * mo * (mi + mo)) ** (k - 1) * f * (1 + (1 - rhoc) / (1 + big_g))


def _direction(zenith_deg, azimuth_deg):
    # docs/physics.md: azimuth clockwise from north (+y) towards east (+x)
    z, a = math.radians(zenith_deg), math.radians(azimuth_deg)
    return np.array([math.sin(z) * math.sin(a), math.sin(z) * math.cos(a), math.cos(z)])


def test_rpv_plane_through_python_equals_the_formula(tmp_path):
    # The Python render builds materials with the library's build_materials, as the CLI does:
    # a flat RPV plane under a point sun gives the model's value at every view, exactly.
    (tmp_path / "m.matlib").write_text("rpv soil rho0=0.1 k=0.6 theta=-0.2 rhoc=0.1\n")
    (tmp_path / "s.obj").write_text("v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n")
    job = ararat.Job()
    job.scene.objects = str(tmp_path / "s.obj")
    job.scene.materials = [str(tmp_path / "m.matlib")]
    job.spectral.bands_nm = [650.0]
    job.sun.zenith_deg = 20.0
    job.sun.azimuth_deg = 30.0
    job.sensor.view_zenith_deg = [0.0, 15.0, 45.0]
    job.sensor.view_azimuth_deg = [30.0, 120.0, 210.0]
    job.sensor.target = (-1.0, -1.0, 1.0, 1.0)
    job.sampling.rays_per_view = 200
    job.sampling.max_order = 1
    res = ararat.render(job, threads=1)
    wi = _direction(20.0, 30.0)
    for v, (vz, va) in enumerate(zip(res["view_zenith_deg"], res["view_azimuth_deg"])):
        want = _rpv_brf(0.1, 0.6, -0.2, 0.1, wi, _direction(vz, va))
        assert res["brf"][v, 0] == pytest.approx(want, rel=1e-5), (vz, va)
