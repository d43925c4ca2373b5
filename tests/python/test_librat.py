"""ararat.librat: librat camera/light files and options converted to jobs, then rendered.

The expected values are worked out by hand from librat's own conventions (its camera parser
in src/ratFront.c, options in src/fratP.c, waveband files in src/sensor_rsr.c):
  * librat's geometry.zenith z / geometry.azimuth a put the camera or sun at
    (sin z sin a, -sin z cos a, cos z) from the point viewed; ours is
    (sin z sin phi, sin z cos phi, cos z), so phi = 180 - a;
  * an orthographic camera with geometry.idealArea A sees an A x A square on the ground,
    centred on geometry.lookAt when geometry.boomLength is given;
  * nPixels x rpp rays; a perspective camera with idealArea A at boomLength B is
    2 atan(A / 2B) wide, its image sqrt(N / cos z) x sqrt(N cos z) pixels;
  * defaults: sky radiance 1 (0 with -RATblack), first order only (-RATm 1), sun term 1 = E/pi.
"""
import importlib.util
import json
import math
import os
import shutil
import subprocess
import sys

import pytest

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
EX = os.path.join(SRC, "data", "examples", "librat")
PLANE = os.path.join(SRC, "data", "examples", "plane", "plane.obj")  # srm soil 0.3 on z = 0
MODULE = os.path.join(SRC, "bindings", "python", "ararat", "librat.py")
SCRIPT = os.path.join(SRC, "scripts", "librat2job")
BIN = os.environ.get("ARARAT_BIN", os.path.join(SRC, "build", "bin", "ararat"))


def _load_librat():
    """ararat.librat from the package when it imports (the build tree has it after configure);
    otherwise the pure-Python source file itself, which needs no compiled module."""
    try:
        from ararat import librat  # noqa: PLC0415
        return librat
    except ImportError:
        spec = importlib.util.spec_from_file_location("ararat_librat_source", MODULE)
        mod = importlib.util.module_from_spec(spec)
        sys.modules[spec.name] = mod
        spec.loader.exec_module(mod)
        return mod


librat = _load_librat()
needs_bin = pytest.mark.skipif(not os.path.exists(BIN), reason=f"ararat binary not built ({BIN})")


@pytest.fixture
def in_examples(monkeypatch):
    """librat opens the files named in options and camera files from the current folder."""
    monkeypatch.chdir(EX)


def _convert(tmp_path, cameras, light="light.dat", options=(), scene="scene.obj", **kw):
    opts = [*options, "-RATsensor_wavebands", "wavebands.dat"]
    return librat.convert(scene, cameras, light, opts, job_path=str(tmp_path / "job.toml"), **kw)


# ---------------------------------------------------------------------------------- (a) keys

def test_orthographic_camera_and_light(tmp_path, in_examples):
    c = _convert(tmp_path, "cam_ortho.dat")
    j = c.job
    # cam_ortho.dat: zenith 30, azimuth 0 -> camera at (0, -sin 30, cos 30): south, our azimuth 180
    assert j["sensor"]["type"] == "brf"
    assert j["sensor"]["view_zenith_deg"] == [30.0]
    assert j["sensor"]["view_azimuth_deg"] == [180.0]
    # idealArea 4 around lookAt (1, 2, 0) with boomLength 100: x 1 +- 2, y 2 +- 2 on z = 0
    assert j["sensor"]["target"] == [-1.0, 0.0, 3.0, 4.0]
    assert j["sensor"]["reference_z"] == 0.0
    # nPixels 2500 x rpp 4
    assert j["sampling"]["rays_per_view"] == 10000
    # librat's defaults, written out: first order only, sky radiance 1, sun E = pi
    assert j["sampling"]["max_order"] == 1
    assert j["sky"]["radiance"] == 1.0
    assert j["sun"]["irradiance"] == math.pi
    # light.dat: zenith 30, azimuth 0 -> the sun on the camera's side (hot spot)
    assert (j["sun"]["zenith_deg"], j["sun"]["azimuth_deg"]) == (30.0, 180.0)
    # wavebands.dat: "0 550 / 1 650 / 2 860"
    assert j["spectral"]["bands_nm"] == [550.0, 650.0, 860.0]
    assert j["scene"]["objects"] == os.path.relpath(os.path.join(EX, "scene.obj"), str(tmp_path)).replace(os.sep, "/")
    text = c.to_toml()
    assert "radiance = 1.0  # librat's default sky: uniform radiance 1 (libararat's default is 0)" in text
    assert "first order only (libararat's default 0 = unlimited)" in text


