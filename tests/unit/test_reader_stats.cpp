// Scene statistics: counts through nested clones, exact areas and bounds under transforms.
// Expected values come from closed forms or from quadratures written here, independent of the
// library's methods (Carlson integrals, singular values, trapezoid rule).
#include <cmath>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::parse;
using reader_test::TempDir;

namespace {

/// Ellipsoid area by the midpoint rule over (theta, phi) of |r_theta x r_phi|.
double brute_ellipsoid_area(double a, double b, double c, int n = 1500) {
    double s = 0;
    const double dt = kPi / n, dp = kTwoPi / (2 * n);
    for (int i = 0; i < n; ++i) {
        const double t = (i + 0.5) * dt, st = std::sin(t), ct = std::cos(t);
        for (int j = 0; j < 2 * n; ++j) {
            const double p = (j + 0.5) * dp, sp = std::sin(p), cp = std::cos(p);
            const Vec3d rt{a * ct * cp, b * ct * sp, -c * st}, rp{-a * st * sp, b * st * cp, 0};
            s += length(cross(rt, rp));
        }
    }
    return s * dt * dp;
}

/// Ellipse perimeter by its series in e^2 (Gauss-Kummer-free form, many terms).
double ellipse_perimeter(double a, double b) {
    const double e2 = 1 - (b * b) / (a * a);
    double sum = 1, coef = 1, e2n = 1;
    for (int n = 1; n < 2000; ++n) {
        coef *= (2.0 * n - 1) / (2.0 * n);  // (2n)! / (2^n n!)^2
        e2n *= e2;
        sum -= coef * coef * e2n / (2.0 * n - 1);
    }
    return 2 * kPi * a * sum;
}

double material_area(const SceneStats& s, const std::string& name) {
    for (const auto& m : s.materials)
        if (m.name == name) return m.area;
    return -1;
}

}  // namespace

TEST_CASE("stats: ellipsoid area against closed forms and quadrature", "[stats]") {
    CHECK(ellipsoid_area(2, 2, 2) == Approx(16 * kPi).epsilon(1e-14));
    // prolate spheroid a = b = 1, c = 2: 2 pi a^2 (1 + c/(a e) asin e)
    {
        const double e = std::sqrt(1 - 1.0 / 4);
        CHECK(ellipsoid_area(1, 1, 2) ==
              Approx(2 * kPi * (1 + 2 / e * std::asin(e))).epsilon(1e-13));
    }
    // oblate a = b = 2, c = 1: 2 pi a^2 (1 + (1 - e^2)/e atanh e)
    {
        const double e = std::sqrt(1 - 1.0 / 4);
        CHECK(ellipsoid_area(2, 1, 2) ==
              Approx(2 * kPi * 4 * (1 + (1 - e * e) / e * std::atanh(e))).epsilon(1e-13));
    }
    CHECK(ellipsoid_area(1, 2, 3) == Approx(brute_ellipsoid_area(1, 2, 3)).epsilon(2e-6));
    CHECK(ellipsoid_area(0.1, 5, 1) == Approx(brute_ellipsoid_area(0.1, 5, 1)).epsilon(2e-5));
    CHECK(ellipsoid_area(1, 1, 1 + 1e-9) == Approx(4 * kPi).epsilon(1e-8));
}

TEST_CASE("stats: counts through nested clones; #define only through clones", "[stats]") {
    const std::string text =
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"
        "!{\n#define\ng leaf\nf 1 2 3\nf 1 2 4\n!}\n"  // 2 triangles
        "!{\n#define\ng twig\ndisc 1 4 0.1\nclone 0 0 0 leaf\nclone 1 0 0 leaf\nclone 2 0 0 "
        "leaf\n!}\n"
        "!{\ng tree\nclone 0 0 0 twig\nclone 5 0 0 Rz 90 twig\nsph 1 1\n!}\n";
    const auto d = parse(text);
    const SceneStats s = compute_scene_stats(d);
    CHECK(s.stored["triangles"] == 2);
    CHECK(s.stored["discs"] == 1);
    CHECK(s.clones == 5);
    CHECK(s.definition_groups == 2);
    CHECK(s.rendered["triangles"] == 2 * 3 * 2);
    CHECK(s.rendered["discs"] == 2);
    CHECK(s.rendered["spheres"] == 1);
    CHECK(s.instanced_clones == 2 + 2 * 3);
    // the same with the exact traversal disabled: per-group reuse gives the same counts
    const SceneStats m = compute_scene_stats(d, 0);
    CHECK(m.rendered["triangles"] == 12);
    CHECK(m.total_area == Approx(s.total_area).epsilon(1e-12));
}

