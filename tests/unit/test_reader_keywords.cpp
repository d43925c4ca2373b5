// Scene reader: one test per keyword and per semantic rule of docs/scene-format.md.
#include <cmath>
#include <cstdlib>
#include <sstream>
#include <string>

#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::parse;
using reader_test::TempDir;

namespace {
bool near(Vec3d a, Vec3d b, double tol = 1e-12) { return length(a - b) <= tol; }
std::string tri_vertices() { return "v 0 0 0\nv 1 0 0\nv 0 1 0\n"; }
}  // namespace

TEST_CASE("reader: v and f with absolute indices", "[reader]") {
    const auto d = parse(tri_vertices() + "f 1 2 3\n");
    REQUIRE(d.vertices.size() == 3);
    CHECK(d.vertices[1] == Vec3d{1, 0, 0});
    REQUIRE(d.triangles.size() == 1);
    CHECK(d.triangles[0].v[0] == 0);
    CHECK(d.triangles[0].v[1] == 1);
    CHECK(d.triangles[0].v[2] == 2);
    CHECK(d.triangles[0].tag.group == 0);
    CHECK(d.files.at(0) == "t.obj");
}

TEST_CASE("reader: negative relative indices", "[reader]") {
    const auto d = parse(tri_vertices() + "f -3 -2 -1\nv 5 5 5\nf -4 -2 -1\n");
    REQUIRE(d.triangles.size() == 2);
    CHECK(d.triangles[0].v[0] == 0);
    CHECK(d.triangles[0].v[2] == 2);
    // after the 4th vertex, -1 is vertex index 3 and -4 is vertex 0
    CHECK(d.triangles[1].v[0] == 0);
    CHECK(d.triangles[1].v[1] == 2);
    CHECK(d.triangles[1].v[2] == 3);
}

TEST_CASE("reader: absolute and relative indices far more than 512 vertices back", "[reader]") {
    // 2000 vertices on a parabola (no three collinear): vertex k (1-based) = (k, k^2, 0)
    std::ostringstream s;
    for (int k = 1; k <= 2000; ++k) s << "v " << k << ' ' << k * k << " 0\n";
    s << "f 1 700 1999\n";      // absolute, 1999 - 1 vertices apart
    s << "f -2000 -1300 -1\n";  // relative: vertices 1, 701, 2000
    const auto d = parse(s.str());
    REQUIRE(d.triangles.size() == 2);
    const auto& a = d.triangles[0];
    CHECK(d.vertices[a.v[0]] == Vec3d{1, 1, 0});
    CHECK(d.vertices[a.v[1]] == Vec3d{700, 490000, 0});
    CHECK(d.vertices[a.v[2]] == Vec3d{1999, 1999.0 * 1999.0, 0});
    const auto& b = d.triangles[1];
    CHECK(b.v[0] == 0);
    CHECK(b.v[1] == 700);
    CHECK(b.v[2] == 1999);
}

TEST_CASE("reader: polygons are fan-triangulated and every triangle is kept", "[reader]") {
    SECTION("quad -> 2 triangles") {
        const auto d = parse("v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nf 1 2 3 4\n");
        REQUIRE(d.triangles.size() == 2);
        CHECK((d.triangles[0].v[0] == 0 && d.triangles[0].v[1] == 1 && d.triangles[0].v[2] == 2));
        CHECK((d.triangles[1].v[0] == 0 && d.triangles[1].v[1] == 2 && d.triangles[1].v[2] == 3));
    }
    SECTION("a 1000-gon on one long line -> 998 triangles") {
        std::ostringstream s;
        for (int k = 0; k < 1000; ++k)
            s << "v " << std::cos(kTwoPi * k / 1000) << ' ' << std::sin(kTwoPi * k / 1000)
              << " 0\n";
        s << "f";
        for (int k = 1; k <= 1000; ++k) s << ' ' << k;
        s << "\n";
        const auto d = parse(s.str());
        CHECK(d.triangles.size() == 998);
    }
    SECTION("i/t/n, i//n and i/t forms use only i") {
        const auto d = parse(tri_vertices() +
                             "v 1 1 0\nvt 0 0\nvn 0 0 1\nf 1/1/1 2//1 3/1\nf 1/1/1 3/1/1 4/1/1\n");
        REQUIRE(d.triangles.size() == 2);
        CHECK(d.triangles[0].v[1] == 1);
        CHECK(d.triangles[1].v[2] == 3);
    }
    SECTION("a degenerate fan triangle of a polygon is dropped with a warning") {
        // vertices 1, 2, 3 collinear: triangle (1,2,3) is degenerate, (1,3,4) is not
        const auto d = parse("v 0 0 0\nv 1 0 0\nv 2 0 0\nv 0 1 0\nf 1 2 3 4\n");
        REQUIRE(d.triangles.size() == 1);
        CHECK(d.triangles[0].v[1] == 2);
        CHECK(d.warnings.size() >= 1);
    }
}

