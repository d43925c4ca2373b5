// Scene statistics: counts through nested clones, exact areas and bounds under transforms.
// Expected values come from closed forms or from quadratures written here, independent of the
// library's methods (Carlson integrals, singular values, trapezoid rule).
#include <cmath>
#include <string>

#include "ararat/core/math.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::parse;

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
    CHECK(s.stored.triangles == 2);
    CHECK(s.stored.discs == 1);
    CHECK(s.clones == 5);
    CHECK(s.definition_groups == 2);
    CHECK(s.rendered.triangles == 2 * 3 * 2);
    CHECK(s.rendered.discs == 2);
    CHECK(s.rendered.spheres == 1);
    CHECK(s.instanced_clones == 2 + 2 * 3);
    // the same with the exact traversal disabled: per-group reuse gives the same counts
    const SceneStats m = compute_scene_stats(d, 0);
    CHECK(m.rendered.triangles == 12);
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
        CHECK(s.rendered.planes == 1);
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