def test_options(tmp_path, in_examples):
    c = _convert(tmp_path, "cam_ortho.dat", options=["-RATm", "20", "-RATblack", "-RATr", "7",
                                                     "-RATdirect", "solar.dat"])
    j = c.job
    assert j["sampling"]["max_order"] == 20
    assert j["sky"]["radiance"] == 0.0
    assert j["sampling"]["seed"] == 7
    assert j["sun"]["irradiance"] == os.path.relpath(os.path.join(EX, "solar.dat"), str(tmp_path)).replace(os.sep, "/")
    # librat reads only the first row of -RATdirect without a sky map: said, with the value (1.6)
    assert any("first row" in w and "sun.irradiance=1.6" in w for w in c.warnings)
    # the old option forms mean the same to librat
    assert _convert(tmp_path, "cam_ortho.dat", options=["-m", "3", "--black"]).job["sampling"]["max_order"] == 3
    # options with no effect on the result are warnings, never silently dropped
    c = _convert(tmp_path, "cam_ortho.dat", options=["-RATv", "1", "-RATn", "-RATtolerance", "1e-5"])
    assert len([w for w in c.warnings if w.startswith("-RAT")]) == 3


def test_perspective_camera(tmp_path, in_examples):
    j = _convert(tmp_path, "cam_persp.dat").job
    s = j["sensor"]
    assert s["type"] == "perspective"
    # zenith 45, azimuth 90 (east), 10 from lookAt (0, 0, 0): (10 sin 45, 0, 10 cos 45)
    assert s["position"] == pytest.approx([10 / math.sqrt(2), 0.0, 10 / math.sqrt(2)], abs=1e-8)
    assert s["look_at"] == [0.0, 0.0, 0.0]
    # idealArea 5 at boomLength 10: 2 atan(5 / 20)
    assert s["fov_deg"] == pytest.approx(math.degrees(2 * math.atan(0.25)), abs=1e-8)
    # 4096 pixels at aspect 1/cos 45: int(sqrt(4096 sqrt 2) + 0.5) = 76, int(sqrt(4096 / sqrt 2) + 0.5) = 54
    assert s["pixels"] == [76, 54]
    assert s["samples_per_pixel"] == 4
    assert j["output"]["image"].endswith("persp.exr")  # result.image "persp.hips"


def test_several_cameras_make_one_view_grid(tmp_path, in_examples):
    j = _convert(tmp_path, ["cam_nadir.dat", "cam_ortho.dat"]).job
    assert j["sensor"]["view_zenith_deg"] == [0.0, 30.0]
    assert j["sensor"]["view_azimuth_deg"] == [180.0]
    # azimuths 90 and 0 at zenith 30 and only 0 at 60 do not make a grid: an error, not a guess
    (tmp_path / "a.dat").write_text("camera {\n geometry.zenith = 30;\n geometry.azimuth = 90;\n}\n"
                                    "camera {\n geometry.zenith = 30;\n geometry.azimuth = 0;\n}\n"
                                    "camera {\n geometry.zenith = 60;\n geometry.azimuth = 0;\n}\n")
    with pytest.raises(librat.LibratError, match="grid"):
        _convert(tmp_path, str(tmp_path / "a.dat"))


def test_azimuth_convention():
    def views(zen, az):
        cam = f"camera {{\n geometry.zenith = {zen};\n geometry.azimuth = {az};\n}}\n"
        s = librat.convert_text(camera=cam, light=cam).job
        return (s["sensor"]["view_zenith_deg"][0], s["sensor"]["view_azimuth_deg"][0],
                s["sun"]["zenith_deg"], s["sun"]["azimuth_deg"])
    assert views(40, 0) == (40.0, 180.0, 40.0, 180.0)   # south
    assert views(40, 90) == (40.0, 90.0, 40.0, 90.0)    # east: (sin z, 0, cos z)
    assert views(40, 180) == (40.0, 0.0, 40.0, 0.0)     # north
    assert views(40, 270) == (40.0, 270.0, 40.0, 270.0)  # west
    assert views(-40, 0) == (40.0, 0.0, 40.0, 0.0)      # a negative zenith is the other side


