"""ararat.Result: bit for bit the CLI's numbers; numpy views of the C++ result (no copies);
xarray and NetCDF; the error classes with file and line; Ctrl-C."""
import gc
import json
import os
import signal
import subprocess
import threading
import time

import numpy as np
import pytest

import ararat

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
PLANE = os.path.join(SRC, "data", "examples", "plane", "job.toml")
CANOPY = os.path.join(SRC, "data", "examples", "canopy", "job.toml")
BIN = os.environ.get("ARARAT_BIN", os.path.join(SRC, "build", "bin", "ararat"))
needs_bin = pytest.mark.skipif(not os.path.exists(BIN), reason=f"ararat binary not built ({BIN})")
ARRAYS = ["brf", "stderr", "unscattered", "single_uncollided", "single_collided", "multiple", "by_order"]


def _without_run_details(doc):
    """The results JSON less what differs between two runs of the same job (times, date, host,
    command line, thread count, and the commit, which each target records when it is linked)."""
    doc = json.loads(json.dumps(doc))
    for k in ("date_utc", "command_line", "threads", "host", "commit"):
        doc["provenance"].pop(k)
    for k in ("seconds", "build_seconds", "trace_seconds", "trace_cpu_seconds", "threads", "memory_bytes"):
        doc["stats"].pop(k)
    return doc


@needs_bin
def test_python_result_equals_the_cli_result_bit_for_bit(tmp_path):
    # The canopy job (all orders, Russian roulette) with a seed of its own: the CLI on 2 threads,
    # Python on 1. Every number of the JSON is the same, and so are the arrays.
    out = tmp_path / "cli.json"
    sets = ["sampling.rays_per_view=3000", "sensor.view_zenith_deg=[0, 30, 60]"]
    cmd = [BIN, "-q", "render", CANOPY, "--seed", "7", "--threads", "2", "-o", str(out)]
    for s in sets:
        cmd += ["--set", s]
    subprocess.run(cmd, check=True)
    cli = json.loads(out.read_text())
    job = ararat.Job.from_toml(CANOPY, set=sets + ["sampling.seed=7"])
    res = ararat.render(job, threads=1, progress=False)
    py = res.to_dict()
    assert cli["provenance"]["seed"] == py["provenance"]["seed"] == 7
    assert _without_run_details(py) == {**_without_run_details(cli), "job": py["job"]}
    assert py["job"]["scene"] == cli["job"]["scene"] and py["job"]["sampling"] == cli["job"]["sampling"]
    for name in ARRAYS:
        want = np.array([v[name if name != "stderr" else "stderr"] for v in cli["views"]])
        assert np.array_equal(getattr(res, name), want), name  # exactly
        se = name + "_stderr" if name not in ("brf", "stderr") else None
        if se:
            assert np.array_equal(getattr(res, se), np.array([v[se] for v in cli["views"]])), se
    assert np.array_equal(res.bands_nm, cli["bands_nm"]) and np.array_equal(res.e_total, cli["e_total"])
    assert res.view_zenith_deg.tolist() == [v["zenith_deg"] for v in cli["views"]]
    assert res.brf.std() > 0  # a real Monte Carlo result, not a constant


def _perspective_job(tmp_path):
    job = ararat.Job.from_toml(PLANE)
    job.sensor.type = "perspective"
    job.sensor.view_zenith_deg = None
    job.sensor.view_azimuth_deg = None
    job.sensor.target = None
    job.sensor.position = (0, -3, 4)
    job.sensor.pixels = (16, 8)
    job.sensor.samples_per_pixel = 4
    job.sky.radiance = 0.2
    return job


def test_arrays_are_views_of_the_result_without_copies(tmp_path):
    res = ararat.render(_perspective_job(tmp_path), progress=False)
    img = res.image
    assert img.shape == (8, 16, 2) and img.dtype == np.float32
    assert res.image_stderr.shape == (8, 16, 2)
    # the C++ result's own pixels: same address, not owned by numpy, the same buffer every time
    assert img.ctypes.data == res._native.data_address("image")
    assert not img.flags.owndata and not img.flags.writeable
    assert np.shares_memory(img, res.image)
    assert res.radiance.ctypes.data == res._native.data_address("value")
    assert np.shares_memory(res.radiance, res.radiance)
    with pytest.raises(ValueError):
        img[0, 0, 0] = 1.0  # read-only: the result stays what was rendered
    with pytest.raises(AttributeError, match="use result.radiance"):
        res.brf
    # the arrays keep the result alive
    keep = img.copy()
    del res
    gc.collect()
    assert np.array_equal(img, keep)
    assert float(img.mean()) > 0


