// run_job refuses bad input before tracing, with file:line messages (docs/job.md).
#include <sys/resource.h>
#include <unistd.h>

#include <csignal>

#include <filesystem>
#include <fstream>

#include "ararat/core/error.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "catch.hpp"
#include "statistical/render_util.hpp"

using namespace ararat;
namespace fs = std::filesystem;

using ararat::test::InDir;  // --set paths are relative to the current folder

namespace {
struct Dir {
    fs::path d;
    Dir() {
        static int k = 0;
        d = fs::temp_directory_path() / ("ararat_rerr_" + std::to_string(::getpid()) + "_" + std::to_string(k++));
        fs::create_directories(d);
    }
    ~Dir() {
        std::error_code ec;
        fs::remove_all(d, ec);
    }
    std::string put(const std::string& n, const std::string& t) const {
        std::ofstream(d / n) << t;
        return (d / n).string();
    }
    std::string error(const std::vector<std::string>& sets = {}) const {
        const InDir here(d);
        try {
            io::run_job(io::load_job((d / "job.toml").string(), sets));
        } catch (const Error& e) {
            return e.what();
        }
        return "";
    }
};
std::string read_file(const std::string& path) {
    std::ifstream in(path);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}
const char* kJob = "[scene]\nobjects = \"s.obj\"\nmaterials = \"m.matlib\"\n[spectral]\nbands_nm = [650]\n"
                   "[sensor]\ntarget = [-1, -1, 1, 1]\n[sampling]\nrays_per_view = 10\n";
/// A plane scene in t and one good run of kJob into t/r.json; returns that JSON.
std::string good_json(const Dir& t) {
    t.put("job.toml", kJob);
    t.put("m.matlib", "srm soil 0.3\n");
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    {
        const InDir here(t.d);
        io::run_job(io::load_job((t.d / "job.toml").string(), {"output.json=\"r.json\""}));
    }
    return read_file((t.d / "r.json").string());
}
/// Temporary files the JSON writer left in t.
int temp_files(const Dir& t) {
    int files = 0;
    for (const auto& f : fs::directory_iterator(t.d)) files += f.path().filename().string().rfind(".r.json", 0) == 0;
    return files;
}
}  // namespace

TEST_CASE("run_job: a material the scene uses but no library defines", "[render]") {
    Dir t;
    t.put("job.toml", kJob);
    t.put("m.matlib", "srm soil 0.3\n");
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl sand\nplane -2 -1\n");
    const std::string e = t.error();
    CHECK(e.find("s.obj:3:") != std::string::npos);
    CHECK(e.find("sand") != std::string::npos);
}

TEST_CASE("run_job: reflectance outside [0,1] in a used material", "[render]") {
    Dir t;
    t.put("job.toml", kJob);
    t.put("m.matlib", "srm soil 1.3\n");
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    const std::string e = t.error();
    CHECK(e.find("m.matlib:1:") != std::string::npos);
}

TEST_CASE("run_job: no light, bad sky map, image for a non-imaging sensor", "[render]") {
    Dir t;
    t.put("job.toml", kJob);
    t.put("m.matlib", "srm soil 0.3\n");
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    CHECK(t.error({"sun.irradiance=0"}).find("no light") != std::string::npos);
    t.put("sky.exr", "this is not an image");
    CHECK(t.error({"sky.radiance=\"sky.exr\""}).find("sky.exr") != std::string::npos);
    CHECK(t.error({"output.image=\"x.exr\"", "sensor.type=albedo"}).find("albedo sensor makes no image") != std::string::npos);
    t.put("sun.dat", "500 1.0\n400 2.0\n");
    CHECK(t.error({"sun.irradiance=\"sun.dat\""}).find("sun.dat:2: wavelengths must increase") != std::string::npos);
}