TEST_CASE("stats: areas through group and clone transforms", "[stats]") {
    SECTION("triangle under scale_differential: exact") {
        const auto d = parse(
            "!{\ntransformation_matrix scale_differential 2 3 1\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 "
            "3\n!}\n");
        CHECK(compute_scene_stats(d).total_area == Approx(0.5 * 6).epsilon(1e-14));
    }
    SECTION("a disc under a clone Transform diag(2,1,1)") {
        const auto d = parse(
            "!{\n#define\ng d\nv 0 0 0\nv 0 0 1\ndisc 1 2 1\n!}\nclone 0 0 0 Transform 2 0 0 0 1 0 "
            "0 0 1 d\n");
        CHECK(compute_scene_stats(d).total_area == Approx(2 * kPi).epsilon(1e-14));
    }
    SECTION("a unit sphere stretched to the prolate spheroid (1, 1, 2)") {
        const auto d =
            parse("!{\ntransformation_matrix scale_differential 1 1 2\nv 0 0 0\nsph 1 1\n!}\n");
        const double e = std::sqrt(3.0) / 2;
        CHECK(compute_scene_stats(d).total_area ==
              Approx(2 * kPi * (1 + 2 / e * std::asin(e))).epsilon(1e-12));
    }
    SECTION("an open cylinder stretched to an elliptic cylinder: perimeter x height") {
        const auto d = parse(
            "!{\ntransformation_matrix scale_differential 2 1 1\nv 0 0 0\nv 0 0 3\ncyl 1 2 "
            "1\n!}\n");
        CHECK(compute_scene_stats(d).total_area ==
              Approx(3 * ellipse_perimeter(2, 1)).epsilon(1e-10));
    }
    SECTION("similarity transforms scale areas by s^2; closed cylinders add both caps") {
        const auto d = parse(
            "!{\n#define\ng p\nv 0 0 0\nv 0 0 2\nccyl 1 2 0.5\nspheroid 1 2 0.5\nell 1 1 2 3\n!}\n"
            "!{\ntransformation_matrix scale 3\nclone 1 1 1 Rx 30 Rz 40 p\n!}\n");
        const double cyl = 2 * kPi * 0.5 * 2 + 2 * kPi * 0.25;
        // spheroid: semi-axes (0.5, 0.5, 1): prolate, e = sqrt(1 - 0.25)
        const double e = std::sqrt(0.75);
        const double spheroid = 2 * kPi * 0.25 * (1 + 1 / (0.5 * e) * std::asin(e));
        const double ell = brute_ellipsoid_area(1, 2, 3);
        CHECK(compute_scene_stats(d).total_area ==
              Approx(9 * (cyl + spheroid + ell)).epsilon(2e-6));
    }
}

TEST_CASE("stats: exact world bounds", "[stats]") {
    SECTION("a tilted disc: half-width r sqrt(1 - n_i^2) per axis") {
        const auto d = parse("v 0 0 0\nv 1 0 1\ndisc 1 2 1\n");
        const auto b = compute_scene_stats(d).bounds;
        const double h = std::sqrt(0.5);
        CHECK(b.lo.x == Approx(-h));
        CHECK(b.hi.y == Approx(1));
        CHECK(b.hi.z == Approx(h));
    }
    SECTION("ellipsoid rests on its base vertex") {
        const auto b = compute_scene_stats(parse("v 1 1 1\nell 1 1 2 3\n")).bounds;
        CHECK(b.lo == Vec3d{0, -1, 1});
        CHECK(b.hi == Vec3d{2, 3, 7});
    }
    SECTION("spheroid bounds with r > 1 (an old reader's defect)") {
        const auto b = compute_scene_stats(parse("v 1 2 3\nv 1 2 5\nspheroid 1 2 3\n")).bounds;
        CHECK(b.lo.x == Approx(-2));
        CHECK(b.hi.y == Approx(5));
        CHECK(b.lo.z == Approx(3));
        CHECK(b.hi.z == Approx(5));
    }
    SECTION("a spheroid turned by a clone Rx 90") {
        const auto d =
            parse("!{\n#define\ng s\nv 0 0 0\nv 0 0 4\nspheroid 1 2 1\n!}\nclone 0 0 0 Rx 90 s\n");
        const auto b = compute_scene_stats(d).bounds;
        // the tip (0,0,4) goes to (0,-4,0)
        CHECK(b.lo.x == Approx(-1));
        CHECK(b.lo.y == Approx(-4));
        CHECK(b.hi.y == Approx(0).margin(1e-12));
        CHECK(b.lo.z == Approx(-1));
        CHECK(b.hi.z == Approx(1));
    }
    SECTION("cylinder, sphere; planes leave the bounds open") {
        const auto s = compute_scene_stats(
            parse("v 0 0 0\nv 0 0 2\ncyl 1 2 1\nv 5 0 0\nsph -1 0.5\nplane 2 1\n"));
        CHECK(s.bounds.lo == Vec3d{-1, -1, -0.5});
        CHECK(s.bounds.hi == Vec3d{5.5, 1, 2});
        CHECK(s.unbounded);
        CHECK(s.rendered["planes"] == 1);
    }
    SECTION("#define groups that are never cloned add nothing") {
        const auto s = compute_scene_stats(parse("!{\n#define\nv 0 0 0\nsph 1 1\n!}\n"));
        CHECK(s.rendered.total() == 0);
        CHECK(s.bounds.empty());
        CHECK(s.total_area == 0);
    }
}