def test_brf_maps_are_views_too(tmp_path):
    job = ararat.Job.from_toml(PLANE, set={"sampling.rays_per_view": 1600, "sensor.pixels": [4, 4],
                                           "sensor.view_zenith_deg": [0, 30], "sensor.view_azimuth_deg": [0]})
    job.output.image = tmp_path / "maps" / "brf.exr"
    res = ararat.render(job, progress=False)
    maps = res.view_images
    assert len(maps) == 2 and maps[0].shape == (4, 4, 2)
    assert maps[0].ctypes.data == res._native.data_address("view_images")
    np.testing.assert_allclose(maps[1], 0.3, rtol=1e-5)
    assert [os.path.basename(v["image"]) for v in res.views] == ["brf_vza0_vaa0.exr", "brf_vza30_vaa0.exr"]


def test_xarray_dataset_and_netcdf_round_trip(tmp_path):
    xr = pytest.importorskip("xarray")
    job = ararat.Job.from_toml(CANOPY, set={"sampling.rays_per_view": 1000, "sky.radiance": 0.1})
    res = ararat.render(job, progress=False)
    ds = res.to_xarray()
    nv, nb = res.brf.shape
    assert dict(ds.sizes) == {"view": nv, "w": nb, "order": res.by_order.shape[1]}
    assert ds["w"].values.tolist() == [650.0, 860.0] and ds["w"].attrs["units"] == "nm"
    assert ds["band"].values.tolist() == ["650nm", "860nm"]
    assert np.array_equal(ds["vza"].values, res.view_zenith_deg) and ds["vza"].dims == ("view",)
    assert np.array_equal(ds["vaa"].values, res.view_azimuth_deg)
    assert float(ds["sza"]) == 30.0 and float(ds["saa"]) == 0.0
    assert ds["vza"].attrs["standard_name"] == "sensor_zenith_angle"
    assert ds["sza"].attrs["standard_name"] == "solar_zenith_angle"
    assert np.array_equal(ds["brf"].values, res.brf) and np.array_equal(ds["brf_stderr"].values, res.stderr)
    assert ds["brf"].attrs["units"] == "1"
    assert ds["brf"].attrs["long_name"] == "hemispherical-directional reflectance factor"  # a sky is on
    for p in ("unscattered", "single_uncollided", "single_collided", "multiple"):
        assert np.array_equal(ds[p].values, getattr(res, p))
        assert np.array_equal(ds[p + "_stderr"].values, getattr(res, p + "_stderr"))
        assert ds[p].attrs["units"] == "1" and ds[p].attrs["long_name"]
    assert np.array_equal(ds["by_order"].values, res.by_order) and ds["order"].values[0] == 1
    assert ds.attrs["quantity"] == "hdrf" and ds.attrs["provenance_seed"] == 1
    assert ds.attrs["ararat_version"] == ararat.__version__
    assert json.loads(ds.attrs["job"]) == res.job
    path = res.to_netcdf(tmp_path / "r.nc")
    assert sorted(os.listdir(tmp_path)) == ["r.nc"]  # written atomically: no temporary left
    with xr.open_dataset(path) as back:
        back.load()
    xr.testing.assert_identical(back, ds)
    assert back["brf"].attrs == ds["brf"].attrs and back.attrs["provenance_commit"] == res.provenance["commit"]


def test_xarray_of_every_sensor(tmp_path):
    xr = pytest.importorskip("xarray")
    # perspective: radiance, and the image on rows and columns
    res = ararat.render(_perspective_job(tmp_path), progress=False)
    ds = res.to_xarray()
    assert "radiance" in ds and "brf" not in ds and ds["radiance"].attrs["units"] == "sr-1"
    assert ds["image"].dims == ("row", "col", "w") and np.array_equal(ds["image"].values, res.image)
    # albedo
    job = ararat.Job.from_toml(PLANE, set={"sensor.type": "albedo", "sampling.rays_per_view": 1000})
    job.sensor.view_zenith_deg = None
    job.sensor.view_azimuth_deg = None
    res = ararat.render(job, progress=False)
    ds = res.to_xarray()
    assert np.array_equal(ds["albedo"].values[0], res.albedo) and ds.attrs["quantity"] == "albedo"
    np.testing.assert_allclose(res.albedo, 0.3, rtol=1e-5)
    # brf maps over the target, north up, on cell centres
    job = ararat.Job.from_toml(PLANE, set={"sampling.rays_per_view": 1600, "sensor.pixels": [4, 2],
                                           "sensor.view_zenith_deg": [0, 30], "sensor.view_azimuth_deg": [0]})
    job.output.image = tmp_path / "maps" / "brf.exr"
    res = ararat.render(job, progress=False)
    ds = res.to_xarray()
    assert ds["brf_map"].dims == ("view", "y", "x", "w") and ds["brf_map"].shape == (2, 2, 4, 2)
    x0, y0, x1, y1 = res.geometry["target"]
    assert ds["x"].values.tolist() == [x0 + (i + 0.5) * (x1 - x0) / 4 for i in range(4)]
    assert ds["y"].values.tolist() == [y1 - (j + 0.5) * (y1 - y0) / 2 for j in range(2)]
    res.to_netcdf(tmp_path / "maps.nc")
    with xr.open_dataset(tmp_path / "maps.nc") as back:
        assert np.array_equal(back["brf_map"].values, ds["brf_map"].values)


