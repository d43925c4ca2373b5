// Regression scenes (OpenMC style): every folder tests/regression/<case>/ with an expected.json
// holds a scene and counts, bounds and areas derived by hand (see each file's "derivation").
// This harness reads the scene, computes its statistics and compares. With
// ARARAT_REGRESSION_UPDATE=1 it also writes <case>/actual.json for inspection -- it never
// overwrites expected.json, whose values must stay independent of the program.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "catch.hpp"

namespace fs = std::filesystem;
using namespace ararat::io;
using nlohmann::json;

namespace {

json counts(const PrimitiveCounts& c) {
    json j;
    for (std::size_t k = 0; k < count_kinds().size(); ++k) j[count_kinds()[k].key] = c.n[k];
    return j;
}

json actual(const SceneDescription& d, const SceneStats& s) {
    json j;
    j["stored"] = counts(s.stored);
    j["rendered"] = counts(s.rendered);
    j["groups"] = s.groups;
    j["definition_groups"] = s.definition_groups;
    j["clones"] = s.clones;
    j["instanced_clones"] = s.instanced_clones;
    j["vertices"] = s.vertices;
    j["bounds"] = {{"min", {s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z}},
                   {"max", {s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z}}};
    j["unbounded"] = s.unbounded;
    for (const auto& m : s.materials)
        j["materials"][m.name] = {{"primitives", m.primitives}, {"area", m.area}};
    j["total_area"] = s.total_area;
    j["warnings"] = d.warnings;
    return j;
}

void compare(const json& want, const json& got, double tol) {
    for (const char* key : {"stored", "rendered"})
        for (const auto& [k, v] : want[key].items()) {
            INFO(key << "." << k);
            CHECK(got[key][k] == v);
        }
    for (const char* key :
         {"groups", "definition_groups", "clones", "instanced_clones", "vertices", "unbounded"})
        if (want.contains(key)) {
            INFO(key);
            CHECK(got[key] == want[key]);
        }
    for (const char* end : {"min", "max"})
        for (int i = 0; i < 3; ++i) {
            INFO("bounds." << end << "[" << i << "]");
            CHECK(got["bounds"][end][i].get<double>() ==
                  Approx(want["bounds"][end][i].get<double>()).margin(tol));
        }
    REQUIRE(got.contains("materials"));
    CHECK(got["materials"].size() == want["materials"].size());
    for (const auto& [name, m] : want["materials"].items()) {
        INFO("material " << name);
        REQUIRE(got["materials"].contains(name));
        CHECK(got["materials"][name]["primitives"] == m["primitives"]);
        CHECK(got["materials"][name]["area"].get<double>() ==
              Approx(m["area"].get<double>()).epsilon(tol).margin(tol));
    }
    CHECK(got["total_area"].get<double>() == Approx(want["total_area"].get<double>()).epsilon(tol));
    if (want.contains("min_warnings"))
        CHECK(got["warnings"].size() >= want["min_warnings"].get<std::size_t>());
}

}  // namespace

TEST_CASE("regression scenes: counts, bounds and areas", "[regression][reader]") {
    const fs::path root = fs::path(ARARAT_SOURCE_DIR) / "tests/regression";
    int cases = 0;
    for (const auto& entry : fs::directory_iterator(root)) {
        const fs::path expected_file = entry.path() / "expected.json";
        if (!entry.is_directory() || !fs::exists(expected_file)) continue;
        ++cases;
        DYNAMIC_SECTION(entry.path().filename().string()) {
            std::ifstream in(expected_file);
            const json want = json::parse(in);
            ReadOptions o;
            for (const auto& lib : want.value("material_libraries", json::array()))
                o.material_libraries.push_back((entry.path() / lib.get<std::string>()).string());
            const SceneDescription d =
                read_scene((entry.path() / want["scene"].get<std::string>()).string(), o);
            const SceneStats s = compute_scene_stats(d);
            const json got = actual(d, s);
            if (const char* u = std::getenv("ARARAT_REGRESSION_UPDATE"); u && std::string(u) == "1")
                std::ofstream(entry.path() / "actual.json") << got.dump(2) << "\n";
            compare(want, got, want.value("tolerance", 1e-9));
        }
    }
    CHECK(cases >= 3);
}
