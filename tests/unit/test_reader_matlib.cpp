// Material library reader (docs/scene-format.md): every keyword, file resolution, the real spectra.
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include "ararat/io/scene_reader.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::TempDir;

namespace {
// copies of the shared real-world files, kept in the repository (data/legacy/README.md)
const std::string kShared = std::string(ARARAT_SOURCE_DIR) + "/data/legacy";
const MaterialDesc& mat(const SceneDescription& d, const char* name) {
    const std::uint32_t k = find_material(d, name);
    REQUIRE(k != kNone);
    return d.materials[k];
}
std::string slurp(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}
}  // namespace

TEST_CASE("matlib: srm constant, spectrum file with and without transmittance, P_T", "[matlib]") {
    TempDir dir;
    dir.write("spec/two.dat", "# wavelength refl\n400 0.1\n\n500 0.3 # inline comment\n");
    dir.write("spec/three.dat", "400 0.1 0.05\r\n600 0.2 0.15\r\n");
    const std::string lib = dir.write("m.matlib",
                                      "# comment line\n"
                                      "srm grey 0.5\n"
                                      "srm two spec/two.dat\n"
                                      "srm three spec/three.dat 0.25   # with P_T\n");
    SceneDescription d;
    read_material_library(lib, d);
    CHECK(d.materials[0].name == "WHITE");  // built-ins added
    const auto& g = mat(d, "grey");
    CHECK(g.kind == MaterialDesc::Kind::srm);
    CHECK(g.reflectance.x.size() == 1);
    CHECK(g.reflectance(123.0) == 0.5);
    CHECK(g.transmittance.x.empty());
    CHECK(g.p_transmit == -1.0);
    CHECK(g.loc.line == 2);
    const auto& two = mat(d, "two");
    CHECK(two.reflectance.x == std::vector<double>{400, 500});
    CHECK(two.reflectance(450.0) == Approx(0.2));  // linear interpolation
    CHECK(two.transmittance.x.empty());
    const auto& three = mat(d, "three");
    CHECK(three.transmittance.y == std::vector<double>{0.05, 0.15});
    CHECK(three.transmittance(500.0) == Approx(0.1));
    CHECK(three.p_transmit == 0.25);
}

TEST_CASE("matlib: the real spectra of the librat repository", "[matlib]") {
    TempDir dir;
    const std::string lib = dir.write("real.matlib", "srm leaf " + kShared +
                                                         "/spectra/leaf.dat\n"
                                                         "srm soil " +
                                                         kShared +
                                                         "/spectra/price_soil.dat\n"
                                                         "srm bark " +
                                                         kShared + "/spectra/LOPEX_bark.dat\n");
    SceneDescription d;
    read_material_library(lib, d);
    const auto& leaf = mat(d, "leaf");
    REQUIRE(leaf.reflectance.x.size() == 206);  // README: 450-2500 nm, 206 rows
    CHECK(leaf.reflectance.x.front() == 450.0);
    CHECK(leaf.reflectance.x.back() == 2500.0);
    CHECK(leaf.reflectance.y.front() == 0.049485);
    CHECK(leaf.transmittance.y.front() == 0.004036);
    CHECK(leaf.transmittance.y.back() == 0.105438);
    // halfway between the 450 and 460 nm rows
    CHECK(leaf.reflectance(455.0) == Approx((0.049485 + 0.049229) / 2));
    CHECK(mat(d, "soil").reflectance.x.size() == 421);
    CHECK(mat(d, "bark").reflectance.x.size() == 421);
    CHECK(mat(d, "bark").transmittance.x.empty());
}