def test_sweep_to_xarray():
    pytest.importorskip("xarray")
    job = ararat.Job.from_toml(CANOPY, set={"sampling.rays_per_view": 500})
    sweep = ararat.principal_plane(job, [-30, 0, 30], progress=False)
    ds = sweep.to_xarray()
    assert ds["signed_vza"].values.tolist() == [-30, 0, 30]
    assert np.array_equal(ds["brf"].values, sweep.brf)


def test_errors_carry_file_line_and_message(tmp_path):
    (tmp_path / "m.matlib").write_text("srm soil 0.3\n")
    job_text = "[scene]\nobjects = 's.obj'\nmaterials = 'm.matlib'\n[spectral]\nbands_nm = [550]\n" \
               "[sensor]\ntarget = [-1, -1, 1, 1]\n"
    # a scene that does not parse: ParseError at its line, raised by render before tracing
    (tmp_path / "s.obj").write_text("v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\nv 1 2\n")
    job = ararat.Job.from_toml_text(job_text, tmp_path / "job.toml")
    with pytest.raises(ararat.ParseError) as e:
        ararat.render(job, progress=False)
    assert (e.value.file, e.value.line) == (str(tmp_path / "s.obj"), 5)
    assert str(e.value) == f"{e.value.file}:5: {e.value.message}"
    assert isinstance(e.value, ararat.Error) and isinstance(e.value, RuntimeError)
    # geometry rejected when the traced scene is built: GeometryError at the clone's line
    lines = ["v 0 0 1", "v 0 0 0", "usemtl soil", "plane -2 -1", "v 0 0 0.5", "v 0 0 1",
             "!{", "g a0", "disc -2 -1 0.1", "!}"]
    for i in range(1, 11):  # clones of clones, 10 deep
        lines += ["!{", f"g a{i}", f"clone 0 0 0 a{i - 1}", "!}"]
    (tmp_path / "s.obj").write_text("\n".join(lines + ["clone 1 0 0 a10"]) + "\n")
    with pytest.raises(ararat.GeometryError) as e:
        ararat.render(job, progress=False)
    assert (e.value.file, e.value.line) == (str(tmp_path / "s.obj"), 13)
    assert e.value.message == "clones nested deeper than 8 levels"
    # a job file that cannot be read: IoError, no line
    with pytest.raises(ararat.IoError) as e:
        ararat.Job.from_toml(tmp_path / "absent.toml")
    assert (e.value.file, e.value.line, e.value.message) == (str(tmp_path / "absent.toml"), 0, "cannot open job file")
    # a job file with a TOML syntax error: JobError at its line
    (tmp_path / "bad.toml").write_text("[sun]\nzenith_deg = = 3\n")
    with pytest.raises(ararat.JobError) as e:
        ararat.Job.from_toml(tmp_path / "bad.toml")
    assert e.value.line == 2


def test_warnings_reach_the_result():
    job = ararat.Job.from_toml(PLANE, set=["sensor.fov_deg=40", "sampling.rays_per_view=100"])
    res = ararat.render(job, progress=False)
    assert any("sensor.fov_deg is not used by a brf sensor" in w for w in res.warnings)


def test_ctrl_c_stops_a_long_render_within_a_second(tmp_path):
    # A render that would take hours; SIGINT sent from another thread once tracing runs.
    old = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        job = ararat.Job.from_toml(CANOPY, set={"sampling.rays_per_view": 4_000_000})  # minutes
        job.output.json = tmp_path / "r.json"
        tracing = threading.Event()
        sent = []

        def progress(f):
            if f > 0:
                tracing.set()

        def interrupt():
            tracing.wait(60)
            time.sleep(0.3)
            sent.append(time.monotonic())
            signal.pthread_kill(threading.main_thread().ident, signal.SIGINT)

        t = threading.Thread(target=interrupt)
        t.start()
        with pytest.raises(KeyboardInterrupt):
            ararat.render(job, threads=2, progress=progress)
        stopped = time.monotonic()
        t.join()
        assert sent, "the render never started tracing"
        print(f"stopped {stopped - sent[0]:.3f} s after SIGINT")
        assert stopped - sent[0] < 1.0
        assert list(tmp_path.iterdir()) == []  # no output, no temporary file
    finally:
        signal.signal(signal.SIGINT, old)
