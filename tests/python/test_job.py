"""ararat.Job: the job file's names, every field read by the C++ job loader (the CLI's messages),
to_dict/from_dict/to_toml round trips, copies."""
import copy
import os
import pickle
import subprocess

import pytest

import ararat

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
PLANE = os.path.join(SRC, "data", "examples", "plane", "job.toml")
CANOPY = os.path.join(SRC, "data", "examples", "canopy", "job.toml")
BIN = os.environ.get("ARARAT_BIN", os.path.join(SRC, "build", "bin", "ararat"))
needs_bin = pytest.mark.skipif(not os.path.exists(BIN), reason=f"ararat binary not built ({BIN})")


def test_fields_have_the_job_file_names_and_defaults():
    job = ararat.Job()
    assert job.sun.zenith_deg == 30.0 and job.sun.azimuth_deg == 0.0
    assert job.sun.irradiance == 1.0 and job.sky.radiance == 0.0
    assert job.sensor.type == "brf" and job.sensor.view_zenith_deg == (0.0,)
    assert job.sensor.target is None and job.scene.tile is None and job.sensor.reference_z is None
    assert job.sensor.pixels == (64, 64) and job.sampling.rays_per_view == 100000
    assert set(dir(job.sampling)) >= {"rays_per_view", "max_order", "seed", "orders_tallied"}
    assert list(job.to_dict()) == list(ararat.job.TABLES)


def test_setting_fields_without_value_wrappers(tmp_path):
    job = ararat.Job.from_toml(PLANE)
    job.sun.zenith_deg = 30
    job.sky.radiance = 1.0                  # a number: no .value
    assert job.sky.radiance == 1.0
    (tmp_path / "sky.dat").write_text("400 0.1\n900 0.2\n")
    job.sky.radiance = tmp_path / "sky.dat"  # or a spectrum file (path-like)
    assert job.sky.radiance == str(tmp_path / "sky.dat")
    job.sky.radiance = 0.5
    assert job.sky.radiance == 0.5
    job.sensor.view_zenith_deg = [0, 30]    # ints, numpy arrays, tuples: TOML lists
    import numpy as np
    job.sensor.view_azimuth_deg = np.array([0.0, 90.0])
    assert job.sensor.view_azimuth_deg == (0.0, 90.0)
    job.sampling.rays_per_view = np.int64(1000)
    assert job.sampling.rays_per_view == 1000
    job.sensor.target = (-1, -1, 1, 1)
    assert job.sensor.target == (-1.0, -1.0, 1.0, 1.0)
    job.sensor.target = None                # back to the default (the scene's bounds)
    assert job.sensor.target is None
    del job.sun.zenith_deg
    assert job.sun.zenith_deg == 30.0
    with pytest.raises(AttributeError):     # lists come back as tuples: no silent in-place edits
        job.sensor.view_zenith_deg.append(60)


def test_relative_paths_are_read_from_the_current_folder(tmp_path, monkeypatch):
    (tmp_path / "s.obj").write_text("v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n")
    monkeypatch.chdir(tmp_path)
    job = ararat.Job()
    job.scene.objects = "s.obj"
    assert job.scene.objects == str(tmp_path / "s.obj")  # made absolute, as --set does
    job.output.json = "out/r.json"
    assert job.output.json == str(tmp_path / "out" / "r.json")


@pytest.mark.parametrize("key, value, message", [
    ("sun.zenith_deg", 95, "sun.zenith_deg must be in [0, 90) degrees (got 95.000000)"),
    ("sun.zenith_deg", "high", "sun.zenith_deg must be a number"),
    ("sampling.rays_per_view", 1.5, "sampling.rays_per_view must be an integer"),
    ("sampling.rays_per_view", 0, "sampling.rays_per_view must be >= 1 (got 0)"),
    ("sensor.type", "brdf", "sensor.type must be brf, perspective or albedo (got 'brdf') (did you mean 'brf'?)"),
    ("sensor.pixels", [0, 4], "sensor.pixels must be [width, height], positive integers"),
    ("sky.radiance", -1, "sky.radiance must be >= 0"),
    ("output.image", "x.png", "output.image must end in .exr, .tif, .tiff or .hips (multi-band float images)"),
    ("sun.zenit_deg", 3, "unknown key 'sun.zenit_deg' (did you mean 'zenith_deg'?)"),
    ("sunn.zenith_deg", 3, "unknown table 'sunn' (did you mean 'sun'?)"),
])
def test_a_bad_field_raises_at_once_naming_it(key, value, message):
    job = ararat.Job.from_toml(PLANE)
    before = job.to_dict()
    table, k = key.split(".")
    with pytest.raises(ararat.JobError) as e:
        setattr(getattr(job, table), k, value) if table in ararat.job.TABLES else job.set(key, value)
    assert e.value.message == message and str(e.value) == message
    assert (e.value.file, e.value.line) == ("", 0)
    assert job.to_dict() == before  # unchanged


