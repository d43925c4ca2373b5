// Scene reader: every class of bad input is a ParseError / IoError "file:line: message".
#include <string>

#include "ararat/io/scene_reader.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::require_error;
using reader_test::require_parse_error;
using reader_test::TempDir;

namespace {
const std::string V3 = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";  // lines 1-3
}

TEST_CASE("reader errors: unknown keyword, with did-you-mean for near misses", "[reader][errors]") {
    require_parse_error(V3 + "usemat leaf\n", 4,
                        "unknown keyword 'usemat' (did you mean 'usemtl'?)");
    require_parse_error("Plane 1 2\n", 1, "(did you mean 'plane'?)");
    require_parse_error("spheroidd 1 2 3\n", 1, "(did you mean 'spheroid'?)");
    require_parse_error("xyzzy\n", 1, "unknown keyword 'xyzzy'");
    require_parse_error("!{\ntransformation_matrix rotate_about_q_axis 3\n!}\n", 2,
                        "unknown transformation");
    require_parse_error("blp 1 2 3 4\n", 1, "not supported");
    require_parse_error("vspheroid 1 2 3\n", 1, "not supported");
    require_parse_error(V3 + "dem -filenme x.tif\n", 4, "(did you mean '-filename'?)");
}

TEST_CASE("reader errors: wrong arity", "[reader][errors]") {
    require_parse_error("v 1 2\n", 1, "missing z");
    require_parse_error(V3 + "f 1 2\n", 4, "at least 3 vertices");
    require_parse_error(V3 + "sph 1\n", 4, "missing radius");
    require_parse_error(V3 + "sph 1 2 3\n", 4, "unexpected '3'");
    require_parse_error(V3 + "disc 1 2\n", 4, "missing radius");
    require_parse_error(V3 + "ell 1 1 2\n", 4, "missing semi-axis");
    require_parse_error(V3 + "plane 1\n", 4, "missing point");
    require_parse_error(V3 + "!{\ng a\n!}\nclone 0 0 a\n", 7, "tz is not a finite number");
    require_parse_error(V3 + "!{\ng a\n!}\nclone 0 0 0\n", 7, "missing group name");
    require_parse_error(V3 + "!{\ng a\n!}\nclone 0 0 0 Rz a\n", 7, "missing angle");
    require_parse_error(V3 + "!{\ng a\n!}\nclone 0 0 0 Transform 1 0 0 a\n", 7,
                        "missing matrix element");
    require_parse_error("!{\ntransformation_matrix translate 1 2\n!}\n", 2, "missing translation");
    require_parse_error("!{\ntransformation_matrix 1 2 3 4 5 6 7 8 9 10 11\n!}\n", 2,
                        "missing matrix element");
    require_parse_error("v 1 2 3 4 5\n", 1, "v takes 3 coordinates");
    require_parse_error("!{ extra\n!}\n", 1, "unexpected 'extra'");
    require_parse_error(V3 + "usemtl\n", 4, "missing material name");
    require_parse_error("#include\n", 1, "missing file name");
    require_parse_error(V3 + "dem -extent 1 1\n", 4, "needs -filename");
    require_parse_error(V3 + "dem -filename x.tif -fill\n", 4, "fill height");
    require_parse_error(V3 + "dem -fill 1 -fill 2 -filename x.tif\n", 4, "dem option '-fill' given twice");
}

TEST_CASE("reader errors: non-numeric and non-finite values", "[reader][errors]") {
    require_parse_error("v 1 2 x\n", 1, "z is not a finite number: 'x'");
    require_parse_error("v 1 2 3.5.6\n", 1, "not a finite number");
    require_parse_error("v nan 0 0\n", 1, "x is not a finite number");
    require_parse_error("v 0 inf 0\n", 1, "y is not a finite number");
    require_parse_error("v 0 0 1e999\n", 1, "z is not a finite number");
    require_parse_error(V3 + "f 1 2 3x\n", 4, "not an integer vertex index");
    require_parse_error(V3 + "f 1 2 3/x/1\n", 4, "bad face vertex");
    require_parse_error(V3 + "sph 1 abc\n", 4, "radius is not a finite number");
    require_parse_error(V3 + "!n 1 0 0 q\n", 4, "normal component");
    require_parse_error(V3 + "f 1 2 99999999999999999999999\n", 4, "not an integer");
}