TEST_CASE("stats: areas by material and description memory", "[stats]") {
    const auto d = parse(
        "v 0 0 0\nv 2 0 0\nv 0 2 0\nusemtl TRANSPARENT\nf 1 2 3\nusemtl WHITE\nf 1 2 3\nf 1 2 3\n",
        false);
    const SceneStats s = compute_scene_stats(d);
    REQUIRE(s.materials.size() == 2);
    CHECK(material_area(s, "WHITE") == Approx(4));
    CHECK(material_area(s, "TRANSPARENT") == Approx(2));
    CHECK(s.total_area == Approx(6));
    // at least the vertices and triangles themselves
    CHECK(s.memory_bytes >= 3 * sizeof(Vec3d) + 3 * sizeof(TriangleDesc));
    CHECK(s.memory_bytes < 100000);
}

namespace {

/// An ESRI ASCII grid of z(x, y) at the pixel centres (lower-left corner (xll, yll), square
/// pixels, the northern row first); NaN heights are written as nodata.
std::string asc(int nx, int ny, double xll, double yll, double cell,
                const std::function<double(double, double)>& z) {
    std::ostringstream o;
    o.precision(17);
    o << "ncols " << nx << "\nnrows " << ny << "\nxllcorner " << xll << "\nyllcorner " << yll
      << "\ncellsize " << cell << "\nNODATA_value -9999\n";
    for (int r = 0; r < ny; ++r) {
        for (int i = 0; i < nx; ++i) {
            const double h = z(xll + (i + 0.5) * cell, yll + (ny - r - 0.5) * cell);
            o << (i ? " " : "") << (std::isnan(h) ? -9999.0 : h);
        }
        o << "\n";
    }
    return o.str();
}

/// The grid as GDAL's reader gives it (io::read_dem_raster: the north-west outer corner,
/// dy < 0, heights as floats, nodata NaN); these tests link no GDAL.
DemRaster read_asc(const std::string& path) {
    std::ifstream in(path);
    std::string key;
    double xll = 0, yll = 0, cell = 1, nodata = -9999;
    DemRaster r;
    for (int k = 0; k < 6; ++k) {
        in >> key;
        if (key == "ncols") in >> r.cols;
        else if (key == "nrows") in >> r.rows;
        else if (key == "xllcorner") in >> xll;
        else if (key == "yllcorner") in >> yll;
        else if (key == "cellsize") in >> cell;
        else if (key == "NODATA_value") in >> nodata;
    }
    r.x0 = xll, r.y0 = yll + r.rows * cell, r.dx = cell, r.dy = -cell;
    double h;
    while (in >> h) r.heights.push_back(h == nodata ? std::numeric_limits<float>::quiet_NaN() : float(h));
    REQUIRE(r.heights.size() == std::size_t(r.cols) * std::size_t(r.rows));
    r.georeferenced = true;
    return r;
}

SceneStats dem_stats(const TempDir& dir, const std::string& scene, bool with_reader = true) {
    ReadOptions ro;
    ro.require_materials = false;
    const SceneDescription d = read_scene(dir.write("s.obj", scene), ro);
    SceneStatsOptions o;
    if (with_reader) o.load_dem = [](const DemDesc& dem) { return read_asc(dem.filename); };
    return compute_scene_stats(d, o);
}

}  // namespace

