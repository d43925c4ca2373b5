// The path tracer against exact answers (docs/validation.md) on a brute-force geometry, so
// these tests exercise only the integrator: Lambertian plane BRF = rho (exactly, every view and
// sun angle), HDRF = rho under an isotropic sky, albedo = rho, and the white furnace (albedo 1,
// HDRF 1) in a periodic disc canopy with conservative leaves.
#include <cmath>

#include "ararat/integrator/periodic.hpp"
#include "ararat/integrator/render.hpp"
#include "ararat/io/scene_description.hpp"
#include "ararat/scene/synthetic.hpp"
#include "catch.hpp"
#include "unit/test_integrator_util.hpp"

using namespace ararat;

namespace {

Tabulated constant(double v) { return Tabulated{{500.0}, {v}}; }

struct Fixture {
    WavebandSet bands = WavebandSet::impulses({650, 860});
    MaterialTable mats{bands};
    Sun sun;
    IsotropicSky sky;
    SpectralSetup spec() const { return {&bands, &sun, &sky}; }
};

TargetArea target_for(double half, double z_top) { return {-half, -half, half, half, 0.0, z_top}; }

}  // namespace

TEST_CASE("Lambertian plane: BRF = rho exactly at every view and sun angle", "[integrator]") {
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", Tabulated{{650, 860}, {0.2, 0.45}}, {}, -1, "test");
    test::BruteGeometry g;
    g.ground_material = soil;
    for (double sza : {0.0, 30.0, 60.0, 85.0}) {
        f.sun = Sun::from_angles(sza, 120.0, 0.0, constant(1.7));
        PathTracer<test::BruteGeometry> pt(g, f.mats, f.sun, IntegratorSettings{1, 1}, false);
        const auto views = view_grid({0, 20, 45, 70, 85}, {0, 90, 300});
        RenderCounts counts;
        const auto r = render_brf(pt, f.spec(), views, target_for(10, 1), 0, 2000, 7, 4, serial_for, counts);
        for (std::size_t v = 0; v < views.size(); ++v) {
            CHECK(r[v].total(0).mean == Approx(0.2).epsilon(1e-5));
            CHECK(r[v].total(1).mean == Approx(0.45).epsilon(1e-5));
            CHECK(r[v].total(1).stderr_mean() < 1e-6);
            CHECK(r[v].uncollided(1).mean == Approx(0.45).epsilon(1e-5));
            CHECK(r[v].collided(1).mean == 0.0);
            CHECK(r[v].order(1, 1).mean == Approx(0.45).epsilon(1e-5));
        }
    }
}

TEST_CASE("Lambertian plane under sun and isotropic sky: HDRF = rho", "[integrator]") {
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", Tabulated{{650, 860}, {0.3, 0.6}}, {}, -1, "test");
    test::BruteGeometry g;
    g.ground_material = soil;
    f.sun = Sun::from_angles(40.0, 0.0, 0.0, constant(1.0));
    f.sky.radiance = constant(0.1);
    // A plane scatters once, so every max_order (0 = unlimited) must give the same answer: the
    // sky light that leaves after the last kept scattering is part of that order.
    for (const int max_order : {0, 1, 3}) {
        INFO("max_order " << max_order);
        PathTracer<test::BruteGeometry> pt(g, f.mats, f.sun, IntegratorSettings{max_order, 1}, true);
        RenderCounts counts;
        const auto r = render_brf(pt, f.spec(), view_grid({0, 50}, {90}), target_for(5, 1), 0, 20000, 3, 4,
                                  serial_for, counts);
        for (const auto& v : r) {
            // Cosine sampling of a Lambertian plane under an isotropic sky is a zero-variance
            // estimator (every escaped ray carries rho L), so the answer is exact here too.
            CHECK(v.total(0).mean == Approx(0.3).epsilon(1e-5));
            CHECK(v.total(1).mean == Approx(0.6).epsilon(1e-5));
            CHECK(v.total(1).stderr_mean() < 1e-6);
        }
    }
}