TEST_CASE("reader errors: index zero or out of range", "[reader][errors]") {
    require_parse_error(V3 + "f 0 1 2\n", 4, "vertex index 0 is invalid");
    require_parse_error(V3 + "f 1 2 4\n", 4, "vertex index 4 out of range (3 vertices so far)");
    require_parse_error(V3 + "f -1 -2 -4\n", 4, "reaches before the first vertex");
    require_parse_error("f 1 2 3\nv 0 0 0\n", 1,
                        "out of range (0 vertices so far)");  // no forward refs
    require_parse_error(V3 + "sph 7 1\n", 4, "out of range");
    require_parse_error(V3 + "!n 4 0 0 1\n", 4, "out of range");
    require_parse_error(V3 + "!local 0 0 1\n", 4, "index 0 is invalid");
    // INT64_MIN: -k would overflow (found by the hand-written hard cases in tests/fuzz/regressions)
    require_parse_error("v 0 0 0\nf -9223372036854775808 1 1\n", 2, "reaches before the first vertex");
    require_parse_error("v 0 0 0\nf 1 1 18446744073709551615\n", 2, "not an integer");
}

TEST_CASE("reader errors: undefined group or material", "[reader][errors]") {
    require_parse_error(V3 + "clone 0 0 0 nothing\n", 4, "undefined group 'nothing'");
    require_parse_error(V3 + "!{\ng plant\n!}\nclone 0 0 0 plnat\n", 7, "(did you mean 'plant'?)");
    // a clone of a group defined later in the file
    require_parse_error(V3 + "clone 0 0 0 later\n!{\ng later\n!}\n", 4, "undefined group 'later'");
    require_parse_error(V3 + "usemtl leaf\n", 4, "undefined material 'leaf'");
    require_parse_error(V3 + "usemtl WHIT\n", 4, "(did you mean 'WHITE'?)");
}

TEST_CASE("reader errors: clone recursion", "[reader][errors]") {
    require_parse_error(V3 + "!{\ng a\nf 1 2 3\nclone 1 0 0 a\n!}\n", 7, "clone recursion");
    // through nested boxes
    require_parse_error(V3 + "!{\ng a\n!{\ng b\n!{\nclone 0 0 0 a\n!}\n!}\n!}\n", 9,
                        "clone recursion");
    // the root group
    require_parse_error("g world\n" + V3 + "clone 0 0 0 world\n", 5, "clone recursion");
}

TEST_CASE("reader errors: unterminated group and unmatched !}", "[reader][errors]") {
    require_parse_error(V3 + "!{\n!{\n!}\n", 4, "unterminated group");
    require_parse_error(V3 + "!{\n!}\n!}\n", 6, "unmatched '!}'");
    // boxes must balance within an included file
    TempDir dir;
    dir.write("open.obj", "!{\nv 0 0 0\n");
    dir.write("close.obj", "!}\n");
    const std::string a = dir.write("a.obj", "#include open.obj\n!}\n");
    require_error([&] { read_scene(a); }, dir / "open.obj" + ":1: ", "unterminated group");
    const std::string b = dir.write("b.obj", "!{\n#include close.obj\n");
    require_error([&] { read_scene(b); }, dir / "close.obj" + ":1: ", "unmatched '!}'");
}

