// Job files: defaults, overrides and every class of bad input (docs/job.md), each giving
// "file:line: message" before any tracing.
#include <cmath>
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

TEST_CASE("job: integral floats are integers (1e5), others are not", "[job]") {
    TempDir t;
    CHECK(io::load_job(t.write("job.toml", kGood), {"sampling.rays_per_view=1e5"}).sampling.rays_per_view == 100000);
    CHECK(error_of(t, kGood, {"sampling.rays_per_view=1.5e0"}).find("must be an integer") != std::string::npos);
    CHECK(error_of(t, kGood, {"sampling.rays_per_view=1e20"}).find("must be an integer") != std::string::npos);
    CHECK(error_of(t, kGood, {"sampling.rays_per_view=8e9"}).find("at most 2^32") != std::string::npos);
}

TEST_CASE("job: keys the chosen sensor does not use are warned about, with their line", "[job]") {
    TempDir t;
    const io::JobSpec j = io::load_job(t.write("job.toml", replace(kGood, "type = \"brf\"",
                                                                      "type = \"brf\"\nposition = [0, 0, 10]")),
                                       {"scene.tile=[0, 0, 1, 1]"});
    REQUIRE(j.warnings.size() == 2);
    CHECK(j.warnings[0].find("job.toml:10: sensor.position is not used by a brf sensor") != std::string::npos);
    CHECK(j.warnings[1].find("scene.tile without scene.periodic = true: the scene is not repeated") !=
          std::string::npos);
    const io::JobSpec p = io::load_job(t.write("job.toml", kGood), {"sensor.type=perspective"});
    bool rays = false, views = false;
    for (const auto& w : p.warnings) {
        rays |= w.find("sampling.rays_per_view is not used by a perspective sensor") != std::string::npos;
        views |= w.find("sensor.view_zenith_deg is not used by a perspective sensor") != std::string::npos;
    }
    CHECK(rays);
    CHECK(views);
    CHECK(io::load_job(t.write("job.toml", kGood)).warnings.empty());
}

TEST_CASE("job: paths given with --set are read from the current folder, like -o", "[job]") {
    TempDir t;
    const fs::path old = fs::current_path();
    fs::create_directories(t.dir / "elsewhere");
    fs::current_path(t.dir / "elsewhere");
    const std::string job = t.write("job.toml", kGood);
    const io::JobSpec j = io::load_job(job, {"output.json=\"r.json\""});
    fs::current_path(old);
    CHECK(fs::path(j.output.json) == (t.dir / "elsewhere" / "r.json").lexically_normal());
    // written in the job file, the same name is read from the job file's folder
    const io::JobSpec k = io::load_job(t.write("job.toml", std::string(kGood) + "[output]\njson = \"r.json\"\n"));
    CHECK(fs::path(k.output.json) == (t.dir / "r.json").lexically_normal());
}

TEST_CASE("job: a folder or a scene file given as the job says what it is", "[job]") {
    TempDir t;
    try {
        io::load_job(t.dir.string());
        FAIL("no error");
    } catch (const IoError& e) {
        CHECK(std::string(e.what()).find("is a folder, not a job file") != std::string::npos);
    }
    const std::string obj = t.write("scene2.obj", "v 0 0 1\nv 0 0 0\nplane -2 -1\n");
    try {
        io::load_job(obj);
        FAIL("no error");
    } catch (const JobError& e) {
        CHECK(std::string(e.what()).find("this looks like a scene file") != std::string::npos);
    }
}