TEST_CASE("reader: CRLF, comments anywhere, blank lines, long lines", "[reader]") {
    std::string big_comment(2'000'000, 'x');
    const std::string text =
        "# header\r\n\r\n   v 0 0 0 # a comment\r\nv 1 0 0\t#tab\r\nv 0 1 0#tight\r\n#" +
        big_comment + "\r\nf 1 2 3 # face\r\n   \t \r\n";
    const auto d = parse(text);
    CHECK(d.vertices.size() == 3);
    CHECK(d.triangles.size() == 1);
    // last line without a newline
    CHECK(parse(tri_vertices() + "f 1 2 3").triangles.size() == 1);
    // a UTF-8 byte-order mark (Windows exports)
    CHECK(parse("\xEF\xBB\xBF" + tri_vertices() + "f 1 2 3\n").triangles.size() == 1);
}

TEST_CASE("reader: built-in materials and the default material", "[reader][materials]") {
    const auto d = parse(tri_vertices() +
                         "f 1 2 3\nf 1 2 3\nusemtl TRANSPARENT\nf 1 2 3\nusemtl WHITE\nf 3 2 1\n");
    REQUIRE(d.materials.size() >= 2);
    CHECK(d.materials[0].name == "WHITE");
    CHECK(d.materials[0].kind == MaterialDesc::Kind::srm);
    CHECK(d.materials[0].reflectance(650.0) == 1.0);
    CHECK(d.materials[1].name == "TRANSPARENT");
    CHECK(d.materials[1].kind == MaterialDesc::Kind::transparent);
    REQUIRE(d.triangles.size() == 4);
    CHECK(d.triangles[0].tag.material == 0);  // before any usemtl: WHITE
    CHECK(d.triangles[1].tag.material == 0);
    CHECK(d.triangles[2].tag.material == 1);
    CHECK(d.triangles[3].tag.material == 0);
    int default_warnings = 0;
    for (const auto& w : d.warnings)
        default_warnings += w.find("no 'usemtl' in effect") != std::string::npos;
    CHECK(default_warnings == 1);
    CHECK(d.warnings[0].rfind("t.obj:4: ", 0) == 0);
}

TEST_CASE("reader: usemtl scoping ends with the box", "[reader][materials]") {
    const std::string text = tri_vertices() +
                             "usemtl a\n"
                             "!{\n"
                             "  f 1 2 3\n"  // a
                             "  usemtl b\n"
                             "  f 1 2 3\n"  // b
                             "  !{\n"
                             "    f 1 2 3\n"  // b (inherited)
                             "    usemtl c\n"
                             "    f 1 2 3\n"  // c
                             "  !}\n"
                             "  f 1 2 3\n"  // b again
                             "!}\n"
                             "f 1 2 3\n";  // a again
    const auto d = parse(text, /*require_materials=*/false);
    const std::uint32_t a = find_material(d, "a"), b = find_material(d, "b"),
                        c = find_material(d, "c");
    REQUIRE(a != kNone);
    REQUIRE(b != kNone);
    REQUIRE(c != kNone);
    CHECK_FALSE(d.materials[a].defined);
    REQUIRE(d.triangles.size() == 6);
    const std::uint32_t expect[6] = {a, b, b, c, b, a};
    for (int i = 0; i < 6; ++i) CHECK(d.triangles[std::size_t(i)].tag.material == expect[i]);
}

