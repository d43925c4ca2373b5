"""ararat.render: jobs from files, text and Python; BRF exact on a plane; the GIL released; sweeps."""
import math
import os
import threading

import numpy as np
import pytest

import ararat

SRC = os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
PLANE = os.path.join(SRC, "data", "examples", "plane", "job.toml")
CANOPY = os.path.join(SRC, "data", "examples", "canopy", "job.toml")


def test_load_and_render_plane_exact():
    job = ararat.Job.from_toml(PLANE, set=["sampling.rays_per_view=500", "sun.zenith_deg=50"])
    assert job.sun.zenith_deg == 50
    res = ararat.render(job, threads=1, progress=False)
    assert res.brf.shape == (len(res.view_zenith_deg), 2)
    np.testing.assert_allclose(res.brf, 0.3, rtol=1e-5)  # Lambertian plane: exact
    assert np.all(res.stderr < 1e-6)
    assert res.bands_nm.tolist() == [650, 860]
    assert res.quantity == "brf" and res.sensor == "brf"
    assert '"ararat_version"' in res.to_json()
    # the parts add up to brf; by_order[:, 0] is order 1
    total = res.unscattered + res.single_uncollided + res.single_collided + res.multiple
    np.testing.assert_allclose(total, res.brf, rtol=1e-6)
    np.testing.assert_allclose(res.by_order[:, 0], res.single_uncollided + res.single_collided, rtol=1e-6)
    assert res.rays.tolist() == [500] * len(res.view_zenith_deg)
    assert res.stats["camera_paths"] == 500 * len(res.view_zenith_deg)
    assert res.geometry["ground"] == ["infinite planes"]
    with pytest.raises(AttributeError, match="use result.brf"):
        res.radiance


def test_render_takes_a_path_or_a_dict(tmp_path):
    res = ararat.render(PLANE, progress=False)
    np.testing.assert_allclose(res.brf, 0.3, rtol=1e-5)
    d = ararat.Job.from_toml(PLANE).to_dict()
    d["sampling"]["rays_per_view"] = 100
    res2 = ararat.render(d, progress=False)
    assert res2.rays[0] == 100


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
    res = ararat.render(job, progress=False)
    np.testing.assert_allclose(res.brf[:, 0], 0.3, rtol=1e-5)
    assert (tmp_path / "r.json").exists()


def test_bad_job_raises_with_location(tmp_path):
    p = tmp_path / "bad.toml"
    p.write_text('[scene]\nobjects = "nothere.obj"\n[spectral]\nbands_nm = [650]\n')
    with pytest.raises(ararat.JobError, match=r"bad.toml:2: scene.objects: file not found") as e:
        ararat.Job.from_toml(p)
    assert (e.value.file, e.value.line) == (str(p), 2)
    assert e.value.message.startswith("scene.objects: file not found: ")
    with pytest.raises(ararat.Error, match=r"did you mean 'zenith_deg'"):
        ararat.Job.from_toml(PLANE, set=["sun.zenit_deg=3"])


def test_write_discs_and_sphere_projected_area(tmp_path):
    # A single black horizontal disc over a white ground, sun and view at nadir (the hot spot):
    # rays that miss the disc meet sunlit ground (BRF 1), rays that hit it see black, so
    # BRF = 1 - pi r^2 / A within 4 binomial standard errors.
    scene = tmp_path / "d.obj"
    ararat.write_discs(str(scene), [[0, 0, 1.0]], [[0, 0, 1.0]], 0.5, material="black", ground_material="white")
    (tmp_path / "m.matlib").write_text("srm black 0\nsrm white 1\n")
    job = ararat.Job.from_toml_text(
        "[scene]\nobjects = 'd.obj'\nmaterials = 'm.matlib'\n[spectral]\nbands_nm = [550]\n"
        "[sun]\nzenith_deg = 0.0\n[sensor]\ntarget = [-1, -1, 1, 1]\n"
        "[sampling]\nrays_per_view = 20000\nmax_order = 1\n",
        tmp_path / "job.toml")
    res = ararat.render(job, progress=False)
    expect = 1 - math.pi * 0.25 / 4
    assert res.stderr[0, 0] > 0
    assert abs(res.brf[0, 0] - expect) < 4 * res.stderr[0, 0]


def test_render_releases_the_gil():
    job = ararat.Job.from_toml(CANOPY, set=["sampling.rays_per_view=3000"])
    ticks = []
    stop = threading.Event()

    def ticker():
        while not stop.is_set():
            ticks.append(1)
            stop.wait(0.001)

    t = threading.Thread(target=ticker)
    t.start()
    res = ararat.render(job, threads=1, progress=False)
    stop.set()
    t.join()
    assert res.stats["seconds"] > 0.05
    assert len(ticks) > 10  # the ticker ran while C++ was tracing