TEST_CASE("job: validate_job applies the loader's range checks to jobs built in code", "[job]") {
    TempDir t;
    io::JobSpec j = io::load_job(t.write("job.toml", kGood));
    auto fails = [&](auto edit, const std::string& text) {
        io::JobSpec k = j;
        edit(k);
        try {
            io::validate_job(k);
        } catch (const JobError& e) {
            return std::string(e.what()).find(text) != std::string::npos;
        }
        return false;
    };
    CHECK(fails([](io::JobSpec& k) { k.sampling.rays_per_view = (std::int64_t(1) << 32) + 1; }, "rays_per_view"));
    CHECK(fails([](io::JobSpec& k) { k.sampling.max_order = 20000; }, "max_order"));
    CHECK(fails([](io::JobSpec& k) { k.sampling.target_rel_error = 2; }, "target_rel_error"));
    CHECK(fails([](io::JobSpec& k) { k.scene.tile = std::array<double, 4>{1, 1, 0, 2}; }, "scene.tile"));
    CHECK(fails([](io::JobSpec& k) { k.sensor.target = std::array<double, 4>{0, 0, 0, 0}; }, "sensor.target"));
    CHECK(fails([](io::JobSpec& k) { k.output.image = "x.png"; }, "output.image"));
    CHECK(fails([](io::JobSpec& k) { k.sun.half_angle_deg = 45; }, "half_angle"));
    CHECK(fails([](io::JobSpec& k) { k.sun.azimuth_deg = std::nan(""); }, "azimuth"));
    io::validate_job(j);  // the good job passes
}

