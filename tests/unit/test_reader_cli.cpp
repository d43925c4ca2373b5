// `ararat info`: exit status and the one-line message on a bad file; JSON on a good one.
#include <sys/wait.h>

#include <algorithm>
#include <cstdlib>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "catch.hpp"
#include "test_reader_util.hpp"

using reader_test::TempDir;

namespace {
const std::string kArarat = std::string(ARARAT_BINARY_DIR) + "/bin/ararat";

/// Runs `ararat ARGS` with stdout and stderr captured; returns the exit status.
int run(const std::string& args, const TempDir& dir, std::string& out, std::string& err) {
    const std::string o = dir / "stdout.txt", e = dir / "stderr.txt";
    const int rc =
        std::system(("'" + kArarat + "' " + args + " >'" + o + "' 2>'" + e + "'").c_str());
    auto slurp = [](const std::string& p) {
        std::ifstream in(p);
        std::ostringstream s;
        s << in.rdbuf();
        return s.str();
    };
    out = slurp(o);
    err = slurp(e);
    return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST_CASE("ararat info: a bad file gives status 1 and one line 'ararat: file:line: message'",
          "[reader][cli]") {
    TempDir dir;
    const std::string bad = dir.write("bad.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    std::string out, err;
    REQUIRE(run("info '" + bad + "'", dir, out, err) == 1);
    CHECK(err == "ararat: " + bad + ":4: face: vertex index 7 out of range (3 vertices so far)\n");
    CHECK(out.empty());
    // a missing file: also status 1, one line
    REQUIRE(run("info '" + (dir / "missing.obj") + "'", dir, out, err) == 1);
    CHECK(err.rfind("ararat: " + (dir / "missing.obj") + ": ", 0) == 0);
    CHECK(std::count(err.begin(), err.end(), '\n') == 1);
    // usage error: status 2
    CHECK(run("info", dir, out, err) == 2);
}

TEST_CASE("ararat info --json --materials: counts and areas", "[reader][cli]") {
    TempDir dir;
    const std::string lib = dir.write("m.matlib", "srm leaf 0.4\n");
    const std::string obj =
        dir.write("s.obj",
                  "v 0 0 0\nv 2 0 0\nv 0 2 0\n!{\n#define\ng p\nusemtl leaf\nf 1 2 3\n!}\n"
                  "clone 0 0 0 p\nclone 5 0 0 Rz 45 p\nclone 0 5 0 p\n");
    std::string out, err;
    REQUIRE(run("info --json --materials '" + lib + "' '" + obj + "'", dir, out, err) == 0);
    const auto j = nlohmann::json::parse(out);
    CHECK(j["stored"]["triangles"] == 1);
    CHECK(j["rendered"]["triangles"] == 3);
    CHECK(j["clones"] == 3);
    REQUIRE(j["materials"].size() == 1);
    CHECK(j["materials"][0]["name"] == "leaf");
    CHECK(j["materials"][0]["area"].get<double>() == Approx(3 * 2.0));
    CHECK(j["bounds"]["max"][1].get<double>() == Approx(7.0));
}