TEST_CASE("reader errors: degenerate geometry", "[reader][errors]") {
    require_parse_error("v 0 0 0\nv 1 1 1\nv 2 2 2\nf 1 2 3\n", 4, "zero-area triangle");
    require_parse_error(V3 + "f 1 1 2\n", 4, "zero-area triangle");
    require_parse_error("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 3 0 0\nf 1 2 3 4\n", 5, "zero-area polygon");
    require_parse_error(V3 + "sph 1 0\n", 4, "radius must be positive");
    require_parse_error(V3 + "disc 1 2 -1\n", 4, "radius must be positive");
    require_parse_error(V3 + "cyl 1 2 0\n", 4, "radius must be positive");
    require_parse_error(V3 + "cyl 1 1 1\n", 4, "same point");
    require_parse_error(V3 + "spheroid 2 2 1\n", 4, "same point");
    require_parse_error(V3 + "ell 1 1 0 1\n", 4, "semi-axes must be positive");
    require_parse_error(V3 + "disc 2 1 1\n", 4, "zero vector");  // normal (0,0,0)
    require_parse_error(V3 + "plane 1 2\n", 4, "zero vector");
    require_parse_error("!{\ntransformation_matrix scale 0\n!}\n", 2, "singular");
    require_parse_error(V3 + "!{\ng a\n!}\nclone 0 0 0 Transform 1 0 0 1 0 0 0 0 1 a\n", 7,
                        "singular");
    require_parse_error(V3 + "!n 1 0 0 0\n", 4, "zero vector");
    require_parse_error("v 1e308 1e308 1e308\nv -1e308 0 0\nv 0 -1e308 1e308\nf 1 2 3\n", 4, "overflow");
}

TEST_CASE("reader errors: missing files", "[reader][errors]") {
    require_parse_error("#include no_such_file.obj\n", 1, "not found");
    require_parse_error("\nmtllib no_such.matlib\n", 2, "not found");
    require_parse_error("v 0 0 0\ndem -filename no_such.tif\n", 2, "not found");
    require_error([] { read_scene("/nonexistent/dir/scene.obj"); },
                  "/nonexistent/dir/scene.obj: ", "cannot open");
    ReadOptions o;
    o.material_libraries = {"/nonexistent/job.matlib"};
    require_error([&] { parse_scene_text("", "t.obj", o); },
                  "/nonexistent/job.matlib: ", "not found");
    // a directory or a device is not a readable file
    require_parse_error("#include /dev/zero\n", 1, "not found");
    require_parse_error("#include /tmp\n", 1, "not found");
}

TEST_CASE("reader errors: recursive #include", "[reader][errors]") {
    TempDir dir;
    dir.write("a.obj", "v 0 0 0\n#include b.obj\n");
    dir.write("b.obj", "v 1 0 0\n\n#include a.obj\n");
    require_error([&] { read_scene(dir / "a.obj"); }, dir / "b.obj" + ":3: ", "recursive #include");
    dir.write("self.obj", "#include self.obj\n");
    require_error([&] { read_scene(dir / "self.obj"); },
                  dir / "self.obj" + ":1: ", "recursive #include");
}

TEST_CASE("reader errors: binary garbage", "[reader][errors]") {
    std::string text = V3;
    text += std::string("f 1 2\0 3\n", 9);
    require_parse_error(text, 4, "binary data");
    const std::string junk(
        "\x7f"
        "ELF\x02\x01\x01\x00\x00\x00",
        10);
    require_parse_error(std::string_view(junk.data(), junk.size()), 1, "binary data");
    require_parse_error("\x01\x02\x03 4 5\n", 1, "unknown keyword '\\x01\\x02\\x03'");
}

