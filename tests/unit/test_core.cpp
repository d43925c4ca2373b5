// Unit tests of ararat/core: vectors, boxes, rays, frames, transforms, errors, spectra, random
// streams and permutations; and the sun and material-table pieces the integrator relies on.
#include <cmath>
#include <limits>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/frame.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/illumination/sun.hpp"
#include "ararat/materials/material_table.hpp"
#include "catch.hpp"

using namespace ararat;

TEST_CASE("vec: products and direction convention", "[core]") {
    const Vec3d a{1, 2, 3}, b{4, 5, 6};
    CHECK(dot(a, b) == 32);
    CHECK(cross(a, b) == Vec3d{-3, 6, -3});
    CHECK(cross(Vec3d{1, 0, 0}, Vec3d{0, 1, 0}) == Vec3d{0, 0, 1});
    CHECK(max_dimension(Vec3d{1, 7, 3}) == 1);
    // docs/physics.md: azimuth clockwise from north (+y); east (+x) is azimuth 90.
    const Vec3d east = direction_from_angles(radians(90), radians(90));
    CHECK(east.x == Approx(1.0));
    CHECK(std::abs(east.y) < 1e-15);
    const Vec3d north = direction_from_angles(radians(30), 0.0);
    CHECK(north.y == Approx(0.5));
    CHECK(north.z == Approx(std::sqrt(3.0) / 2));
}

TEST_CASE("bbox: empty, extend, area", "[core]") {
    Bbox3<double> b;
    CHECK(b.empty());
    CHECK(b.half_area() == 0);
    b.extend(Vec3d{0, 0, 0}).extend(Vec3d{1, 2, 3});
    CHECK(!b.empty());
    CHECK(b.area() == 2 * (2 + 6 + 3));
    CHECK(b.contains(Vec3d{0.5, 1, 1}));
    CHECK(!b.contains(Vec3d{1.5, 1, 1}));
}

TEST_CASE("conservative float boxes contain the double box", "[core]") {
    const Bbox3<double> b{{0.1, -1e-9, 5e5 + 0.3}, {0.2, 1e-9, 5e5 + 0.7}};
    const Bbox3<float> f = conservative_float_box(b);
    for (int i = 0; i < 3; ++i) {
        CHECK(double(f.lo[i]) <= b.lo[i]);
        CHECK(double(f.hi[i]) >= b.hi[i]);
    }
}

TEST_CASE("ray-box slab test is robust (axis-parallel rays, origin on faces, 0*inf)", "[core]") {
    const Bbox3<float> box{{0, 0, 0}, {1, 1, 1}};
    float t = 0;
    // along +x through the middle
    Ray r{{-1, 0.5f, 0.5f}, {1, 0, 0}, 0, kInf<float>};
    REQUIRE(intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t));
    CHECK(t == Approx(1.0f));
    // parallel to x, outside in y: a miss, no NaN
    r = {{-1, 2, 0.5f}, {1, 0, 0}, 0, kInf<float>};
    CHECK(!intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t));
    // parallel to x with the origin exactly on the face y = 0: (0 - 0) * inf = NaN must not
    // reject (conservative: a ray in a face plane counts as touching the box)
    r = {{-1, 0, 0.5f}, {1, 0, 0}, 0, kInf<float>};
    CHECK(intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t));
    // negative zero direction components
    r = {{0.5f, 0.5f, 3}, {-0.f, -0.f, -1}, 0, kInf<float>};
    REQUIRE(intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t));
    CHECK(t == Approx(2.0f));
    // t_max before the box
    CHECK(!intersect_box(box, r, RayPrecomp<float>(r), 1.5f, t));
    // origin inside: entry distance is t_min
    r = {{0.5f, 0.5f, 0.5f}, {0.3f, -0.2f, 0.9f}, 0, kInf<float>};
    REQUIRE(intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t));
    CHECK(t == 0.0f);
}

TEST_CASE("slab test never loses a grazing hit on a thin box", "[core]") {
    // A flat box (zero thickness in z) hit at grazing elevations down to 1e-4 rad, each ray
    // aimed at a point inside the box from 10 units away: every one must be found.
    const Bbox3<float> box{{0, 0, 0}, {1, 1, 0}};
    int misses = 0;
    for (int i = 1; i < 1000; ++i) {
        const double elev = 1e-4 * std::pow(1.01, i % 500);
        const Vec3d target{double(i) / 1000.0, 0.5, 0.0};
        const Vec3d dir{std::cos(elev), 0.0, -std::sin(elev)};
        const Vec3d org = target - dir * 10.0;
        Ray r{Vec3f(org), Vec3f(dir), 0, kInf<float>};
        float t;
        if (!intersect_box(box, r, RayPrecomp<float>(r), r.t_max, t)) ++misses;
    }
    CHECK(misses == 0);
}