TEST_CASE("stats: a DEM's bounds and area come from its raster when a reader is given", "[stats][dem]") {
    TempDir dir;
    // 11 x 6 pixels of 2 m from (100, 200): the surface spans the pixel centres, 20 x 10 m
    const int nx = 11, ny = 6;
    const double cell = 2, lo_x = 101, hi_x = 121, lo_y = 201, hi_y = 211, flat_area = 20 * 10;
    SECTION("flat") {
        dir.write("g.asc", asc(nx, ny, 100, 200, cell, [](double, double) { return 3.0; }));
        const SceneStats s = dem_stats(dir, "usemtl soil\ndem -filename g.asc\n");
        CHECK(s.bounds.lo == Vec3d{lo_x, lo_y, 3});
        CHECK(s.bounds.hi == Vec3d{hi_x, hi_y, 3});
        CHECK(material_area(s, "soil") == Approx(flat_area).epsilon(1e-14));
        CHECK(s.total_area == Approx(flat_area).epsilon(1e-14));
        CHECK(s.rendered["dems"] == 1);
        CHECK(s.notes.empty());
    }
    SECTION("a tilted plane z = 10 + a x + b y: area sqrt(1 + a^2 + b^2) times its footprint") {
        const double a = 0.25, b = -0.125;  // binary fractions: the float heights are exact
        dir.write("g.asc", asc(nx, ny, 100, 200, cell, [&](double x, double y) { return 10 + a * x + b * y; }));
        const SceneStats s = dem_stats(dir, "usemtl soil\ndem -filename g.asc\n");
        CHECK(s.bounds.lo.x == lo_x);
        CHECK(s.bounds.hi.y == hi_y);
        CHECK(s.bounds.lo.z == Approx(10 + a * lo_x + b * hi_y).epsilon(1e-12));
        CHECK(s.bounds.hi.z == Approx(10 + a * hi_x + b * lo_y).epsilon(1e-12));
        CHECK(material_area(s, "soil") == Approx(flat_area * std::sqrt(1 + a * a + b * b)).epsilon(1e-12));
    }
    SECTION("placed by -origin and -v, then scaled by 3 and turned by a clone: areas x 9") {
        dir.write("g.asc", asc(nx, ny, 100, 200, cell, [](double x, double) { return 0.5 * x; }));
        const std::string dem = "dem -filename g.asc -origin 0 0 5 -v 2\n";
        const double slope = 2 * 0.5;  // -v 2 of heights 0.5 x: z = 5 + (x + 100)
        const double area = flat_area * std::sqrt(1 + slope * slope);
        const SceneStats s = dem_stats(dir, "usemtl soil\n" + dem);
        // the south-west outer corner moves to (0, 0): pixel centres from (1, 1) to (21, 11)
        CHECK(s.bounds.lo.x == Approx(1));
        CHECK(s.bounds.hi.y == Approx(11));
        CHECK(s.bounds.lo.z == Approx(5 + 2 * 0.5 * 101));
        CHECK(s.bounds.hi.z == Approx(5 + 2 * 0.5 * 121));
        CHECK(s.total_area == Approx(area).epsilon(1e-12));
        const SceneStats c = dem_stats(
            dir, "!{\n#define\ng d\nusemtl soil\n" + dem + "!}\n!{\ntransformation_matrix scale 3\nclone 0 0 0 Rz 90 d\n!}\n");
        CHECK(c.rendered["dems"] == 1);
        CHECK(c.total_area == Approx(9 * area).epsilon(1e-12));
        CHECK(c.bounds.lo.x == Approx(-3 * 11));  // Rz 90: x = -y
        CHECK(c.bounds.hi.y == Approx(3 * 21));
    }
    SECTION("nodata: the cells around a hole are missing, unless -fill gives it a height") {
        dir.write("g.asc", asc(nx, ny, 100, 200, cell, [](double x, double y) {
                      return x == 111 && y == 205 ? std::numeric_limits<double>::quiet_NaN() : 3.0;
                  }));
        CHECK(dem_stats(dir, "usemtl soil\ndem -filename g.asc\n").total_area ==
              Approx(flat_area - 4 * cell * cell).epsilon(1e-14));
        CHECK(dem_stats(dir, "usemtl soil\ndem -filename g.asc -fill 3\n").total_area ==
              Approx(flat_area).epsilon(1e-14));
    }
    SECTION("without a reader: the (origin, extent) rectangle, no area, and a note") {
        dir.write("g.asc", asc(nx, ny, 100, 200, cell, [](double, double) { return 3.0; }));
        const SceneStats s = dem_stats(dir, "usemtl soil\ndem -filename g.asc -origin 1 2 3 -extent 4 5\n", false);
        CHECK(s.bounds.lo == Vec3d{1, 2, 3});
        CHECK(s.bounds.hi == Vec3d{5, 7, 3});
        CHECK(s.total_area == 0);
        REQUIRE(s.notes.size() == 1);
        CHECK(s.notes[0].find("DEM areas are not included") == 0);
    }
}

TEST_CASE("stats: count kinds by key, in table order", "[stats]") {
    std::vector<std::string> keys;
    for (const CountKind& k : count_kinds()) keys.push_back(k.key);
    CHECK(keys == std::vector<std::string>{"triangles", "discs", "spheres", "cylinders", "closed_cylinders",
                                           "ellipsoids", "spheroids", "planes", "dems"});
    const SceneStats s = compute_scene_stats(parse("v 0 0 0\nv 0 0 1\ncyl 1 2 1\nccyl 1 2 1\nccyl 1 2 2\n"));
    CHECK(s.stored["cylinders"] == 1);
    CHECK(s.stored["closed_cylinders"] == 2);
    CHECK(s.rendered.total() == 3);
    CHECK_THROWS_AS(s.stored["cones"], std::out_of_range);
}
