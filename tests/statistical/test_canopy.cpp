// Poisson canopies through the whole tracer (hierarchy, periodic wrap, integrator) against
// turbid-medium answers (docs/validation.md). Expected values use the leaf normals actually
// drawn (realized G and Gamma), so finite-sample noise of the leaf angles is not mistaken for
// error; the analytic spherical / planophile / erectophile values are checked against those
// realized ones separately.
#include <cmath>

#include "canopy_util.hpp"
#include "catch.hpp"

using namespace ararat;

namespace {

Tabulated constant(double v) { return Tabulated{{500.0}, {v}}; }

struct Light {
    WavebandSet bands = WavebandSet::impulses({650});
    Sun sun;
    IsotropicSky sky;
};

/// MaterialTable in the description's index order (WHITE, TRANSPARENT built-ins first if any).
MaterialTable materials(const io::SceneDescription& d, const WavebandSet& bands, double leaf_r, double leaf_t,
                        double soil_r) {
    MaterialTable m(bands);
    for (const auto& md : d.materials) {
        if (md.name == "leaf") m.add_lambertian("leaf", constant(leaf_r), constant(leaf_t), -1, "test");
        else if (md.name == "soil") m.add_lambertian("soil", constant(soil_r), {}, -1, "test");
        else m.add_lambertian(md.name, {}, {}, -1, "test");
    }
    return m;
}

}  // namespace

TEST_CASE("Poisson canopy: hot-spot BRF of black leaves over white soil = P0(sun)", "[canopy]") {
    // BRF exactly in the sun direction = gap probability along the sun (the view ray and the
    // shadow ray coincide: also the hot-spot robustness case for secondary-ray offsets).
    synthetic::CanopyParams p;  // the render benchmark's 152,789-disc canopy: r 0.05, LAI 3, 20 x 20 m, 2 m layer
    p.z_bottom = 0.05;
    p.z_top = 2.05;
    test::Canopy c(p);
    REQUIRE(c.normals.size() == 152789);
    Light l;
    const MaterialTable m = materials(c.d, l.bands, 0.0, 0.0, 1.0);
    for (double sza : {0.0, 30.0, 55.0}) {
        l.sun = Sun::from_angles(sza, 45.0, 0.0, constant(1.0));
        const PeriodicGeometry<test::TracedScene> pg(c.scene, c.tile);
        const PathTracer<PeriodicGeometry<test::TracedScene>> pt(pg, m, l.sun, IntegratorSettings{1, 1}, false);
        RenderCounts counts;
        const std::uint64_t n = 100000;
        const auto r = render_brf(pt, {&l.bands, &l.sun, &l.sky}, {{sza, 45.0}}, c.target, 0, n, 21, 1,
                                  test::tbb_for, counts);
        const double mu = std::cos(radians(sza));
        const Vec3d w = direction_from_angles(radians(sza), radians(45.0));
        const double p0 = std::exp(-c.lai * c.G(w) / mu);
        const double p0_spherical = std::exp(-3.0 * 0.5 / mu);
        // Realization noise of a Boolean model's gap fraction over the tile (var ~ P0^2 *
        // lambda a_p / A with lambda a_p = L G / mu per unit area and a_p the projected leaf
        // area): small beside the MC error, added in quadrature.
        const double a_p = kPi * p.leaf_radius * p.leaf_radius * c.G(w) / mu;
        const double sd_real = p0 * std::sqrt(c.lai * c.G(w) / mu * a_p / (p.tile_x * p.tile_y));
        const double se = r[0].total(0).stderr_mean();
        INFO("sza " << sza << " brf " << r[0].total(0).mean << " +- " << se << " P0 " << p0 << " (spherical "
                    << p0_spherical << ") realization sd " << sd_real);
        CHECK(std::abs(r[0].total(0).mean - p0) < 4 * std::sqrt(se * se + sd_real * sd_real));
        CHECK(std::abs(p0 - p0_spherical) < 0.01 * p0_spherical);  // realized G ~ 0.5
        CHECK(r[0].collided(0).mean == 0.0);
    }
}