TEST_CASE("Lambertian plane albedo = rho (directional-hemispherical)", "[integrator]") {
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", Tabulated{{650, 860}, {0.25, 0.5}}, {}, -1, "test");
    test::BruteGeometry g;
    g.ground_material = soil;
    f.sun = Sun::from_angles(30.0, 10.0, 0.0, constant(1.0));
    PathTracer<test::BruteGeometry> pt(g, f.mats, f.sun, IntegratorSettings{0, 1}, false);
    RenderCounts counts;
    const auto a = render_albedo(pt, f.spec(), target_for(5, 1), 4096, 5, 4, serial_for, counts);
    CHECK(a.total(0).mean == Approx(0.25).epsilon(1e-5));
    CHECK(a.total(1).mean == Approx(0.5).epsilon(1e-5));
}

namespace {
/// A 2 x 2 m periodic tile of discs (r 0.1, LAI 2, 0.2..1 m) over a ground plane z = 0.
test::BruteGeometry furnace_canopy(std::uint32_t soil, std::uint32_t leaf) {
    io::SceneDescription d;
    synthetic::CanopyParams p;
    p.tile_x = p.tile_y = 2.0;
    p.leaf_radius = 0.1;
    p.lai = 2.0;
    p.z_bottom = 0.2;
    p.z_top = 1.0;
    p.ground = false;
    synthetic::add_poisson_canopy(d, p);
    test::BruteGeometry g;
    g.ground_material = soil;
    for (const auto& k : d.discs) g.discs.push_back({d.vertices[k.centre], normalize(d.vertices[k.normal]), k.radius, leaf});
    return g;
}
}  // namespace

TEST_CASE("white furnace: conservative periodic canopy has albedo 1 and HDRF 1", "[integrator]") {
    // Leaves rho + tau = 1 over a white soil in a periodic tile absorb nothing (docs/validation.md).
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", constant(1.0), {}, -1, "test");
    const std::uint32_t leaf = f.mats.add_lambertian("leaf", constant(0.55), constant(0.45), -1, "test");
    const test::BruteGeometry g = furnace_canopy(soil, leaf);
    const Bbox3<Real> b = g.finite_bounds();
    const Tile tile{0, 0, 2, 2, 0, b.hi.z};
    PeriodicGeometry<test::BruteGeometry> pg(g, tile);
    const TargetArea target{0, 0, 2, 2, 0, double(b.hi.z)};

    SECTION("albedo under the sun alone") {
        f.sun = Sun::from_angles(35.0, 0.0, 0.0, constant(1.0));
        PathTracer<PeriodicGeometry<test::BruteGeometry>> pt(pg, f.mats, f.sun, IntegratorSettings{0, 1}, false);
        RenderCounts counts;
        const auto a = render_albedo(pt, f.spec(), target, 6000, 11, 6, serial_for, counts);
        INFO("albedo " << a.total(0).mean << " +- " << a.total(0).stderr_mean());
        CHECK(a.total(0).stderr_mean() > 0);
        CHECK(std::abs(a.total(0).mean - 1.0) < 4 * a.total(0).stderr_mean());
        CHECK(a.multiple(0).mean > 0.05);  // the canopy really scatters many orders
        CHECK(counts.counters.depth_limited == 0);
    }
    SECTION("HDRF under an isotropic sky alone, several views") {
        f.sun = Sun::from_angles(0.0, 0.0, 0.0, constant(0.0));
        f.sky.radiance = constant(1.0);
        PathTracer<PeriodicGeometry<test::BruteGeometry>> pt(pg, f.mats, f.sun, IntegratorSettings{0, 1}, true);
        RenderCounts counts;
        const auto r = render_brf(pt, f.spec(), view_grid({0, 60}, {45}), target, 0, 3000, 13, 6, serial_for,
                                  counts);
        for (const auto& v : r) {
            INFO("hdrf " << v.total(0).mean << " +- " << v.total(0).stderr_mean());
            CHECK(std::abs(v.total(0).mean - 1.0) < 4 * v.total(0).stderr_mean() + 1e-6);
        }
    }
}

namespace {
/// A strongly non-uniform sky: bright circumsolar-like patch plus a dark sector, 2 bands.
SkyMap test_sky_map() {
    const int nt = 9, np = 36;
    std::vector<float> v(std::size_t(nt * np * 2));
    for (int i = 0; i < nt; ++i)
        for (int j = 0; j < np; ++j) {
            const float base = 0.2f + 0.1f * float(i);           // brighter towards the horizon
            const float patch = (i == 3 && j >= 4 && j < 8) ? 20.f : 0.f;
            const float dark = (j >= 20 && j < 26) ? 0.f : 1.f;  // a black azimuth sector
            v[std::size_t((i * np + j) * 2)] = (base + patch) * dark;
            v[std::size_t((i * np + j) * 2 + 1)] = 0.5f * (base + patch) * dark;
        }
    return SkyMap(nt, np, 2, v, "test");
}
}  // namespace

