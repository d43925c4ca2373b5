// Job files: defaults, overrides and every class of bad input (FORMATS.md §3), each giving
// "file:line: message" before any tracing.
#include <filesystem>
#include <fstream>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/io/job.hpp"
#include "catch.hpp"

using namespace ararat;
namespace fs = std::filesystem;

namespace {

struct TempDir {
    fs::path dir;
    TempDir() {
        dir = fs::temp_directory_path() / ("ararat_job_test_" + std::to_string(::getpid()) + "_" +
                                           std::to_string(counter()++));
        fs::create_directories(dir);
        write("scene.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
        write("scene.matlib", "srm soil 0.3\n");
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(dir, ec);
    }
    static int& counter() { static int c = 0; return c; }
    std::string write(const std::string& name, const std::string& text) const {
        std::ofstream(dir / name) << text;
        return (dir / name).string();
    }
};

const char* kGood = R"([scene]
objects = "scene.obj"
materials = "scene.matlib"
[spectral]
bands_nm = [650, 860]
[sun]
zenith_deg = 20.0
[sensor]
type = "brf"
view_zenith_deg = [0, 30]
view_azimuth_deg = [0, 180]
[sampling]
rays_per_view = 1000
)";

/// The message of the JobError/Error thrown by loading `text` (with overrides).
std::string error_of(const TempDir& t, const std::string& text, const std::vector<std::string>& sets = {}) {
    const std::string path = t.write("job.toml", text);
    try {
        io::load_job(path, sets);
    } catch (const Error& e) {
        return e.what();
    }
    return "";
}

std::string replace(std::string s, const std::string& a, const std::string& b) {
    const auto p = s.find(a);
    REQUIRE(p != std::string::npos);
    return s.replace(p, a.size(), b);
}

}  // namespace

TEST_CASE("job: a good file loads with defaults filled in and paths resolved", "[job]") {
    TempDir t;
    const io::JobSpec j = io::load_job(t.write("job.toml", kGood));
    CHECK(fs::path(j.scene.objects) == (t.dir / "scene.obj").lexically_normal());
    CHECK(j.scene.materials.size() == 1);
    CHECK(j.spectral.bands_nm == std::vector<double>{650, 860});
    CHECK(j.sun.zenith_deg == 20.0);
    CHECK(j.sun.azimuth_deg == 0.0);
    CHECK(j.sun.irradiance.value == 1.0);
    CHECK(j.sampling.rays_per_view == 1000);
    CHECK(j.sampling.max_order == 0);
    CHECK(j.sampling.branching == 1);
    CHECK(!j.scene.periodic);
    const std::string js = io::job_to_json(j);
    CHECK(js.find("\"zenith_deg\":20.0") != std::string::npos);
}

TEST_CASE("job: --set overrides any field, bare words are strings", "[job]") {
    TempDir t;
    const io::JobSpec j = io::load_job(t.write("job.toml", kGood),
                                       {"sun.zenith_deg=45", "sampling.rays_per_view=5", "sensor.type=albedo",
                                        "scene.periodic=true", "spectral.bands_nm=[550]"});
    CHECK(j.sun.zenith_deg == 45.0);
    CHECK(j.sampling.rays_per_view == 5);
    CHECK(j.sensor.type == "albedo");
    CHECK(j.scene.periodic);
    CHECK(j.spectral.bands_nm == std::vector<double>{550});
}

TEST_CASE("job: unknown keys and tables, with did-you-mean", "[job]") {
    TempDir t;
    CHECK(error_of(t, replace(kGood, "zenith_deg = 20.0", "zenith_dg = 20.0")) ==
          (t.dir / "job.toml").string() + ":7: unknown key 'sun.zenith_dg' (did you mean 'zenith_deg'?)");
    CHECK(error_of(t, std::string(kGood) + "[smapling]\nseed = 3\n").find(":14: unknown table 'smapling' (did you mean 'sampling'?)") !=
          std::string::npos);
    CHECK(error_of(t, kGood, {"sun.zenit_deg=3"}) == "--set sun.zenit_deg=3: unknown key 'sun.zenit_deg' (did you mean 'zenith_deg'?)");
}

TEST_CASE("job: wrong types", "[job]") {
    TempDir t;
    CHECK(error_of(t, replace(kGood, "zenith_deg = 20.0", "zenith_deg = \"high\"")).find("job.toml:7: sun.zenith_deg must be a number") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "rays_per_view = 1000", "rays_per_view = 10.5")).find(":13: sampling.rays_per_view must be an integer") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "bands_nm = [650, 860]", "bands_nm = [650, \"nir\"]")).find(":5: spectral.bands_nm must hold numbers only") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "[spectral]", "periodic = 1\n[spectral]")).find("scene.periodic must be true or false") != std::string::npos);
}

TEST_CASE("job: out-of-range values", "[job]") {
    TempDir t;
    CHECK(error_of(t, replace(kGood, "zenith_deg = 20.0", "zenith_deg = 90.0")).find(":7: sun.zenith_deg must be in [0, 90)") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "rays_per_view = 1000", "rays_per_view = -5")).find(":13: sampling.rays_per_view must be >= 1") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "bands_nm = [650, 860]", "bands_nm = []")).find(":5: spectral.bands_nm is empty") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "view_zenith_deg = [0, 30]", "view_zenith_deg = [0, 95]")).find(":10: sensor.view_zenith_deg") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "type = \"brf\"", "type = \"bfr\"")).find(":9: sensor.type must be brf, perspective or albedo (got 'bfr') (did you mean 'brf'?)") != std::string::npos);
    CHECK(error_of(t, kGood, {"sampling.branching=4"}).find("branching > 1 needs a finite sampling.max_order") != std::string::npos);
    CHECK(!error_of(t, kGood, {"sun.half_angle_deg=45"}).empty());
}

TEST_CASE("job: missing files and bad TOML syntax", "[job]") {
    TempDir t;
    CHECK(error_of(t, replace(kGood, "scene.obj", "nothere.obj")).find(":2: scene.objects: file not found") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "scene.matlib", "nothere.matlib")).find(":3: scene.materials: file not found") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "zenith_deg = 20.0", "zenith_deg = 20.0\nirradiance = \"sun.dat\"")).find(":8: sun.irradiance: file not found") != std::string::npos);
    CHECK(error_of(t, replace(kGood, "[sun]", "[sun")).find("job.toml:6:") != std::string::npos);
    CHECK(std::string(error_of(t, "")).find("[scene] objects is required") != std::string::npos);
    try {
        io::load_job((t.dir / "absent.toml").string());
        FAIL("no error");
    } catch (const IoError& e) {
        CHECK(std::string(e.what()).find("absent.toml: cannot open job file") != std::string::npos);
    }
}
