// Chi-square goodness-of-fit of every sampling warp against its pdf: directions are binned in
// (cos theta, phi) cells of equal solid angle width, points in (r^2, phi) cells of a disc; the
// expected count of a cell is the pdf integrated over it (numerically, 8x8 midpoint rule).
#include <cmath>
#include <functional>
#include <vector>

#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "catch.hpp"
#include "stat_util.hpp"

using namespace ararat;

namespace {

constexpr int kTests = 6;  // number of chi-square tests in this file (Sidak correction)

/// Bins n directions from `warp` over (z in [-1,1], phi in [0,2pi)) and compares with pdf
/// (per steradian; solid angle dz dphi).
test::ChiSquareResult direction_chi2(const std::function<Vec3d(double, double)>& warp,
                                     const std::function<double(Vec3d)>& pdf, int n, std::uint64_t key) {
    const int nz = 40, nphi = 80;
    std::vector<double> obs(nz * nphi, 0.0), exp(nz * nphi, 0.0);
    RngStream s(key, 0, 0, 0);
    for (int i = 0; i < n; ++i) {
        const Vec3d d = warp(s.next_double(), s.next_double());
        REQUIRE(std::abs(length(d) - 1.0) < 1e-9);
        double phi = std::atan2(d.y, d.x);
        if (phi < 0) phi += kTwoPi;
        const int iz = std::min(nz - 1, int((d.z + 1) * 0.5 * nz));
        const int ip = std::min(nphi - 1, int(phi / kTwoPi * nphi));
        obs[std::size_t(iz * nphi + ip)] += 1;
    }
    const int sub = 8;
    for (int iz = 0; iz < nz; ++iz)
        for (int ip = 0; ip < nphi; ++ip) {
            double sum = 0;
            const double dz = 2.0 / nz / sub, dp = kTwoPi / nphi / sub;
            for (int a = 0; a < sub; ++a)
                for (int b = 0; b < sub; ++b) {
                    const double z = -1 + (iz * sub + a + 0.5) * dz;
                    const double phi = (ip * sub + b + 0.5) * dp;
                    const double r = std::sqrt(std::max(0.0, 1 - z * z));
                    sum += pdf({r * std::cos(phi), r * std::sin(phi), z}) * dz * dp;
                }
            exp[std::size_t(iz * nphi + ip)] = sum * n;
        }
    return test::chi_square(obs, exp);
}

}  // namespace

const double kAlpha = test::sidak_alpha(0.01, kTests);

TEST_CASE("cosine hemisphere warp matches cos(theta)/pi", "[warp]") {
    auto r = direction_chi2([](double a, double b) { return sample_cosine_hemisphere(a, b); },
                            [](Vec3d d) { return cosine_hemisphere_pdf(d.z); }, 1'000'000, 11);
    INFO("chi2 " << r.statistic << " dof " << r.dof << " p " << r.p_value);
    CHECK(r.p_value > kAlpha);
}

TEST_CASE("a wrong pdf is rejected (the test can fail)", "[warp]") {
    // uniform hemisphere samples tested against the cosine pdf: must fail decisively
    auto r = direction_chi2([](double a, double b) { return sample_uniform_hemisphere(a, b); },
                            [](Vec3d d) { return cosine_hemisphere_pdf(d.z); }, 200'000, 12);
    CHECK(r.p_value < 1e-10);
}

TEST_CASE("uniform sphere and hemisphere warps", "[warp]") {
    auto r = direction_chi2([](double a, double b) { return sample_uniform_sphere(a, b); },
                            [](Vec3d) { return uniform_sphere_pdf<double>(); }, 1'000'000, 13);
    INFO("sphere chi2 " << r.statistic << " p " << r.p_value);
    CHECK(r.p_value > kAlpha);
    r = direction_chi2([](double a, double b) { return sample_uniform_hemisphere(a, b); },
                       [](Vec3d d) { return d.z > 0 ? uniform_hemisphere_pdf<double>() : 0.0; }, 1'000'000, 14);
    INFO("hemisphere chi2 " << r.statistic << " p " << r.p_value);
    CHECK(r.p_value > kAlpha);
}

TEST_CASE("uniform cone warp (solar disc jitter and wide cones)", "[warp]") {
    for (double cos_max : {std::cos(radians(25.0)), std::cos(radians(100.0))}) {
        auto r = direction_chi2([&](double a, double b) { return sample_uniform_cone(a, b, cos_max); },
                                [&](Vec3d d) { return d.z >= cos_max ? uniform_cone_pdf(cos_max) : 0.0; },
                                1'000'000, 15);
        INFO("cos_max " << cos_max << " chi2 " << r.statistic << " dof " << r.dof << " p " << r.p_value);
        CHECK(r.p_value > kAlpha);
    }
}

TEST_CASE("concentric disc warp is uniform over the disc", "[warp]") {
    // cells of equal area: r^2 in [0,1] x phi
    const int nr = 30, nphi = 60, n = 1'000'000;
    std::vector<double> obs(nr * nphi, 0.0), exp(nr * nphi, double(n) / (nr * nphi));
    RngStream s(16, 0, 0, 0);
    for (int i = 0; i < n; ++i) {
        const Vec2d p = sample_uniform_disc(s.next_double(), s.next_double());
        const double r2 = p.x * p.x + p.y * p.y;
        REQUIRE(r2 <= 1.0 + 1e-12);
        double phi = std::atan2(p.y, p.x);
        if (phi < 0) phi += kTwoPi;
        obs[std::size_t(std::min(nr - 1, int(r2 * nr)) * nphi + std::min(nphi - 1, int(phi / kTwoPi * nphi)))] += 1;
    }
    const auto r = test::chi_square(obs, exp);
    INFO("chi2 " << r.statistic << " dof " << r.dof << " p " << r.p_value);
    CHECK(r.p_value > kAlpha);
}