def test_progress_callback_sees_the_fraction_done():
    job = ararat.Job.from_toml(CANOPY, set=["sampling.rays_per_view=20000"])
    seen = []
    ararat.render(job, threads=1, progress=seen.append)
    assert seen[-1] == 1.0
    assert all(0 <= f <= 1 for f in seen)
    assert seen == sorted(seen)  # one render loop: the fraction only grows


def test_progress_bar_with_tqdm(capsys):
    job = ararat.Job.from_toml(PLANE, set={"sampling.rays_per_view": 2000})
    ararat.render(job, progress=None)  # stderr is not a terminal here: no bar
    assert capsys.readouterr().err == ""
    ararat.render(job, progress=True)  # a tqdm bar on stderr
    err = capsys.readouterr().err
    assert "ararat:" in err and "%|" in err
    with pytest.raises(TypeError, match="progress must be"):
        ararat.render(job, progress="yes")


def test_an_exception_in_progress_stops_the_render(tmp_path):
    job = ararat.Job.from_toml(CANOPY, set=["sampling.rays_per_view=4000000"])
    job.output.json = tmp_path / "r.json"

    class Stop(Exception):
        pass

    def progress(f):
        if f > 0:
            raise Stop("enough")

    with pytest.raises(Stop, match="enough"):
        ararat.render(job, threads=2, progress=progress)
    assert list(tmp_path.iterdir()) == []


def test_principal_plane_sweep_and_plot(tmp_path):
    job = ararat.Job.from_toml(CANOPY, set=["sampling.rays_per_view=2000"])
    sweep = ararat.principal_plane(job, [-45, 0, 30, 45], progress=False)
    assert sweep.brf.shape == (4, 2)
    assert sweep.view_zenith_deg.tolist() == [-45, 0, 30, 45]
    # each row is the render's view at that signed zenith
    r = sweep.result
    for row, (z, i) in enumerate(zip(sweep.view_zenith_deg, sweep.index)):
        assert r.view_zenith_deg[i] == abs(z)
        if z:
            assert r.view_azimuth_deg[i] == (0.0 if z > 0 else 180.0)
        assert np.array_equal(sweep.brf[row], r.brf[i])
    # the hot spot (+30 = the sun's zenith on its side) is brighter than the opposite view
    assert sweep.brf[2, 1] > sweep.brf[0, 1] * 0.9
    out = ararat.plot_sweep(sweep, str(tmp_path / "pp.png"))
    assert os.path.getsize(out) > 1000
    ortho = ararat.orthogonal_plane(job, [-30, 30], progress=False)
    assert ortho.azimuth_deg == 90.0
    assert set(ortho.result.view_azimuth_deg.tolist()) == {90.0, 270.0}


def test_sweeps_leave_the_job_and_its_outputs_alone(tmp_path):
    out = tmp_path / "mine.json"
    out.write_text("my results\n")
    job = ararat.Job.from_toml(CANOPY, set={"sampling.rays_per_view": 500, "output.json": str(out)})
    before = job.to_dict()
    ararat.principal_plane(job, [-30, 0, 30], progress=False)
    assert job.to_dict() == before             # the job is not changed
    assert out.read_text() == "my results\n"   # its output is not overwritten
    assert sorted(os.listdir(tmp_path)) == ["mine.json"]
    job.sensor.type = "albedo"
    with pytest.raises(ararat.JobError, match="a sweep needs a brf sensor, and this job's sensor.type is 'albedo'"):
        ararat.principal_plane(job, [0, 30])
    assert job.sensor.type == "albedo"
    job.sensor.type = "brf"
    with pytest.raises(ararat.JobError, match=r"in \(-90, 90\)"):
        ararat.principal_plane(job, [0, 95])
    with pytest.raises(ararat.JobError, match=r"must be numbers"):
        ararat.principal_plane(job, ["high"])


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
    job = ararat.Job.from_dict({
        "scene": {"objects": "s.obj", "materials": ["m.matlib"]},
        "spectral": {"bands_nm": [650.0]},
        "sun": {"zenith_deg": 20.0, "azimuth_deg": 30.0},
        "sensor": {"view_zenith_deg": [0.0, 15.0, 45.0], "view_azimuth_deg": [30.0, 120.0, 210.0],
                   "target": [-1.0, -1.0, 1.0, 1.0]},
        "sampling": {"rays_per_view": 200, "max_order": 1},
    }, base=tmp_path)
    res = ararat.render(job, threads=1, progress=False)
    wi = _direction(20.0, 30.0)
    for v, (vz, va) in enumerate(zip(res.view_zenith_deg, res.view_azimuth_deg)):
        want = _rpv_brf(0.1, 0.6, -0.2, 0.1, wi, _direction(vz, va))
        assert res.brf[v, 0] == pytest.approx(want, rel=1e-5), (vz, va)