TEST_CASE("reader: nested groups, g names the enclosing box, #define", "[reader][groups]") {
    const std::string text = tri_vertices() +
                             "g scene\n"
                             "!{\n"
                             "  g outer   # trailing comment\n"
                             "  !{\n"
                             "    #define\n"
                             "    g inner\n"
                             "    f 1 2 3\n"
                             "  !}\n"
                             "  !{\n"
                             "    f 1 2 3\n"
                             "  !}\n"
                             "!}\n";
    const auto d = parse(text);
    REQUIRE(d.groups.size() == 4);
    CHECK(d.groups[0].name == "scene");
    CHECK(d.groups[1].name == "outer");
    CHECK(d.groups[1].parent == 0);
    CHECK(d.groups[2].name == "inner");
    CHECK(d.groups[2].parent == 1);
    CHECK(d.groups[2].is_definition);
    CHECK_FALSE(d.groups[1].is_definition);
    CHECK(d.groups[3].name.empty());
    CHECK(d.groups[1].children == std::vector<std::uint32_t>{2, 3});
    CHECK(d.groups[0].children == std::vector<std::uint32_t>{1});
    CHECK(d.groups[2].loc.line == 7);
    CHECK(d.triangles[0].tag.group == 2);
    CHECK(d.triangles[1].tag.group == 3);
    CHECK(find_group(d, "inner") == 2);
}

TEST_CASE("reader: duplicate group names warn; clones use the first group", "[reader][groups]") {
    const std::string text = tri_vertices() +
                             "!{\n#define\ng p\nf 1 2 3\n!}\n"
                             "!{\n#define\ng p\nf 1 2 3\nf 1 2 3\n!}\n"
                             "clone 0 0 0 p\n";
    const auto d = parse(text);
    REQUIRE(d.clones.size() == 1);
    CHECK(d.clones[0].target == 1);
    bool warned = false;
    for (const auto& w : d.warnings) warned |= w.find("already used") != std::string::npos;
    CHECK(warned);
}

namespace {
const char* kPlant = "v 0 0 0\nv 1 0 0\nv 0 1 0\n!{\n#define\ng plant\nf 1 2 3\n!}\n";
Vec3d clone_of(const SceneDescription& d, std::size_t i, Vec3d p) {
    return d.clones.at(i).transform.apply_point(p);
}
}  // namespace

TEST_CASE("reader: clone forms", "[reader][clone]") {
    const std::string text = std::string(kPlant) +
                             "clone 1 2 3 plant\n"        // 0: translation
                             "clone 0 0 0 Rz 90 plant\n"  // 1
                             "clone 0 0 0 Rx 90 Rz 90 plant # Rx first, then Rz\n"  // 2
                             "clone 0 0 0 Rz 90 Rx 90 plant#no space\n"             // 3
                             "clone 5 0 0 90 plant\n"  // 4: legacy bare angle
                             "clone 0 0 0 Transform 0 -1 0 1 0 0 0 0 1 plant\n"  // 5: row-major
                             "clone 0 0 1 Ry 90 Transform 2 0 0 0 1 0 0 0 1 plant\n"  // 6
                             "clone +1 -2 3e0 plant   # signs and exponents\n";       // 7
    const auto d = parse(text);
    REQUIRE(d.clones.size() == 8);
    for (const auto& c : d.clones) {
        CHECK(c.target == 1);
        CHECK(c.group == 0);
    }
    CHECK(d.clones[0].loc.line == 9);
    CHECK(near(clone_of(d, 0, {0, 0, 0}), {1, 2, 3}));
    CHECK(near(clone_of(d, 1, {1, 0, 0}), {0, 1, 0}));
    // Rx 90 then Rz 90: (1,0,0) -> (1,0,0) -> (0,1,0); the other order gives (0,0,1)
    CHECK(near(clone_of(d, 2, {1, 0, 0}), {0, 1, 0}));
    CHECK(near(clone_of(d, 3, {1, 0, 0}), {0, 0, 1}));
    CHECK(near(clone_of(d, 4, {1, 0, 0}), {5, 1, 0}));
    CHECK(near(clone_of(d, 5, {1, 0, 0}), {0, 1, 0}));
    CHECK(near(clone_of(d, 5, {0, 1, 0}), {-1, 0, 0}));
    // Ry 90 maps (0,0,1) to (1,0,0); then Transform doubles x; then +z 1
    CHECK(near(clone_of(d, 6, {0, 0, 1}), {2, 0, 1}));
    CHECK(near(clone_of(d, 7, {0, 0, 0}), {1, -2, 3}));
}