TEST_CASE("frame: orthonormal and right-handed for any normal", "[core]") {
    for (const Vec3d n : {Vec3d{0, 0, 1}, Vec3d{0, 0, -1}, normalize(Vec3d{1, 2, 3}),
                          normalize(Vec3d{1e-9, 0, -1}), Vec3d{1, 0, 0}}) {
        const Frame<double> f = Frame<double>::from_normal(n);
        CHECK(std::abs(dot(f.s, f.t)) < 1e-12);
        CHECK(std::abs(dot(f.s, f.n)) < 1e-12);
        CHECK(std::abs(length(f.s) - 1) < 1e-12);
        CHECK(std::abs(length(f.t) - 1) < 1e-12);
        CHECK(length(cross(f.s, f.t) - f.n) < 1e-12);
        const Vec3d v{0.3, -0.4, 0.5};
        CHECK(length(f.to_world(f.to_local(v)) - v) < 1e-12);
    }
}

TEST_CASE("transform: rotations, composition, inverse, boxes", "[core]") {
    const Transform rz = Transform::rotate_axis(2, 90);
    const Vec3d p = rz.apply_point({1, 0, 0});
    CHECK(std::abs(p.x) < 1e-15);
    CHECK(p.y == Approx(1.0));
    // clone semantics: rotations in the order written, then translation
    const Transform m = Transform::translate({3, 0, 0}) * Transform::rotate_axis(2, 90) *
                        Transform::rotate_axis(0, 90);
    const Vec3d q = m.apply_point({0, 1, 0});  // Rx 90: (0,1,0)->(0,0,1); Rz: unchanged; +3x
    CHECK(q.x == Approx(3.0));
    CHECK(std::abs(q.y) < 1e-12);
    CHECK(q.z == Approx(1.0));
    const Transform inv = m.inverse();
    const Vec3d back = inv.apply_point(q);
    CHECK(length(back - Vec3d{0, 1, 0}) < 1e-12);
    CHECK(m.determinant() == Approx(1.0));
    // normals: under a non-uniform scale the normal stays perpendicular to the surface
    const Transform s = Transform::scale({2, 1, 1});
    const Vec3d tangent = s.apply_vector(normalize(Vec3d{1, -1, 0}));
    const Vec3d normal = s.apply_normal(normalize(Vec3d{1, 1, 0}));
    CHECK(std::abs(dot(tangent, normal)) < 1e-12);
    // box of a rotated unit cube
    const Bbox3<double> b = Transform::rotate_axis(2, 45).apply_box({{-1, -1, 0}, {1, 1, 1}});
    CHECK(b.hi.x == Approx(std::sqrt(2.0)));
    CHECK(b.lo.y == Approx(-std::sqrt(2.0)));
    CHECK(b.hi.z == Approx(1.0));
    // float copy agrees
    const Affine3<float> af(m);
    const Vec3f qf = af.point({0, 1, 0});
    CHECK(qf.x == Approx(3.0f));
}

TEST_CASE("errors carry file:line", "[core]") {
    const ParseError e("scene.obj", 12, "unknown keyword 'foo'");
    CHECK(std::string(e.what()) == "scene.obj:12: unknown keyword 'foo'");
    CHECK(e.line() == 12);
    CHECK(std::string(IoError("a.matlib", 0, "cannot open").what()) == "a.matlib: cannot open");
    CHECK(std::string(Error("plain").what()) == "plain");
}

TEST_CASE("spectra: linear interpolation, constant beyond the ends", "[core]") {
    const Tabulated t{{400, 500, 700}, {0.1, 0.3, 0.7}};
    CHECK(t(450) == Approx(0.2));
    CHECK(t(600) == Approx(0.5));
    CHECK(t(300) == 0.1);
    CHECK(t(900) == 0.7);
    CHECK(t(500) == Approx(0.3));
}

TEST_CASE("spectral bundle: per-band arithmetic touches only N bands", "[core]") {
    SpectralBundle a(3, 0.5f), b(3, 2.0f);
    b[2] = 4.0f;
    const SpectralBundle c = a * b;
    CHECK(c.size() == 3);
    CHECK(c[0] == 1.0f);
    CHECK(c[2] == 2.0f);
    // (entries past size() are never initialised, by design: nothing may be read there)
    CHECK(c.max_value() == 2.0f);
    CHECK(SpectralBundle(2, 0.f).is_black());
}

TEST_CASE("RSR stratified wavelength sampling reproduces the response", "[core]") {
    Waveband b;
    b.name = "tri";
    b.rsr = {{600, 650, 700}, {0, 1, 0}};  // triangle: mean 650, variance 50^2/6
    b.finalize("test");
    CHECK(b.centre_nm == Approx(650));
    double sum = 0, sum2 = 0;
    const int n = 4000;
    for (int i = 0; i < n; ++i) {
        const double w = b.sample_wavelength(std::size_t(i), n, 0.5);
        CHECK(w >= 600);
        CHECK(w <= 700);
        sum += w;
        sum2 += w * w;
    }
    const double mean = sum / n, var = sum2 / n - mean * mean;
    CHECK(mean == Approx(650).margin(0.01));
    CHECK(var == Approx(2500.0 / 6).epsilon(1e-3));
    Waveband bad;
    bad.rsr = {{600, 500}, {1, 1}};
    CHECK_THROWS_AS(bad.finalize("x.csv"), JobError);
}

