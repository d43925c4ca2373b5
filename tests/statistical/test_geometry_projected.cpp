// Monte Carlo checks of the primitives: projected areas seen by orthographic grids of random
// rays (sphere: pi r^2; disc: pi r^2 |cos theta|) and Cauchy's formula (the mean projected area
// of a convex body over isotropic directions is its surface area / 4) for ellipsoids,
// spheroids and capped cylinders. Each estimate is a hit fraction f over N independent rays
// through a square window of area W, so its standard error is W sqrt(f (1 - f) / N) exactly
// (binomial); every check is |estimate - truth| < 4 SE (two-sided p ~ 6e-5 per check).
#include <cmath>
#include <cstdio>

#include "ararat/core/frame.hpp"
#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "catch.hpp"
#include "geometry_fixtures.hpp"

using namespace ararat;
using namespace ararat::test;

namespace {

struct Estimate {
    double value, se;
};

// Rays of direction -w through uniform points of a square window of half-side `half`
// perpendicular to w, centred on `centre`. fixed_w: one direction; else isotropic w per ray.
template <class S>
Estimate projected_area(const S& s, const Vec3d& centre, double half, long n, std::uint64_t seed,
                        const Vec3d* fixed_w) {
    RngStream rng(seed, 42, 0, 0);
    long hits = 0;
    for (long i = 0; i < n; ++i) {
        const Vec3d w = fixed_w ? *fixed_w : random_unit(rng);
        const Frame<double> f = Frame<double>::from_normal(w);
        const double x = uniform(rng, -half, half), y = uniform(rng, -half, half);
        const Vec3d o = centre + f.s * x + f.t * y + w * (4 * half);
        hits += s.occluded(make_ray(o, -w));
    }
    const double W = 4 * half * half, fr = double(hits) / double(n);
    return {W * fr, W * std::sqrt(fr * (1 - fr) / double(n))};
}

void check_within(const char* what, const Estimate& e, double truth) {
    INFO(what << ": estimate " << e.value << " +- " << e.se << ", truth " << truth);
    std::printf("[geometry] %s: %.6f +- %.6f (truth %.6f, %.2f SE)\n", what, e.value, e.se, truth,
                (e.value - truth) / e.se);
    CHECK(e.se > 0);
    CHECK(std::abs(e.value - truth) < 4 * e.se);
}

}  // namespace

TEST_CASE("sphere: projected area pi r^2 from any direction", "[geometry][stat]") {
    const Sphere s{{10, -5, 2}, 0.75f};
    const double r = s.radius;
    int k = 0;
    for (const Vec3d w : {Vec3d{0, 0, 1}, normalize(Vec3d{1, 2, -0.5})}) {
        check_within("sphere projected area",
                     projected_area(s, Vec3d(s.centre), 1.1 * r, 400000, 1 + k++, &w), kPi * r * r);
    }
}

TEST_CASE("disc: projected area pi r^2 |cos theta|", "[geometry][stat]") {
    const Disc d = Disc::make({1, 2, 3}, {0.2f, -0.3f, 0.9f}, 0.6f);
    const Vec3d n = normalize(Vec3d(d.normal));
    const Frame<double> f = Frame<double>::from_normal(n);
    const double r = d.radius;
    int k = 0;
    for (double theta_deg : {0.0, 30.0, 60.0, 85.0, 120.0}) {
        const double th = radians(theta_deg);
        const Vec3d w = n * std::cos(th) + f.s * std::sin(th);
        check_within("disc projected area", projected_area(d, Vec3d(d.centre), 1.05 * r, 300000, 10 + k++, &w),
                     kPi * r * r * std::abs(std::cos(th)));
    }
}

TEST_CASE("Cauchy: mean projected area = area / 4 (ellipsoid, spheroids, capped cylinder, sphere)",
          "[geometry][stat]") {
    const long n = 1000000;
    {
        const Sphere s{{0, 0, 0}, 1.0f};
        check_within("Cauchy sphere", projected_area(s, {0, 0, 0}, 1.01, n, 20, nullptr), s.area() / 4);
    }
    {
        const Ellipsoid e{{3, -1, 2}, {0.3f, 1.2f, 0.6f}};
        check_within("Cauchy ellipsoid", projected_area(e, Vec3d(e.centre), 1.21, n, 21, nullptr), e.area() / 4);
    }
    {
        const Spheroid s{{1, 1, 1}, {2, 3, 4}, 3.0f};  // oblate, r > 1, tilted
        const Vec3d c = (Vec3d(s.base) + Vec3d(s.tip)) * 0.5;
        check_within("Cauchy oblate spheroid", projected_area(s, c, 3.01, n, 22, nullptr), s.area() / 4);
    }
    {
        const Spheroid s{{0, 0, 0}, {0.3f, -0.4f, 2.0f}, 0.25f};  // prolate
        const Vec3d c = (Vec3d(s.base) + Vec3d(s.tip)) * 0.5;
        const double h = 0.5 * length(Vec3d(s.tip) - Vec3d(s.base));
        check_within("Cauchy prolate spheroid", projected_area(s, c, 1.01 * h, n, 23, nullptr), s.area() / 4);
    }
    {
        const Cylinder cy{{0, 0, 0}, {0.4f, 0.2f, 1.0f}, 0.35f, 0, true};
        const Vec3d c = (Vec3d(cy.base) + Vec3d(cy.top)) * 0.5;
        const double R = std::hypot(0.5 * length(Vec3d(cy.top) - Vec3d(cy.base)), 0.35);
        check_within("Cauchy capped cylinder", projected_area(cy, c, 1.01 * R, n, 24, nullptr), cy.area() / 4);
    }
}