def test_stdin_commands(tmp_path, in_examples):
    j = _convert(tmp_path, [], light=None, stdin="input.ip").job  # "14 cam_ortho.dat light.dat"
    assert j["sensor"]["view_zenith_deg"] == [30.0] and j["sun"]["azimuth_deg"] == 180.0


# ------------------------------------------------------------------------- (b) loader, render

def _render(job, tmp_path, rays=2000):
    out = tmp_path / "out.json"
    r = subprocess.run([BIN, "render", str(job), "--set", f"sampling.rays_per_view={rays}", "-o", str(out), "-q"],
                       capture_output=True, text=True, timeout=600)
    assert r.returncode == 0, r.stderr
    return json.loads(out.read_text())


@needs_bin
def test_plane_brf_is_rho_exactly(tmp_path, in_examples):
    # Lambertian plane (rho = 0.3) under a point sun, sky off: the estimator has no variance
    c = librat.convert(PLANE, ["cam_nadir.dat", "cam_ortho.dat"], "light.dat",
                       ["-RATblack", "-RATsensor_wavebands", "wavebands.dat"], job_path=str(tmp_path / "job.toml"))
    librat.write_job(c, tmp_path / "job.toml")
    res = _render(tmp_path / "job.toml", tmp_path)
    assert [(v["zenith_deg"], v["azimuth_deg"]) for v in res["views"]] == [(0.0, 180.0), (30.0, 180.0)]
    for v in res["views"]:
        assert all(abs(b - 0.3) < 1e-6 for b in v["brf"]), v


@needs_bin
def test_plane_hdrf_with_librat_sky(tmp_path, in_examples):
    # librat's default sky (radiance 1) on, all orders: the HDRF of a Lambertian plane is rho too
    c = librat.convert(PLANE, "cam_ortho.dat", "light.dat", ["-RATm", "5", "-RATsensor_wavebands", "wavebands.dat"],
                       job_path=str(tmp_path / "job.toml"))
    librat.write_job(c, tmp_path / "job.toml")
    v = _render(tmp_path / "job.toml", tmp_path)["views"][0]
    for b, se in zip(v["brf"], v["stderr"]):
        assert abs(b - 0.3) < 4 * se + 1e-6


@needs_bin
def test_script_end_to_end(tmp_path):
    job = tmp_path / "job.toml"
    r = subprocess.run([SCRIPT, PLANE, "--camera", os.path.join(EX, "cam_ortho.dat"), "--light",
                        os.path.join(EX, "light.dat"), "-o", str(job), "--", "-RATblack", "-RATsensor_wavebands",
                        os.path.join(EX, "wavebands.dat")], capture_output=True, text=True, cwd=str(tmp_path))
    assert r.returncode == 0, r.stderr
    v = _render(job, tmp_path)["views"][0]
    assert all(abs(b - 0.3) < 1e-6 for b in v["brf"])


@needs_bin
def test_example_scene_renders(tmp_path, in_examples):
    c = _convert(tmp_path, "cam_persp.dat", options=["-RATm", "3"])
    c.job.pop("output")  # keep the repository clean: no image or results next to the examples
    librat.write_job(c, tmp_path / "job.toml")
    v = _render(tmp_path / "job.toml", tmp_path, rays=1)["views"][0]
    assert len(v["radiance"]) == 3 and all(x > 0 for x in v["radiance"])


# ------------------------------------------------------------------------------- (c) errors