@needs_bin
def test_field_errors_are_the_cli_messages(tmp_path):
    # `ararat render JOB --set key=value` prints "ararat: --set key=value: MESSAGE"; Python says MESSAGE
    for key, text, value in [("sun.zenith_deg", "95", 95), ("sampling.branching", "100", 100),
                             ("sensor.fov_deg", "180", 180), ("sun.zenit_deg", "3", 3)]:
        r = subprocess.run([BIN, "render", PLANE, "--set", f"{key}={text}", "-o", str(tmp_path / "r.json")],
                           capture_output=True, text=True)
        assert r.returncode == 1
        prefix = f"ararat: --set {key}={text}: "
        line = r.stderr.strip().splitlines()[-1]
        assert line.startswith(prefix), line
        with pytest.raises(ararat.JobError) as e:
            ararat.Job.from_toml(PLANE).set(key, value)
        assert e.value.message == line[len(prefix):]


def test_reading_an_unknown_field_is_an_attribute_error_and_a_job_error():
    job = ararat.Job()
    with pytest.raises(ararat.JobError, match=r"unknown key 'sun.zenit_deg' \(did you mean 'zenith_deg'\?\)"):
        job.sun.zenit_deg
    assert not hasattr(job.sun, "zenit_deg")
    assert getattr(job.sensor, "fov", None) is None
    with pytest.raises(ararat.JobKeyError, match="unknown table 'sensors'"):
        job.sensors
    with pytest.raises(ararat.JobError, match="unknown table 'senor'"):
        job.senor = {}


def test_checks_between_fields_wait_for_validate_and_render():
    job = ararat.Job.from_toml(PLANE)
    job.sampling.branching = 4  # fine alone; max_order is 0 (unlimited) in this job
    with pytest.raises(ararat.JobError, match="sampling.branching > 1 needs a finite sampling.max_order"):
        job.validate()
    with pytest.raises(ararat.JobError, match="sampling.branching > 1"):
        ararat.render(job, progress=False)  # raised before any tracing
    job.sampling.max_order = 3
    job.validate()
    with pytest.raises(ararat.JobError, match=r"^<job>: scene.objects is required$"):
        ararat.Job().validate()


def test_from_dict_reads_every_key_with_the_loader(tmp_path):
    (tmp_path / "s.obj").write_text("v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n")
    (tmp_path / "m.matlib").write_text("srm soil 0.3\n")
    d = {"scene": {"objects": "s.obj", "materials": "m.matlib"}, "spectral": {"bands_nm": [650]},
         "sun": {"zenith_deg": 20}, "sensor": {"target": [-1, -1, 1, 1]}, "sampling": {"rays_per_view": 100}}
    job = ararat.Job.from_dict(d, base=tmp_path)
    assert job.scene.objects == str(tmp_path / "s.obj")
    assert job.scene.materials == (str(tmp_path / "m.matlib"),)
    assert job.sun.zenith_deg == 20.0
    with pytest.raises(ararat.JobError, match=r"unknown key 'sun.zenit_deg'"):
        ararat.Job.from_dict({**d, "sun": {"zenit_deg": 20}}, base=tmp_path)
    with pytest.raises(ararat.JobError, match=r"^<job>: \[spectral\] needs bands_nm"):
        ararat.Job.from_dict({"scene": d["scene"]}, base=tmp_path)
    with pytest.raises(ararat.JobError, match=r"'sun' must be a table"):
        ararat.Job.from_dict({**d, "sun": 3}, base=tmp_path)
    # to_dict -> from_dict gives the same job, with None/""/[] for keys at their default
    again = ararat.Job.from_dict(job.to_dict())
    assert again == job


def test_table_assignment_replaces_the_table():
    job = ararat.Job.from_toml(CANOPY)
    job.sun = {"zenith_deg": 45}
    assert job.sun.zenith_deg == 45.0 and job.sun.azimuth_deg == 0.0
    other = ararat.Job()
    other.sun = job.sun
    assert other.sun == job.sun
    with pytest.raises(ararat.JobError, match="sun.half_angle_deg must be in"):
        job.sun = {"zenith_deg": 10, "half_angle_deg": 20}
    assert job.sun.zenith_deg == 45.0  # all or nothing


def test_to_toml_round_trips(tmp_path):
    job = ararat.Job.from_toml(CANOPY, set={"sun.zenith_deg": 40, "sky.radiance": 0.1})
    text = job.to_toml()
    assert "zenith_deg = 40.0" in text and "radiance = 0.1" in text
    assert "samples_per_pixel" not in text  # defaults are left out (no warnings on reload)
    again = ararat.Job.from_toml_text(text, tmp_path / "elsewhere.toml")  # absolute paths
    assert again == job
    assert again.warnings == ()
    full = ararat.Job.from_toml_text(job.to_toml(defaults=True), tmp_path / "full.toml")
    assert full == job
    # saved next to the scene with relative paths, and read back from there
    p = job.save(tmp_path / "sub" / "job.toml")
    assert '"../' in open(p).read()
    assert ararat.Job.from_toml(p) == job


def test_copies_are_independent():
    job = ararat.Job.from_toml(PLANE)
    for c in (job.copy(), copy.copy(job), copy.deepcopy(job), pickle.loads(pickle.dumps(job))):
        assert c == job
        c.sun.zenith_deg = 10
        assert job.sun.zenith_deg == 30.0


def test_loader_warnings_are_kept(tmp_path):
    job = ararat.Job.from_toml(PLANE, set=["sensor.fov_deg=40"])
    assert any("sensor.fov_deg is not used by a brf sensor" in w for w in job.warnings)