TEST_CASE("running statistics: Welford and merge agree with two-pass", "[core]") {
    RunningStat a, b, all;
    double xs[] = {1e8 + 1, 1e8 + 2, 1e8 + 4, 1e8 + 8, 1e8 + 16, 1e8 + 32};
    for (int i = 0; i < 6; ++i) {
        (i < 2 ? a : b).add(xs[i]);
        all.add(xs[i]);
    }
    a.merge(b);
    double mean = 0;
    for (double x : xs) mean += x / 6;
    double var = 0;
    for (double x : xs) var += (x - mean) * (x - mean) / 5;
    CHECK(a.n == 6);
    CHECK(a.mean == Approx(mean));
    CHECK(a.variance() == Approx(var).epsilon(1e-9));
    CHECK(all.variance() == Approx(var).epsilon(1e-9));
}

TEST_CASE("rng: 64-bit sample indices give distinct streams; permute_index is a bijection", "[core]") {
    RngStream a(3, 7, 5, 0), b(3, 7, 5 + (std::uint64_t(1) << 32), 0), c(3, 7, 5, 1);
    const std::uint32_t x = a.next_u32(), y = b.next_u32(), z = c.next_u32();
    CHECK(x != y);
    CHECK(x != z);
    for (std::uint64_t n : {1ull, 2ull, 3ull, 7ull, 64ull, 1000ull, 4097ull}) {
        std::vector<int> seen(n, 0);
        for (std::uint64_t i = 0; i < n; ++i) {
            const std::uint64_t p = permute_index(i, n, 12345);
            REQUIRE(p < n);
            ++seen[p];
        }
        for (int k : seen) CHECK(k == 1);
    }
    // different keys give different orders
    int same = 0;
    for (std::uint64_t i = 0; i < 1000; ++i) same += permute_index(i, 1000, 1) == permute_index(i, 1000, 2);
    CHECK(same < 20);
}

TEST_CASE("sun: disc sample weight and horizon-clipped horizontal irradiance", "[core]") {
    const double alpha = 10.0;
    const Sun up = Sun::from_angles(30, 0, alpha, {});
    CHECK(up.sample_weight() == Approx(2 / (1 + std::cos(radians(alpha)))));
    CHECK(up.horizontal_factor() == Approx(std::cos(radians(30.0))).epsilon(1e-12));  // all above
    CHECK(Sun::from_angles(30, 0, 0, {}).horizontal_factor() == Approx(std::cos(radians(30.0))));
    // partly below the horizon: brute-force midpoint quadrature over the cone
    for (double zen : {85.0, 89.0, 89.9}) {
        const Sun s = Sun::from_angles(zen, 40, alpha, {});
        const double ca = std::cos(radians(alpha)), sa = std::sin(radians(alpha));
        const int nm = 2000, np = 2000;
        double sum = 0;
        for (int i = 0; i < nm; ++i) {
            const double mu = ca + (1 - ca) * (i + 0.5) / nm, st = std::sqrt(1 - mu * mu);
            for (int j = 0; j < np; ++j) {
                const double ph = 2 * kPi * (j + 0.5) / np;
                const Vec3d d = s.frame.to_world(Vec3d{st * std::cos(ph), st * std::sin(ph), mu});
                sum += std::max(0.0, d.z);
            }
        }
        const double brute = sum * (1 - ca) / nm * (2 * kPi / np) / (kPi * sa * sa);
        INFO("zenith " << zen);
        CHECK(s.horizontal_factor() == Approx(brute).epsilon(1e-5));
        CHECK(s.horizontal_factor() < 1.01 * std::max(brute, 0.0) + 1e-12);
    }
    CHECK(Sun::from_angles(89.9, 0, alpha, {}).horizontal_factor() > std::cos(radians(89.9)));  // disc reaches up
}

TEST_CASE("materials: P_T is finite for a material black at the band centres only", "[core]") {
    // RSR band on [600, 700], centre 650: rho and tau are zero at 650 nm but not elsewhere
    WavebandSet bands;
    Waveband w;
    w.name = "b";
    w.rsr.x = {600, 700};
    w.rsr.y = {1, 1};
    w.centre_nm = 650;
    bands.bands.push_back(w);
    MaterialTable t(bands);
    Tabulated rho{{600, 650, 700}, {0.4, 0.0, 0.4}}, tau{{600, 650, 700}, {0.2, 0.0, 0.2}};
    const std::uint32_t m = t.add_lambertian("v", rho, tau, -1, "m.matlib:1");
    const float pt = t.entry(m).p_transmit;
    CHECK(std::isfinite(pt));
    CHECK(pt == Approx(1.0 / 3.0).epsilon(1e-3));
}