TEST_CASE("sky map: sampling density matches pdf() and integrates to one", "[integrator]") {
    const SkyMap sky = test_sky_map();
    RngStream rng(3, 0, 0, 0);
    // E[1/pdf] over samples = solid angle of the non-black support; E[L cos / pdf] = E_diffuse.
    const int n = 400000;
    double e0 = 0, e0sq = 0;
    for (int i = 0; i < n; ++i) {
        float pdf = 0;
        const Vec3r w = sky.sample(rng.next_float(), rng.next_float(), pdf);
        REQUIRE(w.z > 0);
        REQUIRE(pdf == Approx(sky.pdf(w)).epsilon(1e-3));
        SpectralBundle l(2, 0.f);
        sky.eval(w, l);
        const double x = double(l[0]) * double(w.z) / double(pdf);
        e0 += x;
        e0sq += x * x;
    }
    const double mean = e0 / n, se = std::sqrt((e0sq / n - mean * mean) / n);
    CHECK(std::abs(mean - sky.irradiance(0)) < 4 * se + 1e-9);
}

TEST_CASE("Lambertian plane under a non-uniform sky map: HDRF = rho", "[integrator]") {
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", Tabulated{{650, 860}, {0.3, 0.6}}, {}, -1, "test");
    test::BruteGeometry g;
    g.ground_material = soil;
    const SkyMap sky = test_sky_map();
    f.sun = Sun::from_angles(40.0, 0.0, 0.0, constant(1.0));
    // Any max_order: the plane scatters once; sky-map sampling and cosine sampling of the last
    // kept scattering are combined by MIS, so both must be there at the last order too.
    for (const int max_order : {0, 1, 2}) {
        INFO("max_order " << max_order);
        PathTracer<test::BruteGeometry> pt(g, f.mats, f.sun, IntegratorSettings{max_order, 1}, false, &sky);
        SpectralSetup spec = f.spec();
        spec.sky_map = &sky;
        RenderCounts counts;
        const auto r = render_brf(pt, spec, view_grid({0, 50}, {90}), target_for(5, 1), 0, 40000, 3, 4,
                                  serial_for, counts);
        for (const auto& v : r) {
            INFO("hdrf " << v.total(0).mean << " +- " << v.total(0).stderr_mean());
            CHECK(v.total(0).stderr_mean() > 0);
            CHECK(std::abs(v.total(0).mean - 0.3) < 4 * v.total(0).stderr_mean());
            CHECK(std::abs(v.total(1).mean - 0.6) < 4 * v.total(1).stderr_mean());
            CHECK(v.total(0).stderr_mean() < 0.01);
        }
    }
}

TEST_CASE("white furnace under a non-uniform sky map: albedo 1", "[integrator]") {
    Fixture f;
    const std::uint32_t soil = f.mats.add_lambertian("soil", constant(1.0), {}, -1, "test");
    const std::uint32_t leaf = f.mats.add_lambertian("leaf", constant(0.6), constant(0.4), -1, "test");
    const test::BruteGeometry g = furnace_canopy(soil, leaf);
    const Bbox3<Real> b = g.finite_bounds();
    PeriodicGeometry<test::BruteGeometry> pg(g, Tile{0, 0, 2, 2, 0, b.hi.z});
    const SkyMap sky = test_sky_map();
    f.sun = Sun::from_angles(0.0, 0.0, 0.0, constant(0.0));
    PathTracer<PeriodicGeometry<test::BruteGeometry>> pt(pg, f.mats, f.sun, IntegratorSettings{0, 1}, false, &sky);
    SpectralSetup spec = f.spec();
    spec.sky_map = &sky;
    RenderCounts counts;
    const auto a = render_albedo(pt, spec, TargetArea{0, 0, 2, 2, 0, double(b.hi.z)}, 4000, 17, 6, serial_for, counts);
    INFO("albedo " << a.total(0).mean << " +- " << a.total(0).stderr_mean());
    CHECK(std::abs(a.total(0).mean - 1.0) < 4 * a.total(0).stderr_mean());
    CHECK(std::abs(a.total(1).mean - 1.0) < 4 * a.total(1).stderr_mean());
}