TEST_CASE("reader: nested clones resolve to group indices", "[reader][clone]") {
    const std::string text = std::string(kPlant) +
                             "!{\n#define\ng pair\nclone 0 0 0 plant\nclone 2 0 0 plant\n!}\n"
                             "!{\ng field\nclone 0 0 0 pair\nclone 0 5 0 Rz 30 pair\n!}\n";
    const auto d = parse(text);
    REQUIRE(d.groups.size() == 4);
    REQUIRE(d.clones.size() == 4);
    CHECK(d.clones[0].target == 1);
    CHECK(d.clones[0].group == 2);
    CHECK(d.clones[2].target == 2);
    CHECK(d.clones[2].group == 3);
}

TEST_CASE("reader: #include parses in place, indices count over all files", "[reader][include]") {
    TempDir dir;
    dir.write(
        "parts/leaf.obj",
        "v 0 0 1\nv 1 0 1\nv 0 1 1\nf -3 -2 -1\nusemtl TRANSPARENT\n!{\ng inc\nf 1 2 3\n!}\n");
    const std::string main = dir.write("main.obj",
                                       "v 9 9 9\n"
                                       "!{\n"
                                       "  g holder\n"
                                       "  #include parts/leaf.obj   # comment after include\n"
                                       "  f 2 3 4\n"
                                       "!}\n"
                                       "f 1 2 3\n");
    const auto d = read_scene(main);
    REQUIRE(d.vertices.size() == 4);
    REQUIRE(d.triangles.size() == 4);
    // the include's relative face uses its own vertices (2..4 overall)
    CHECK((d.triangles[0].v[0] == 1 && d.triangles[0].v[2] == 3));
    CHECK(d.triangles[0].tag.group == 1);  // inside the current group 'holder'
    CHECK(d.triangles[1].tag.group == 2);  // the include's own box, nested in holder
    CHECK(d.groups[2].parent == 1);
    // the include's top-level usemtl stays in effect after it (parsed in place) ...
    CHECK(d.triangles[2].tag.material == 1);
    CHECK(d.triangles[2].tag.group == 1);
    // ... until the enclosing box closes
    CHECK(d.triangles[3].tag.material == 0);
    REQUIRE(d.files.size() == 2);
    CHECK(d.files[1].find("leaf.obj") != std::string::npos);
}

TEST_CASE("reader: transformation_matrix forms compose in order", "[reader][transform]") {
    auto group_transform = [](const std::string& stmts) {
        const auto d = parse("!{\n" + stmts + "!}\n");
        return d.groups.at(1).transform;
    };
    CHECK(
        near(group_transform("transformation_matrix scale 2\n").apply_point({1, 2, 3}), {2, 4, 6}));
    CHECK(near(group_transform("transformation_matrix translate 1 2 3\n").apply_point({0, 0, 0}),
               {1, 2, 3}));
    CHECK(near(
        group_transform("transformation_matrix rotate_about_z_axis 90\n").apply_point({1, 0, 0}),
        {0, 1, 0}));
    CHECK(near(
        group_transform("transformation_matrix rotate_about_x_axis 90\n").apply_point({0, 1, 0}),
        {0, 0, 1}));
    CHECK(near(
        group_transform("transformation_matrix rotate_about_y_axis 90\n").apply_point({0, 0, 1}),
        {1, 0, 0}));
    CHECK(near(
        group_transform("transformation_matrix scale_differential 1 2 3\n").apply_point({1, 1, 1}),
        {1, 2, 3}));
    // 12 numbers: columns (1,2,3), (4,5,6), (7,8,10), then translation (10,20,30)
    const Transform m = group_transform("transformation_matrix 1 2 3 4 5 6 7 8 10 10 20 30\n");
    CHECK(near(m.apply_point({1, 0, 0}), {11, 22, 33}));
    CHECK(near(m.apply_point({0, 1, 0}), {14, 25, 36}));
    CHECK(near(m.apply_point({0, 0, 1}), {17, 28, 40}));
    CHECK(near(
        group_transform("transformation_matrix transformation_matrix 1 0 0 0 1 0 0 0 1 4 5 6\n")
            .apply_point({0, 0, 0}),
        {4, 5, 6}));
    // translate first, then rotate: the origin goes to (1,0,0), then to (0,1,0)
    CHECK(near(
        group_transform(
            "transformation_matrix translate 1 0 0\ntransformation_matrix rotate_about_z_axis 90\n")
            .apply_point({0, 0, 0}),
        {0, 1, 0}));
    // legacy fix-point forms
    CHECK(near(group_transform("transformation_matrix rotate_about_z_axis_fix_point 90 1 0 0\n")
                   .apply_point({2, 0, 0}),
               {1, 1, 0}));
    CHECK(near(
        group_transform("transformation_matrix scale_fix_point 2 1 1 1\n").apply_point({2, 1, 1}),
        {3, 1, 1}));
    CHECK(near(group_transform("transformation_matrix rotate_about_arbitrary_axis 0 0 5 90 0 0 0\n")
                   .apply_point({1, 0, 0}),
               {0, 1, 0}));
    // at the top level it is the root group's transform
    CHECK(near(
        parse("transformation_matrix translate 0 0 7\n").groups[0].transform.apply_point({0, 0, 0}),
        {0, 0, 7}));
}