TEST_CASE("reader errors: material library lines carry the library's file:line",
          "[reader][errors][materials]") {
    TempDir dir;
    dir.write("bad1.matlib", "srm ok 0.5\nsrn leaf 0.4\n");
    dir.write("bad2.matlib", "srm a\n");
    dir.write("bad3.matlib", "srm a 0.3 x\n");
    dir.write("bad4.matlib", "mix m a 0.5\n");
    dir.write("bad5.matlib", "# comment\nsrm a missing.dat\n");
    dir.write("bad6.matlib", "srm a spec.dat\n");
    dir.write("spec.dat", "500 0.1\n510 0.2\n505 0.3\n");
    dir.write("bad7.matlib", "srm a 0.5 1.5\n");
    dir.write("bad8.matlib", "srm a 0.5\nrpv r a 1 a 1\n");
    dir.write("bad9.matlib", "vpd v lai\n");
    dir.write("bad10.matlib", "bump b img.tif w\n");
    dir.write("bad11.matlib", "# vpd\nvpd v omega=0.9 lad=1 radius=0.1 thetta=0.2\n");
    dir.write("bad12.matlib", "vpd v omega=0.9 lad=x\n");
    dir.write("bad13.matlib", "vpd v lad=1 radius=0.1\n");
    dir.write("img.tif", "x");
    SceneDescription d;
    auto lib = [&](const char* n) { return [&, n] { read_material_library(dir / n, d); }; };
    require_error(lib("bad1.matlib"), dir / "bad1.matlib" + ":2: ", "(did you mean 'srm'?)");
    require_error(lib("bad2.matlib"), dir / "bad2.matlib" + ":1: ", "missing reflectance");
    require_error(lib("bad3.matlib"), dir / "bad3.matlib" + ":1: ", "P_T is not a number");
    require_error(lib("bad4.matlib"), dir / "bad4.matlib" + ":1: ", "undefined material 'a'");
    require_error(lib("bad5.matlib"), dir / "bad5.matlib" + ":2: ", "not found");
    require_error(lib("bad6.matlib"), dir / "spec.dat" + ":3: ", "wavelengths must increase");
    require_error(lib("bad7.matlib"), dir / "bad7.matlib" + ":1: ", "P_T");
    require_error(lib("bad8.matlib"), dir / "bad8.matlib" + ":2: ", "four 'material weight' pairs");
    require_error(lib("bad9.matlib"), dir / "bad9.matlib" + ":1: ", "key=value");
    require_error(lib("bad10.matlib"), dir / "bad10.matlib" + ":1: ", "bump mode");
    require_error(lib("bad11.matlib"), dir / "bad11.matlib" + ":2: ", "unknown vpd parameter 'thetta'");
    require_error(lib("bad12.matlib"), dir / "bad12.matlib" + ":1: ", "'lad' needs a number");
    require_error(lib("bad13.matlib"), dir / "bad13.matlib" + ":1: ", "'omega' missing");
    require_error([&] { read_material_library(dir / "none.matlib", d); },
                  dir / "none.matlib" + ": ", "not found");
}

TEST_CASE("reader errors: surface materials out of range (checked at the end of read_scene)",
          "[reader][errors][materials]") {
    TempDir dir;
    dir.write("m.matlib",
              "srm bright 1.2\n"  // 1: used by a surface -> error
              "srm theta -0.3\n"  // 2: only an RPV parameter carrier -> fine
              "srm k 1.7\n"       // 3
              "rpv r bright 1 k 1 theta 1 bright 1\n"
              "srm sum spec.dat\n");  // 5: rho + tau > 1 at 510 nm
    dir.write("spec.dat", "500 0.5 0.4\n510 0.6 0.5\n");
    const std::string ok = dir.write("ok.obj", "mtllib m.matlib\n" + V3 + "usemtl r\nf 1 2 3\n");
    CHECK_NOTHROW(read_scene(ok));
    const std::string bad =
        dir.write("bad.obj", "mtllib m.matlib\n" + V3 + "usemtl bright\nf 1 2 3\n");
    require_error([&] { read_scene(bad); }, dir / "m.matlib" + ":1: ", "outside [0, 1]");
    const std::string bad2 =
        dir.write("bad2.obj", "mtllib m.matlib\n" + V3 + "usemtl sum\nf 1 2 3\n");
    require_error([&] { read_scene(bad2); },
                  dir / "m.matlib" + ":5: ", "reflectance + transmittance");
    // through a mix
    dir.write("mix.matlib", "srm dark 0.1\nsrm hot 1.01\nmix m dark 0.5 hot 0.5\n");
    const std::string bad3 =
        dir.write("bad3.obj", "mtllib mix.matlib\n" + V3 + "usemtl m\nf 1 2 3\n");
    require_error([&] { read_scene(bad3); }, dir / "mix.matlib" + ":2: ", "outside [0, 1]");
    // under a bump map (reached like a mix component; ararat info once let it through)
    dir.write("bumps.tif", "x");
    dir.write("bump.matlib", "srm hot 1.01\nbump b bumps.tif material=hot height=0.01\n");
    const std::string bad4 =
        dir.write("bad4.obj", "mtllib bump.matlib\n" + V3 + "usemtl b\nf 1 2 3\n");
    require_error([&] { read_scene(bad4); }, dir / "bump.matlib" + ":1: ", "outside [0, 1]");
    // defined but unused: no error
    const std::string unused = dir.write("unused.obj", "mtllib m.matlib\n" + V3 + "f 1 2 3\n");
    CHECK_NOTHROW(read_scene(unused));
}