TEST_CASE("turbid single scattering of small-disc canopies away from the hot spot", "[canopy]") {
    const double rho = 0.45, tau = 0.4, soil = 0.2;
    for (auto angles : {synthetic::LeafAngles::spherical, synthetic::LeafAngles::planophile,
                        synthetic::LeafAngles::erectophile}) {
        synthetic::CanopyParams p;
        p.tile_x = p.tile_y = 4.0;
        p.lai = 2.0;
        p.leaf_radius = 0.01;  // r << H: hot-spot correlations ~ (L G / H) r / |s - v| ~ 0.3 %
        p.z_bottom = 0.5;
        p.z_top = 2.5;
        p.angles = angles;
        p.seed = 5 + std::uint64_t(angles);
        test::Canopy c(p);
        Light l;
        const MaterialTable m = materials(c.d, l.bands, rho, tau, soil);
        const double sza = 30.0;
        l.sun = Sun::from_angles(sza, 0.0, 0.0, constant(1.0));
        const PeriodicGeometry<test::TracedScene> pg(c.scene, c.tile);
        const PathTracer<PeriodicGeometry<test::TracedScene>> pt(pg, m, l.sun, IntegratorSettings{1, 1}, false);
        // views far from the hot spot: forward side and across
        const std::vector<ViewDirection> views{{0.0, 0.0}, {45.0, 180.0}, {60.0, 90.0}};
        RenderCounts counts;
        const auto r = render_brf(pt, {&l.bands, &l.sun, &l.sky}, views, c.target, 0, 200000, 31, 1,
                                  test::tbb_for, counts);
        const Vec3d sun_dir = l.sun.direction, w0 = -sun_dir;  // incoming propagation direction
        const double mu0 = sun_dir.z, G0 = c.G(sun_dir);
        for (std::size_t v = 0; v < views.size(); ++v) {
            const Vec3d wv = views[v].towards_sensor();
            const double muv = wv.z, Gv = c.G(wv);
            const double att = std::exp(-c.lai * (G0 / mu0 + Gv / muv));
            const double gamma = c.Gamma(w0, wv, rho, tau);
            const double expect_collided = gamma * (1 - att) / (G0 * muv + Gv * mu0);
            const double expect_uncollided = soil * att;
            const auto& col = r[v].collided(0);
            const auto& unc = r[v].uncollided(0);
            // One canopy realization: the Boolean model's covered fractions along both paths
            // fluctuate with relative variance ~ L (G0/mu0 + Gv/mu v) a / A (a <= pi r^2 the
            // projected leaf area, A the tile): added in quadrature to the MC error.
            const double rel_real = std::sqrt(c.lai * (G0 / mu0 + Gv / muv) * kPi * p.leaf_radius * p.leaf_radius /
                                              (p.tile_x * p.tile_y));
            const double sd_col = std::hypot(col.stderr_mean(), rel_real * expect_collided);
            const double sd_unc = std::hypot(unc.stderr_mean(), rel_real * expect_uncollided);
            INFO("angles " << int(angles) << " view " << views[v].zenith_deg << "/" << views[v].azimuth_deg
                           << " collided " << col.mean << " +- " << col.stderr_mean() << " expect "
                           << expect_collided << "; uncollided " << unc.mean << " +- " << unc.stderr_mean()
                           << " expect " << expect_uncollided);
            CHECK(std::abs(col.mean - expect_collided) < 4 * sd_col);
            CHECK(std::abs(unc.mean - expect_uncollided) < 4 * sd_unc);
            if (angles == synthetic::LeafAngles::spherical) {
                // the realized Gamma matches the analytic spherical one (docs/validation.md)
                const double cb = dot(w0, wv), beta = std::acos(std::clamp(cb, -1.0, 1.0));
                const double gs = (rho + tau) / (3 * kPi) * (std::sin(beta) - beta * cb) + tau / 3 * cb;
                CHECK(std::abs(gamma - gs) < 0.02 * gs);
            }
        }
        // G(0) of the analytic distributions (docs/validation.md)
        const double g0 = c.G({0, 0, 1});
        if (angles == synthetic::LeafAngles::planophile) CHECK(std::abs(g0 - 8 / (3 * kPi)) < 0.01);
        if (angles == synthetic::LeafAngles::erectophile) CHECK(std::abs(g0 - 4 / (3 * kPi)) < 0.01);
        if (angles == synthetic::LeafAngles::spherical) CHECK(std::abs(g0 - 0.5) < 0.01);
    }
}