TEST_CASE("fuzz regressions: fuzz_job inputs load or throw ararat::Error, and what loads validates", "[job][fuzz]") {
    // the set-up of tests/fuzz/fuzz_job.cpp: an empty folder with the two files a job may name
    TempDir t;
    t.write("s.obj", "v 0 0 1\nv 0 0 0\nplane -2 -1\n");
    t.write("m.matlib", "srm soil 0.3\n");
    const fs::path old = fs::current_path();
    fs::current_path(t.dir);
    int files = 0;
    for (const char* kind : {"regressions", "corpus"}) {
        const fs::path dir = fs::path(ARARAT_SOURCE_DIR) / "tests/fuzz" / kind / "fuzz_job";
        if (!fs::is_directory(dir)) continue;
        for (const auto& e : fs::directory_iterator(dir)) {
            if (!e.is_regular_file()) continue;
            ++files;
            std::ifstream in(e.path(), std::ios::binary);
            const std::string text{std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
            INFO(e.path().string());
            try {
                const io::JobSpec j = io::parse_job(text, "fuzz.toml");
                CHECK_NOTHROW(io::validate_job(j));
            } catch (const Error& err) {
                CHECK(std::string(err.what()).rfind("fuzz.toml", 0) == 0);
            }
        }
    }
    fs::current_path(old);
    CHECK(files >= 4);
}

TEST_CASE("job: set_job_field reads one key with the loader's checks and messages", "[job]") {
    TempDir t;
    const io::JobSpec good = io::load_job(t.write("job.toml", kGood));
    // the message of set_job_field(key, value) on a copy of the good job ("" if it succeeds)
    auto message = [&](const std::string& key, const std::string& value, const std::string& base = {}) {
        io::JobSpec k = good;
        try {
            io::set_job_field(k, key, value, base);
        } catch (const JobError& e) {
            CHECK(e.file().empty());  // no file or line: the key is the location
            CHECK(e.line() == 0);
            CHECK(std::string(e.what()) == e.message());
            return e.message();
        }
        return std::string();
    };
    io::JobSpec j = good;
    io::set_job_field(j, "sun.zenith_deg", "45");
    CHECK(j.sun.zenith_deg == 45.0);
    CHECK(j.sun.azimuth_deg == good.sun.azimuth_deg);
    io::set_job_field(j, "sky.radiance", "0.25");
    CHECK(j.sky.radiance.value == 0.25);
    CHECK(j.sky.radiance.file.empty());
    io::set_job_field(j, "sampling.rays_per_view", "1e4");  // integral floats, as in a file
    CHECK(j.sampling.rays_per_view == 10000);
    io::set_job_field(j, "sensor", "{type = \"albedo\", reference_z = 0.5}");  // a whole table
    CHECK(j.sensor.type == "albedo");
    CHECK(j.sensor.reference_z == 0.5);
    CHECK(j.sensor.view_zenith_deg == good.sensor.view_zenith_deg);  // keys not given stay
    io::set_job_field(j, "scene.materials", "\"scene.matlib\"", t.dir.string());
    REQUIRE(j.scene.materials.size() == 1);
    CHECK(fs::path(j.scene.materials[0]) == t.dir / "scene.matlib");
    // the loader's own messages, naming the key
    CHECK(message("sun.zenith_deg", "95") == "sun.zenith_deg must be in [0, 90) degrees (got 95.000000)");
    CHECK(message("sun.zenith_deg", "\"high\"") == "sun.zenith_deg must be a number");
    CHECK(message("sun.zenit_deg", "3") == "unknown key 'sun.zenit_deg' (did you mean 'zenith_deg'?)");
    CHECK(message("sunn.zenith_deg", "3") == "unknown table 'sunn' (did you mean 'sun'?)");
    CHECK(message("sun", "3") == "'sun' must be a table ([sun])");
    CHECK(message("sampling.rays_per_view", "1.5") == "sampling.rays_per_view must be an integer");
    CHECK(message("sensor.type", "\"brdf\"").rfind("sensor.type must be brf, perspective or albedo (got 'brdf')", 0) == 0);
    CHECK(message("scene.objects", "\"nothere.obj\"", t.dir.string()) ==
          "scene.objects: file not found: " + (t.dir / "nothere.obj").string());
    CHECK(message("sun.zenith_deg", "[1, 2") .rfind("sun.zenith_deg: ", 0) == 0);  // not TOML
    // a relative path without base_dir is read from the current folder and made absolute
    const fs::path old = fs::current_path();
    fs::current_path(t.dir);
    io::JobSpec c = good;
    io::set_job_field(c, "scene.objects", "\"scene.obj\"");
    fs::current_path(old);
    CHECK(fs::path(c.scene.objects).is_absolute());
    CHECK(fs::path(c.scene.objects) == t.dir / "scene.obj");
    // checks between fields are validate_job's: branching > 1 is accepted alone
    io::JobSpec b = good;
    io::set_job_field(b, "sampling.branching", "4");
    CHECK(b.sampling.branching == 4);
    CHECK_THROWS_AS(io::validate_job(b), JobError);
    // a failed set leaves the job as it was
    io::JobSpec u = good;
    CHECK_THROWS_AS(io::set_job_field(u, "sensor", "{fov_deg = 60, pixels = [0, 1]}"), JobError);
    CHECK(io::job_fields_json(u) == io::job_fields_json(good));
}

TEST_CASE("job: reset_job_field and job_fields_json cover every key of the job file", "[job]") {
    TempDir t;
    io::JobSpec j = io::load_job(t.write("job.toml", kGood));
    const std::string fields = io::job_fields_json(j);
    // every table and a few keys, in the order of docs/job.md; unset optional keys are null
    CHECK(fields.find("{\"scene\":{\"objects\":") == 0);
    for (const char* k : {"\"tile\":null", "\"target\":null", "\"reference_z\":null", "\"rsr\":\"\"",
                          "\"irradiance\":1.0", "\"radiance\":0.0", "\"samples_per_pixel\":16",
                          "\"orders_tallied\":0", "\"output\":{\"json\":\"\",\"image\":\"\"}"})
        CHECK(fields.find(k) != std::string::npos);
    CHECK(fields.find("\"sun\":{\"zenith_deg\":20.0,\"azimuth_deg\":0.0") != std::string::npos);
    io::reset_job_field(j, "sun.zenith_deg");
    CHECK(j.sun.zenith_deg == 30.0);
    io::reset_job_field(j, "sensor");
    CHECK(j.sensor.view_zenith_deg == std::vector<double>{0.0});
    CHECK(j.scene.objects == io::load_job(t.write("job.toml", kGood)).scene.objects);
    try {
        io::reset_job_field(j, "sampling.rays_per_veiw");
        FAIL("no error");
    } catch (const JobError& e) {
        CHECK(std::string(e.what()) == "unknown key 'sampling.rays_per_veiw' (did you mean 'rays_per_view'?)");
    }
}