TEST_CASE("matlib: transparent, mix, rpv (both forms), vpd, bump", "[matlib]") {
    TempDir dir;
    dir.write("rho.dat", "500 0.1\n600 0.2\n");
    dir.write("bumps.tif", "not read here");
    const std::string lib =
        dir.write("m.matlib",
                  "transparent hole\n"
                  "srm a 0.2\nsrm b 0.6\nsrm c 0.4\n"
                  "mix m3 a 0.5 b 0.25 c 0.25\n"
                  "srm p_rho0 0.1\nsrm p_k 0.8\nsrm p_theta -0.2\nsrm p_rhoc 0.3\n"
                  "rpv legacy p_rho0 0.5 p_k 1 p_theta 2 p_rhoc 1\n"
                  "rpv modern rho0=rho.dat k=0.7 theta=-0.1\n"
                  "rpv modern2 theta=-0.1 rhoc=0.05 k=1.2 rho0=0.02\n"
                  "vpd canopy omega=0.9 theta=-0.1 lad=1.5 radius=0.05 chi=0.3\n"
                  "bump rough bumps.tif u\n"
                  "bump rough2 bumps.tif\n"
                  "srmmap land bumps.tif nm=650,860.5\n"
                  "srmmap named bumps.tif\n");
    SceneDescription d;
    read_material_library(lib, d);
    CHECK(mat(d, "hole").kind == MaterialDesc::Kind::transparent);
    const auto& m3 = mat(d, "m3");
    CHECK(m3.kind == MaterialDesc::Kind::mix);
    REQUIRE(m3.components.size() == 3);
    CHECK(d.materials[m3.components[1]].name == "b");
    CHECK(m3.weights == std::vector<double>{0.5, 0.25, 0.25});
    const auto& legacy = mat(d, "legacy");
    CHECK(legacy.kind == MaterialDesc::Kind::rpv);
    CHECK(legacy.rpv_rho0(550) == Approx(0.05));  // reflectance column times the weight
    CHECK(legacy.rpv_k(550) == Approx(0.8));
    CHECK(legacy.rpv_theta(550) == Approx(-0.4));
    CHECK(legacy.rpv_rhoc(550) == Approx(0.3));
    const auto& modern = mat(d, "modern");
    CHECK(modern.rpv_rho0.x == std::vector<double>{500, 600});
    CHECK(modern.rpv_rho0(550) == Approx(0.15));
    CHECK(modern.rpv_k(550) == 0.7);
    CHECK(modern.rpv_theta(550) == -0.1);
    CHECK(modern.rpv_rhoc(550) == Approx(0.15));  // rho_c defaults to rho_0
    CHECK(mat(d, "modern2").rpv_rhoc(550) == 0.05);
    CHECK(mat(d, "modern2").rpv_k(550) == 1.2);
    const auto& v = mat(d, "canopy");
    CHECK(v.kind == MaterialDesc::Kind::vpd);
    REQUIRE(v.params.size() == 5);
    CHECK(v.params[0] == std::pair<std::string, std::string>{"omega", "0.9"});
    CHECK(v.params[4].first == "chi");
    const auto& b = mat(d, "rough");
    CHECK(b.kind == MaterialDesc::Kind::bump);
    CHECK(b.bump_mode == "u");
    CHECK(b.image == (dir.path / "bumps.tif").string());
    CHECK(mat(d, "rough2").bump_mode == "uv");
    const auto& r = mat(d, "land");
    CHECK(r.kind == MaterialDesc::Kind::reflectance_map);
    CHECK(r.image == (dir.path / "bumps.tif").string());
    CHECK(r.map_wavelengths == std::vector<double>{650, 860.5});
    CHECK(mat(d, "named").map_wavelengths.empty());  // from the channel names when read
    for (const auto& [line, msg] : std::vector<std::pair<std::string, std::string>>{
             {"srmmap x bumps.tif nm=860,650\n", "wavelengths must increase"},
             {"srmmap x bumps.tif nm=650,abc\n", "positive wavelengths"},
             {"srmmap x bumps.tif bands=650\n", "unknown srmmap parameter"},
             {"srmmap x\n", "reflectance image"}}) {
        const std::string bad = dir.write("bad.matlib", line);
        SceneDescription e;
        try {
            read_material_library(bad, e);
            FAIL("expected an error for " << line);
        } catch (const ararat::Error& err) {
            INFO(err.what());
            CHECK(std::string(err.what()).find("bad.matlib:1") != std::string::npos);
            CHECK(std::string(err.what()).find(msg) != std::string::npos);
        }
    }
}

TEST_CASE("matlib: matmap reads the .matmap file (the real leaf.matmap)", "[matlib]") {
    // The librat layout: the .matmap names 'refl/BPS1_C.hips.1' relative to the library's
    // folder; the frame suffix '.1' is stripped when only BPS1_C.hips exists.
    TempDir dir;
    dir.write("refl/leaf.matmap", slurp(kShared + "/spectra/leaf.matmap"));
    dir.write("refl/BPS1_C.hips", slurp(kShared + "/hipl/BPS1_C.hips"));
    const std::string lib =
        dir.write("m.matlib", "srm leaf 0.4\nmatmap leafmap refl/leaf.matmap\n");
    SceneDescription d;
    read_material_library(lib, d);
    const auto& m = mat(d, "leafmap");
    CHECK(m.kind == MaterialDesc::Kind::matmap);
    CHECK(m.image == (dir.path / "refl/BPS1_C.hips").string());
    REQUIRE(m.dn_materials.size() == 2);
    CHECK(m.dn_materials[0] == std::pair<int, std::string>{0, "leaf"});
    CHECK(m.dn_materials[1] == std::pair<int, std::string>{255, "TRANSPARENT"});
    // the matmap's own folder is searched first
    dir.write("maps/own.matmap", "material_map: mask.hips\nattributes:\n3 leaf\n");
    dir.write("maps/mask.hips", "x");
    const std::string lib2 = dir.write("m2.matlib", "matmap own maps/own.matmap\n");
    read_material_library(lib2, d);
    CHECK(mat(d, "own").image == (dir.path / "maps/mask.hips").string());
    // surfaces using the map: its DN materials must exist (checked with the scene)
    dir.write("bad.matmap", "material_map: maps/mask.hips\nattributes:\n1 nosuch\n");
    const std::string lib3 = dir.write("m3.matlib", "matmap bad bad.matmap\n");
    const std::string obj =
        dir.write("s.obj", "mtllib m3.matlib\nv 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl bad\nf 1 2 3\n");
    reader_test::require_error([&] { read_scene(obj); },
                               lib3 + ":1: ", "undefined material 'nosuch'");
}