TEST_CASE("run_job: a good result JSON is never replaced by a run whose JSON write fails", "[render]") {
    // The second run gets as far as writing its (different) JSON, and the write fails half-way:
    // RLIMIT_FSIZE caps every file below the new JSON's size (root is bound by it too). Written
    // in place, the good file would now be truncated; written to a temporary and renamed, it is
    // untouched and the temporary is gone.
    Dir t;
    const std::string out = (t.d / "r.json").string();
    const std::string good = good_json(t);
    REQUIRE(good.size() > 200);
    const std::vector<std::string> more{"output.json=\"r.json\"", "sensor.view_zenith_deg=[0, 10, 20, 30, 40]"};
    rlimit old{};
    REQUIRE(getrlimit(RLIMIT_FSIZE, &old) == 0);
    rlimit cap = old;
    cap.rlim_cur = rlim_t(good.size() / 2);
    const auto old_handler = std::signal(SIGXFSZ, SIG_IGN);  // EFBIG instead of the signal
    REQUIRE(setrlimit(RLIMIT_FSIZE, &cap) == 0);
    const std::string e = t.error(more);
    setrlimit(RLIMIT_FSIZE, &old);
    std::signal(SIGXFSZ, old_handler);
    INFO(e);
    CHECK(e.find("r.json") != std::string::npos);
    CHECK(read_file(out) == good);
    CHECK(temp_files(t) == 0);
    // and without the cap the same job replaces it
    CHECK(t.error(more).empty());
    const std::string replaced = read_file(out);
    CHECK(replaced != good);
    CHECK(replaced.size() > good.size());
}

TEST_CASE("run_job: a good result JSON is never replaced by a failed run", "[render]") {
    Dir t;
    const std::string good = good_json(t);
    REQUIRE(good.find("\"brf\"") != std::string::npos);
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -9\n");  // index out of range
    CHECK(!t.error({"output.json=\"r.json\""}).empty());
    CHECK(read_file((t.d / "r.json").string()) == good);
    CHECK(temp_files(t) == 0);  // no temporary files left behind
}

TEST_CASE("run_job: bad reflectance models and material maps are refused before tracing", "[render]") {
    Dir t;
    t.put("job.toml", kJob);
    t.put("s.obj", "v 0 0 1\nv 0 0 0\nusemtl soil\nplane -2 -1\n");
    // RPV parameters that create energy (albedo 1.59 at normal incidence): refused, not clamped
    t.put("m.matlib", "# rpv\nrpv soil rho0=0.9 k=0.3 theta=-0.3\n");
    std::string e = t.error();
    CHECK(e.find("m.matlib:2:") != std::string::npos);
    CHECK(e.find("'soil'") != std::string::npos);
    CHECK(e.find("albedo") != std::string::npos);
    // VPD: missing keys, conflicting leaf-angle keys, energy at omega = 1
    t.put("m.matlib", "vpd soil omega=0.5 lad=1\n");
    CHECK(t.error().find("'radius'") != std::string::npos);
    t.put("m.matlib", "vpd soil omega=0.5 lad=1 radius=0.1 chi=0 kappa1=0.5 kappa2=0\n");
    CHECK(t.error().find("chi or kappa1/kappa2") != std::string::npos);
    t.put("m.matlib", "vpd soil omega=1 lad=1 radius=0.1\n");
    e = t.error();
    CHECK(e.find("m.matlib:1:") != std::string::npos);
    CHECK(e.find("albedo") != std::string::npos);
    // a material map whose image cannot be read, and one with a DN no line names
    t.put("m.matlib", "srm leaf 0.4\nmatmap soil map.matmap\n");
    t.put("map.matmap", "material_map: map.tif\nattributes:\n0 leaf\n255 TRANSPARENT\n");
    t.put("map.tif", "not an image");
    e = t.error();
    CHECK(e.find("map.tif") != std::string::npos);
    t.put("map.pgm", std::string("P5\n2 1\n255\n") + char(0) + char(7));
    t.put("map.matmap", "material_map: map.pgm\nattributes:\n0 leaf\n255 TRANSPARENT\n");
    e = t.error();
    CHECK(e.find("map.pgm") != std::string::npos);
    CHECK(e.find("DN 7") != std::string::npos);
    // a mix may not hold a cut-out
    t.put("m.matlib", "srm leaf 0.4\nmix soil leaf 0.5 TRANSPARENT 0.5\n");
    CHECK(t.error().find("cannot hold") != std::string::npos);
}