@pytest.mark.parametrize("body, line, message", [
    ("camera {\n geometry.zenith = 30;\n geometry.zenit = 3;\n}\n", 3, r"unknown camera key 'geometry.zenit' "
                                                                         r"\(did you mean 'geometry.zenith'\?\)"),
    ("camera {\n geometry.zenith = 30;\n", 1, r"not closed: '}' missing"),
    ("camera {\n geometry.zenith = 30;\n lidar.nBins = 100;\n}\n", 3, r"lidar"),
    ("camera {\n result.integral.mode = \"distance\"\n}\n", 2, r"lidar"),
    ("camera {\n geometry.zenith = thirty;\n}\n", 2, r"expected a number"),
    ("geometry.zenith = 30;\n", 1, r"outside a 'camera"),
    ("camera {\n geometry.perspective\n}\n", 2, r"expected 'key = value'"),
    ("camera {\n geometry.zenith = 95;\n}\n", 2, r"\[0, 90\)"),
])
def test_bad_camera_file_names_file_and_line(tmp_path, in_examples, body, line, message):
    p = tmp_path / "cam.dat"
    p.write_text(body)
    with pytest.raises(librat.LibratError, match=rf"cam\.dat:{line}: .*{message}") as e:
        _convert(tmp_path, str(p))
    assert isinstance(e.value, ValueError) and e.value.line == line


@pytest.mark.parametrize("options, message", [
    (["-RATlidar"], "lidar has no libararat equivalent"),
    (["-RATsun_position", "0", "0", "10"], "finite position"),
    (["-RATm", "0"], "no scattering"),
    (["-RATfoo"], "unknown librat option"),
    (["-RATm", "2", "stray.obj"], "unexpected argument"),
])
def test_unconvertible_options(tmp_path, in_examples, options, message):
    with pytest.raises(librat.LibratError, match=message):
        _convert(tmp_path, "cam_ortho.dat", options=options)


def test_bad_waveband_and_light_files(tmp_path, in_examples):
    (tmp_path / "wb.dat").write_text("0 550\n1 six-fifty\n")
    with pytest.raises(librat.LibratError, match=r"wb\.dat:2: expected 'index wavelength_nm'"):
        librat.convert("scene.obj", "cam_ortho.dat", "light.dat", ["-RATsensor_wavebands", str(tmp_path / "wb.dat")])
    (tmp_path / "l.dat").write_text("camera {\n geometry.perspective = TRUE;\n geometry.fieldOfView = 10;\n}\n")
    with pytest.raises(librat.LibratError, match=r"l\.dat:1: .*finite \(point\) source"):
        _convert(tmp_path, "cam_ortho.dat", light=str(tmp_path / "l.dat"))


def test_cli_error_keeps_the_output_untouched(tmp_path):
    bad = tmp_path / "cam.dat"
    bad.write_text("camera {\n geometry.zenith = 30;\n lidar.nBins = 10;\n}\n")
    good = tmp_path / "job.toml"
    good.write_text("# a good job\n")
    args = [PLANE, "--camera", str(bad), "-o", str(good), "--",
            "-RATsensor_wavebands", os.path.join(EX, "wavebands.dat")]
    r = subprocess.run([sys.executable, MODULE, *args], capture_output=True, text=True)
    assert r.returncode == 1
    assert f"{bad}:3: lidar.nBins" in r.stderr
    assert good.read_text() == "# a good job\n"
    fresh = tmp_path / "new.toml"
    args[4] = str(fresh)
    r = subprocess.run([sys.executable, MODULE, *args], capture_output=True, text=True)
    assert r.returncode == 1 and not fresh.exists()
    assert [f for f in os.listdir(tmp_path) if f.endswith(".tmp")] == []
    if shutil.which("bash"):
        r = subprocess.run([SCRIPT, *args], capture_output=True, text=True)
        assert r.returncode == 1 and not fresh.exists()
    r = subprocess.run([sys.executable, MODULE, PLANE, "--camera", str(bad), "-RATm", "3"],
                       capture_output=True, text=True)
    assert r.returncode == 2 and "after '--'" in r.stderr


def test_real_loader_accepts_the_job(tmp_path, in_examples):
    ararat = pytest.importorskip("ararat", exc_type=ImportError)
    if not hasattr(ararat, "Job"):
        pytest.skip("compiled module not importable")
    for cams in (["cam_nadir.dat", "cam_ortho.dat"], "cam_persp.dat"):
        c = _convert(tmp_path, cams, options=["-RATm", "4"])
        librat.write_job(c, tmp_path / "job.toml")
        job = ararat.Job.from_toml(tmp_path / "job.toml")
        assert job.sampling.max_order == 4
        assert job.sky.radiance == 1.0
        assert list(job.spectral.bands_nm) == [550.0, 650.0, 860.0]
        assert job.sensor.type == c.job["sensor"]["type"]