TEST_CASE("reader: quadric and other primitives", "[reader][primitives]") {
    TempDir dir;
    dir.write("terrain.hips", "HIPS\n");  // the DEM raster is read elsewhere; it must exist
    const std::string obj =
        dir.write("p.obj",
                  "v 0 0 0\n"
                  "v 0 0 1\n"
                  "sph 1 0.5\n"
                  "cyl 1 2 0.1\n"
                  "ccyl -2 -1 0.2\n"
                  "disc 1 2 0.3\n"
                  "disk 1 -1 0.4\n"
                  "ell 1 1 2 3\n"
                  "spheroid 1 2 0.25\n"
                  "plane -1 -2\n"
                  "dem -filename terrain.hips -extent 100 200 -origin 1 2 3 -v 2.5\n"
                  "dem -origin 5 6 -filename terrain.hips -fill -2.5\n");
    const auto d = read_scene(obj);
    REQUIRE(d.spheres.size() == 1);
    CHECK(d.spheres[0].centre == 0);
    CHECK(d.spheres[0].radius == 0.5);
    REQUIRE(d.cylinders.size() == 2);
    CHECK_FALSE(d.cylinders[0].capped);
    CHECK(d.cylinders[1].capped);
    CHECK(d.cylinders[1].base == 0);
    CHECK(d.cylinders[1].top == 1);
    CHECK(d.cylinders[1].radius == 0.2);
    REQUIRE(d.discs.size() == 2);
    CHECK(d.discs[0].normal == 1);
    CHECK(d.discs[1].radius == 0.4);
    REQUIRE(d.ellipsoids.size() == 1);
    CHECK(d.ellipsoids[0].semi_axes == Vec3d{1, 2, 3});
    REQUIRE(d.spheroids.size() == 1);
    CHECK(d.spheroids[0].tip == 1);
    REQUIRE(d.planes.size() == 1);
    CHECK(d.planes[0].normal == 1);
    CHECK(d.planes[0].point == 0);
    REQUIRE(d.dems.size() == 2);
    CHECK(d.dems[0].filename == (dir.path / "terrain.hips").lexically_normal().string());
    CHECK(d.dems[0].extent_x == 100);
    CHECK(d.dems[0].extent_y == 200);
    CHECK(d.dems[0].origin == Vec3d{1, 2, 3});
    CHECK(d.dems[0].vertical_scale == 2.5);
    CHECK(d.dems[0].loc.line == 11);
    CHECK(d.dems[1].origin == Vec3d{5, 6, 0});
    CHECK(d.dems[0].origin_given);
    CHECK(d.dems[1].origin_given);
    CHECK(d.dems[1].extent_x == 0);
    CHECK(std::isnan(d.dems[0].fill));  // nodata: holes
    CHECK(d.dems[1].fill == -2.5);
}

TEST_CASE("reader: !n and !local per-vertex data", "[reader]") {
    const auto d = parse(tri_vertices() + "!n 1 0 0 2\n!n -1 0 3 0\n!local 2 0.25 0.75\nv 1 1 1\n");
    REQUIRE(d.vertex_normals.size() == 4);
    CHECK(d.vertex_normals[0] == Vec3d{0, 0, 1});  // normalised
    CHECK(d.vertex_normals[2] == Vec3d{0, 1, 0});
    CHECK(std::isnan(d.vertex_normals[1].x));
    CHECK(std::isnan(d.vertex_normals[3].x));
    REQUIRE(d.vertex_uv.size() == 4);
    CHECK(d.vertex_uv[1] == Vec2d{0.25, 0.75});
    CHECK(std::isnan(d.vertex_uv[0].x));
    CHECK(parse(tri_vertices()).vertex_normals.empty());
}