TEST_CASE("matlib: file names resolve from the library folder, then MATLIB", "[matlib]") {
    TempDir dir;
    dir.write("central/soil.dat", "400 0.2\n700 0.3\n");
    const std::string lib = dir.write("project/m.matlib", "srm soil soil.dat\n");
    SceneDescription d;
    reader_test::require_error([&] { read_material_library(lib, d); }, lib + ":1: ", "not found");
    SceneDescription e;
    read_material_library(lib, e, dir / "central");
    CHECK(mat(e, "soil").reflectance.x.size() == 2);
    // a relative library path itself falls back to MATLIB
    SceneDescription f;
    dir.write("central/lib.matlib", "srm x 0.1\n");
    read_material_library("lib.matlib", f, dir / "central");
    CHECK(mat(f, "x").reflectance(0) == 0.1);
}

TEST_CASE("matlib: redefinitions keep the first; Wavefront MTL for plain OBJ", "[matlib]") {
    SceneDescription d;
    parse_material_library_text("srm a 0.1\nsrm a 0.2\nsrm WHITE 0.5\n", "x.matlib", d);
    CHECK(mat(d, "a").reflectance(0) == 0.1);
    CHECK(mat(d, "WHITE").reflectance(0) == 1.0);
    CHECK(d.warnings.size() == 2);
    CHECK(d.warnings[0].rfind("x.matlib:2: ", 0) == 0);
    SceneDescription m;
    parse_material_library_text(
        "# Blender MTL\nnewmtl green\nNs 250\nKa 1 1 1\nKd 0.1 0.5 0.3\nillum 2\nnewmtl plain\n",
        "cube.mtl", m);
    CHECK(mat(m, "green").reflectance(0) == Approx(0.3));
    CHECK(mat(m, "plain").reflectance(0) == 1.0);
    REQUIRE(m.warnings.size() == 2);  // the ignored statements, and the colour made grey
    CHECK(m.warnings[1].find("cube.mtl:5: material 'green': Kd 0.1 0.5 0.3 is averaged to a grey reflectance 0.3") !=
          std::string::npos);
    SceneDescription n;
    reader_test::require_error([&] { parse_material_library_text("newmtl x\n", "x.matlib", n); },
                               "x.matlib:1: ", "MTL");
}

TEST_CASE("matlib: srm rho= tau= pt= form, and a warning for a legacy P_T on a material with no tau", "[matlib]") {
    TempDir dir;
    dir.write("t.dat", "400 0.4\n900 0.5\n");
    SceneDescription d;
    parse_material_library_text("srm leaf rho=0.45 tau=0.4\nsrm l2 rho=0.3 tau=" + (dir.path / "t.dat").string() +
                                    " pt=0.6\nsrm old 0.5 0.5\n",
                                "x.matlib", d);
    CHECK(mat(d, "leaf").reflectance(650) == 0.45);
    CHECK(mat(d, "leaf").transmittance(650) == 0.4);
    CHECK(mat(d, "leaf").p_transmit == -1.0);
    CHECK(mat(d, "l2").transmittance(650) == Approx(0.45));
    CHECK(mat(d, "l2").p_transmit == 0.6);
    CHECK(mat(d, "old").transmittance.x.empty());  // legacy: 0.5 is P_T
    REQUIRE(d.warnings.size() == 1);
    CHECK(d.warnings[0].find("x.matlib:3: material 'old': the number after the reflectance is P_T") !=
          std::string::npos);
    CHECK(d.warnings[0].find("so it is ignored (for a reflectance and a transmittance write: srm old rho=0.5 tau=0.5)") != std::string::npos);
    SceneDescription e;
    reader_test::require_error([&] { parse_material_library_text("srm x rho=0.1 rho=0.2\n", "x.matlib", e); },
                               "x.matlib:1: ", "each once");
    reader_test::require_error([&] { parse_material_library_text("srm x rho=0.1 tau\n", "x.matlib", e); },
                               "x.matlib:1: ", "key=value");
}

TEST_CASE("matlib: rho=/tau= refuse a three-column file as ambiguous", "[matlib]") {
    TempDir dir;
    dir.write("three.dat", "400 0.4 0.3\n900 0.5 0.3\n");
    SceneDescription d;
    reader_test::require_error(
        [&] { parse_material_library_text("srm x rho=0.1 tau=" + (dir.path / "three.dat").string() + "\n", "x.matlib", d); },
        "x.matlib:1: ", "two value columns");
}

TEST_CASE("matlib: rpv key=FILE refuses a two-value-column file as srm rho= does", "[matlib]") {
    TempDir dir;
    dir.write("three.dat", "400 0.4 0.3\n900 0.5 0.3\n");
    SceneDescription d;
    reader_test::require_error(
        [&] {
            parse_material_library_text("rpv r rho0=" + (dir.path / "three.dat").string() + " k=0.7 theta=-0.2\n",
                                        "x.matlib", d);
        },
        "x.matlib:1: ", "two value columns");
}