TEST_CASE("reader: plain OBJ loads; ignored statements are warned once", "[reader][obj]") {
    const auto d = parse(
        "# Blender export\no Cube\nv 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0 1.0\nvt 0 0\nvt 1 0\nvn 0 0 "
        "1\nvn 0 0 1\n"
        "g cube side\ns 1\nf 1/1/1 2/2/1 3/1/1 4/2/1\ns off\nl 1 2\n");
    CHECK(d.vertices.size() == 4);
    CHECK(d.triangles.size() == 2);
    CHECK(d.groups[0].name == "cube");
    int vn = 0, vt = 0, s = 0;
    for (const auto& w : d.warnings) {
        vn += w.find("vn (") != std::string::npos;
        vt += w.find("vt (") != std::string::npos;
        s += w.find("s (") != std::string::npos;
    }
    CHECK(vn == 1);
    CHECK(vt == 1);
    CHECK(s == 1);
}

TEST_CASE("reader: mtllib relative to the object folder, then MATLIB", "[reader][materials]") {
    TempDir dir;
    dir.write("scene/local.matlib", "srm near 0.25\n");
    dir.write("lib/shared.matlib", "srm far 0.5\n");
    const std::string obj =
        dir.write("scene/s.obj",
                  "mtllib local.matlib\nmtllib shared.matlib\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                  "usemtl near\nf 1 2 3\nusemtl far\nf 1 2 3\n");
    ReadOptions o;
    o.matlib_env = dir / "lib";
    const auto d = read_scene(obj, o);
    REQUIRE(d.triangles.size() == 2);
    CHECK(d.materials[d.triangles[0].tag.material].name == "near");
    CHECK(d.materials[d.triangles[0].tag.material].reflectance(500) == 0.25);
    CHECK(d.materials[d.triangles[1].tag.material].reflectance(500) == 0.5);
    // the same through the MATLIB environment variable
    ::setenv("MATLIB", (dir / "lib").c_str(), 1);
    const auto e = read_scene(obj);
    ::unsetenv("MATLIB");
    CHECK(e.materials[e.triangles[1].tag.material].name == "far");
    // and without it the library is not found: an error at the mtllib line
    reader_test::require_error([&] { read_scene(obj); }, obj + ":2: ", "shared.matlib");
}

TEST_CASE("reader: job libraries come first and win over the object's mtllib",
          "[reader][materials]") {
    TempDir dir;
    const std::string job_lib = dir.write("job.matlib", "srm leaf 0.1\n");
    dir.write("obj.matlib", "srm leaf 0.9\nsrm soil 0.2\n");
    const std::string obj =
        dir.write("s.obj",
                  "mtllib obj.matlib\nmtllib obj.matlib\nv 0 0 0\nv 1 0 0\nv 0 1 0\n"
                  "usemtl leaf\nf 1 2 3\nusemtl soil\nf 1 2 3\n");
    ReadOptions o;
    o.material_libraries = {job_lib};
    const auto d = read_scene(obj, o);
    CHECK(d.materials[d.triangles[0].tag.material].reflectance(500) == 0.1);
    CHECK(d.materials[d.triangles[1].tag.material].reflectance(500) == 0.2);
    // obj.matlib is read once although named twice
    int times = 0;
    for (const auto& f : d.files) times += f.find("obj.matlib") != std::string::npos;
    CHECK(times == 1);
}

TEST_CASE("reader: undefined materials are placeholders when not required", "[reader][materials]") {
    TempDir dir;
    dir.write("late.matlib", "srm leaf 0.3\n");
    const std::string obj =
        dir.write("s.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nusemtl leaf\nf 1 2 3\nmtllib late.matlib\n");
    ReadOptions o;
    o.require_materials = false;
    const auto d = read_scene(obj, o);
    const auto k = d.triangles[0].tag.material;
    CHECK(d.materials[k].name == "leaf");
    CHECK(d.materials[k].defined);  // filled in by the later library
    CHECK(d.materials[k].reflectance(500) == 0.3);
    reader_test::require_error([&] { read_scene(obj); }, obj + ":4: ", "undefined material 'leaf'");
}
