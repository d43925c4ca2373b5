// Unit tests of the pure-math reflectance models (ararat/materials/henyey_greenstein.hpp,
// rpv.hpp, vpd.hpp; docs/reflectance-models.md): RPV against the published RAMI-IV tables,
// reciprocity and its albedo quadrature; HG normalisation and chi-square tests of its
// sampling; VPD's hot spot, its single scattering against the turbid formula of
// docs/validation.md section 3, its energy bound and its parameter checks.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/materials/henyey_greenstein.hpp"
#include "ararat/materials/rpv.hpp"
#include "ararat/materials/vpd.hpp"
#include "catch.hpp"
#include "stat_util.hpp"

using namespace ararat;
using namespace ararat::brdf;

namespace {

/// Upper standard-normal quantile z, P(Z > z) = alpha, by bisection on erfc.
double normal_upper_quantile(double alpha) {
    double lo = -40.0, hi = 40.0;
    for (int i = 0; i < 200; ++i) {
        const double mid = 0.5 * (lo + hi);
        (0.5 * std::erfc(mid / std::sqrt(2.0)) > alpha ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
}

/// Upper chi-square quantile with k degrees of freedom, P(X > q) = alpha, by the
/// Wilson–Hilferty (1931) cube-root normal approximation.
double chi2_upper_quantile(int k, double alpha) {
    const double h = 2.0 / (9.0 * k), z = normal_upper_quantile(alpha);
    return k * std::pow(1.0 - h + z * std::sqrt(h), 3.0);
}

/// Integral of f over [a, b] by `panels` panels of 8-point Gauss–Legendre.
template <class F>
double integrate(const F& f, double a, double b, int panels) {
    static const std::vector<brdf::detail::QuadNode> gl = brdf::detail::gauss_legendre_01(8);
    const double h = (b - a) / panels;
    double s = 0.0;
    for (int i = 0; i < panels; ++i)
        for (const auto& q : gl) s += q.w * f(a + (i + q.x) * h);
    return s * h;
}

/// Unit direction of zenith and azimuth in degrees (docs/physics.md: azimuth clockwise from
/// north); the azimuth difference of two such directions is the relative azimuth phi.
Vec3d dir_deg(double zenith_deg, double azimuth_deg) {
    return direction_from_angles(radians(zenith_deg), radians(azimuth_deg));
}

// ---------------------------------------------------------------------------------------------
// RPV

struct RpvRow {
    RpvParams p;
    double sza, vza, relaz, brf;
};

std::vector<RpvRow> read_rpv_table() {
    std::ifstream in(ARARAT_SOURCE_DIR "/tests/data/rpv/rami4_rpv_sza20.csv");
    REQUIRE(in.good());
    std::vector<RpvRow> rows;
    std::string line;
    while (std::getline(in, line)) {
        if (line.empty() || line[0] == '#' || line.rfind("rho0", 0) == 0) continue;
        std::replace(line.begin(), line.end(), ',', ' ');
        std::istringstream s(line);
        RpvRow r{};
        s >> r.p.rho0 >> r.p.k >> r.p.theta >> r.p.rhoc >> r.sza >> r.vza >> r.relaz >> r.brf;
        REQUIRE(!s.fail());
        rows.push_back(r);
    }
    return rows;
}

/// The table's geometry in our frame. The table's relaz is measured between PROPAGATION
/// directions (the sunlight's and the reflected light's), so relaz = 180 is the hot-spot side
/// and our azimuth between wi (towards the sun) and wo (towards the viewer) is 180 - relaz.
void table_directions(const RpvRow& r, double phi_deg, Vec3d& wi, Vec3d& wo) {
    wi = dir_deg(r.sza, 0.0);
    wo = dir_deg(r.vza, phi_deg);
}

/// Brute-force RPV albedo: midpoint rule in t (mu_o = t^2) and phi on [0, pi], n x n.
double rpv_albedo_brute(const RpvParams& p, double mu_i, int n) {
    const Vec3d wi{std::sqrt(1 - mu_i * mu_i), 0, mu_i};
    double s = 0;
    for (int a = 0; a < n; ++a) {
        const double t = (a + 0.5) / n, mu = t * t, so = std::sqrt(1 - mu * mu);
        double inner = 0;
        for (int b = 0; b < n; ++b) {
            const double ph = (b + 0.5) * kPi / n;
            inner += rpv_brf(p, wi, {so * std::cos(ph), so * std::sin(ph), mu});
        }
        s += (2 * t / n) * mu * inner * (kPi / n);
    }
    return 2 * kInvPi * s;
}

const RpvParams kTableSets[] = {
    {0.10, 0.60, -0.20, 0.10}, {0.70, 0.95, 0.10, 0.70}, {0.75, 0.95, 0.15, 0.75}};

}  // namespace

TEST_CASE("RPV reproduces every row of the RAMI-IV tables (relaz 180 = hot spot)",
          "[materials][rpv]") {
    const std::vector<RpvRow> rows = read_rpv_table();
    REQUIRE(rows.size() == 126);  // 3 parameter sets x 6 view zeniths x 7 relative azimuths
    double worst = 0, worst_other_mapping = 0;
    for (const RpvRow& r : rows) {
        Vec3d wi, wo;
        table_directions(r, 180.0 - r.relaz, wi, wo);
        const double brf = rpv_brf(r.p, wi, wo);
        INFO("rho0 " << r.p.rho0 << " k " << r.p.k << " theta " << r.p.theta << " sza " << r.sza
                     << " vza " << r.vza << " relaz " << r.relaz << ": table " << r.brf << " model "
                     << brf);
        CHECK(std::abs(brf - r.brf) < 6e-5);
        worst = std::max(worst, std::abs(brf - r.brf));
        table_directions(r, r.relaz, wi, wo);  // the other reading of relaz
        worst_other_mapping = std::max(worst_other_mapping, std::abs(rpv_brf(r.p, wi, wo) - r.brf));
    }
    INFO("worst error " << worst << "; with phi = relaz instead: " << worst_other_mapping);
    CHECK(worst < 6e-5);
    CHECK(worst_other_mapping > 0.1);  // the mapping matters: phi = relaz is far off
    // the table itself: for Theta < 0 the BRF peaks on the relaz = 180 side at every view zenith
    for (const RpvRow& r : rows)
        if (r.p.theta < 0 && r.vza > 0 && r.relaz == 180)
            for (const RpvRow& o : rows)
                if (o.p.theta == r.p.theta && o.vza == r.vza && o.relaz != 180)
                    CHECK(o.brf < r.brf);
}

TEST_CASE("RPV peaks on the hot-spot side for Theta < 0 and is zero below the horizon",
          "[materials][rpv]") {
    // at every view zenith the BRF is largest at phi = 0 (wo on the side of wi) and smallest at
    // phi = 180, and at the sun's own zenith the maximum is the hot spot wo = wi itself (over
    // all views it need not be: with k < 1 the Minnaert factor grows towards grazing views)
    const RpvParams p = kTableSets[0];
    const Vec3d wi = dir_deg(20, 0);
    for (double vza = 2; vza < 89; vza += 4) {
        const double on_side = rpv_brf(p, wi, dir_deg(vza, 0)),
                     opposite = rpv_brf(p, wi, dir_deg(vza, 180));
        for (double phi = 5; phi < 180; phi += 5) {
            const double f = rpv_brf(p, wi, dir_deg(vza, phi));
            INFO("vza " << vza << " phi " << phi);
            CHECK(f < on_side);
            CHECK(f > opposite);
        }
    }
    const double hot = rpv_brf(p, wi, wi);
    for (double dz = -3; dz <= 3; dz += 0.5)
        for (double phi = 0; phi < 360; phi += 10)
            if (dz != 0 || phi != 0) CHECK(rpv_brf(p, wi, dir_deg(20 + dz, phi)) < hot);
    CHECK(rpv_brf(p, wi, Vec3d{0.6, 0, -0.8}) == 0.0);
    CHECK(rpv_brf(p, Vec3d{0.6, 0, -0.8}, wi) == 0.0);
    CHECK(rpv_brf(p, wi, Vec3d{1, 0, 0}) == 0.0);
}

TEST_CASE("RPV is reciprocal and non-negative on random pairs", "[materials][rpv]") {
    RngStream s(2024, 1, 0, 0);
    for (int i = 0; i < 20000; ++i) {
        const RpvParams p{s.next_double(), 0.1 + 1.9 * s.next_double(),
                          -0.95 + 1.9 * s.next_double(), -1.0 + 3.0 * s.next_double()};
        const Vec3d a = sample_uniform_hemisphere(s.next_double(), s.next_double());
        const Vec3d b = sample_uniform_hemisphere(s.next_double(), s.next_double());
        const double ab = rpv_brf(p, a, b), ba = rpv_brf(p, b, a);
        INFO("params " << p.rho0 << " " << p.k << " " << p.theta << " " << p.rhoc);
        CHECK(std::abs(ab - ba) <= 1e-12 * std::max(1.0, ab));
        CHECK(ab >= 0.0);
        CHECK(std::isfinite(ab));
    }
}

TEST_CASE("RPV with k = 1, Theta = 0, rhoc = 1 is Lambertian (BRF and albedo rho0)",
          "[materials][rpv]") {
    const RpvParams p{0.37, 1.0, 0.0, 1.0};
    RngStream s(7, 2, 0, 0);
    for (int i = 0; i < 1000; ++i) {
        const Vec3d a = sample_uniform_hemisphere(s.next_double(), s.next_double());
        const Vec3d b = sample_uniform_hemisphere(s.next_double(), s.next_double());
        CHECK(std::abs(rpv_brf(p, a, b) - 0.37) < 1e-15);
    }
    for (double mu : {1.0, 0.8, 0.5, 0.1, 0.0175, 1e-3})
        CHECK(std::abs(rpv_directional_albedo(p, mu) - 0.37) < 1e-12);
    CHECK(std::abs(rpv_max_albedo(p) - 0.37) < 1e-12);
    CHECK(rpv_directional_albedo(p, 0.0) == 0.0);
}

TEST_CASE("RPV directional albedo: graded quadrature against brute force to 1e-4",
          "[materials][rpv]") {
    const RpvParams sets[] = {
        kTableSets[0], kTableSets[2], {0.3, 0.1, -0.6, 0.0}, {0.2, 1.5, 0.5, 1.8}};
    for (const RpvParams& p : sets)
        for (double theta_deg : {25.0, 60.0, 80.0, 89.0}) {
            const double mu = std::cos(radians(theta_deg));
            const double q = rpv_directional_albedo(p, mu), b = rpv_albedo_brute(p, mu, 1500);
            INFO("params " << p.rho0 << " " << p.k << " " << p.theta << " " << p.rhoc << " theta_i "
                           << theta_deg << ": quadrature " << q << " brute force " << b);
            CHECK(std::abs(q - b) < 1e-4);
        }
}

TEST_CASE("RPV max albedo refuses energy-creating parameters and accepts the table sets",
          "[materials][rpv]") {
    const RpvParams bad{0.9, 0.3, -0.3, 0.9};
    INFO("bad set: max albedo " << rpv_max_albedo(bad));
    CHECK(rpv_max_albedo(bad) > 1.0);
    CHECK(rpv_directional_albedo(bad, 1.0) > 1.0);  // even at normal incidence
    CHECK(rpv_check(bad).find("energy") != std::string::npos);
    for (const RpvParams& p : kTableSets) {
        INFO("table set rho0 " << p.rho0 << ": max albedo " << rpv_max_albedo(p));
        CHECK(rpv_max_albedo(p) <= 1.0);
        CHECK(rpv_check(p).empty());
    }
    // the grid stops at 89 degrees: k < 1 albedos grow like mu_i^(k-1) towards grazing
    CHECK(rpv_albedo_grid().size() == 90);
    CHECK(rpv_directional_albedo(kTableSets[0], std::cos(radians(89.9))) > 1.0);
    // the other refusals
    CHECK(!rpv_check({-0.1, 1.0, 0.0, 0.0}).empty());
    CHECK(!rpv_check({0.1, 0.0, 0.0, 0.1}).empty());
    CHECK(!rpv_check({0.1, 0.8, 1.0, 0.1}).empty());
    CHECK(!rpv_check({0.1, 0.8, -1.0, 0.1}).empty());
    CHECK(!rpv_check({0.1, 0.8, 0.0, 2.5}).empty());
    CHECK(!rpv_check({std::nan(""), 0.8, 0.0, 0.1}).empty());
}

// ---------------------------------------------------------------------------------------------
// Henyey–Greenstein

namespace {
const double kHgG[] = {-0.9, -0.3, 0.0, 0.05, 0.5, 0.95};
constexpr int kHgChi2Tests = 12;  // a cos-theta and an azimuth test for each g (Sidak)
const double kHgAlpha = test::sidak_alpha(1e-3, kHgChi2Tests);
}  // namespace

TEST_CASE("chi-square quantile helper (Wilson–Hilferty) agrees with the incomplete gamma",
          "[materials][hg]") {
    // Wilson–Hilferty's tail probability is within 30 % of the nominal one down to 1e-5 (it is
    // a few per cent off at the dof and levels the chi-square tests below use)
    for (int k : {10, 49, 35, 200})
        for (double alpha : {0.05, 1e-3, 1e-5}) {
            const double q = chi2_upper_quantile(k, alpha), p = test::gamma_q(0.5 * k, 0.5 * q);
            INFO("k " << k << " alpha " << alpha << " q " << q << " P(X > q) " << p);
            CHECK(std::abs(p - alpha) < 0.3 * alpha);
            if (k >= 35 && alpha >= 1e-4) CHECK(std::abs(p - alpha) < 0.05 * alpha);
        }
}

TEST_CASE("HG phase function is normalised over the sphere", "[materials][hg]") {
    CHECK(hg_phase(0.3, 0.0) == Approx(1.0 / (4 * kPi)).epsilon(1e-15));
    for (double g : {-0.9, -0.3, 0.0, 0.5, 0.95}) {
        const double total =
            kTwoPi * integrate([g](double c) { return hg_phase(c, g); }, -1.0, 1.0, 4000);
        INFO("g " << g << " integral " << total);
        CHECK(std::abs(total - 1.0) < 1e-10);
        // forward scattering for g > 0: more light along the propagation direction
        if (g > 0) CHECK(hg_phase(1.0, g) > hg_phase(-1.0, g));
        if (g < 0) CHECK(hg_phase(1.0, g) < hg_phase(-1.0, g));
    }
    // hg_pdf about a tilted axis, integrated over the sphere in world (z, phi) cells
    const Vec3d axis = normalize(Vec3d{0.3, -0.5, 0.8});
    for (double g : {-0.3, 0.5}) {
        const int nz = 1000, np = 2000;
        double s = 0;
        for (int i = 0; i < nz; ++i)
            for (int j = 0; j < np; ++j) {
                const double z = -1 + (i + 0.5) * 2.0 / nz, phi = (j + 0.5) * kTwoPi / np,
                             r = std::sqrt(1 - z * z);
                s += hg_pdf(axis, g, {r * std::cos(phi), r * std::sin(phi), z});
            }
        s *= (2.0 / nz) * (kTwoPi / np);
        INFO("g " << g << " sphere integral of hg_pdf " << s);
        CHECK(std::abs(s - 1.0) < 1e-5);
    }
}

TEST_CASE("HG sampling is the exact inverse CDF on both branches", "[materials][hg]") {
    const Vec3d axis = normalize(Vec3d{-0.2, 0.7, 0.4});
    for (double g : {-0.9, -0.3, -0.05, 0.01, 0.099, 0.101, 0.5, 0.95})
        for (double u = 0.0; u < 1.0; u += 0.03125) {
            const Vec3d d = hg_sample(axis, g, u, 0.37);
            const double c = dot(axis, d);
            // analytic CDF of cos(theta): (1 - g^2)/(2 g) [1/sqrt(1 + g^2 - 2 g c) - 1/(1 + g)]
            const double cdf =
                (1 - g * g) / (2 * g) * (1 / std::sqrt(1 + g * g - 2 * g * c) - 1 / (1 + g));
            INFO("g " << g << " u " << u << " cos " << c << " cdf " << cdf);
            CHECK(std::abs(length(d) - 1.0) < 1e-12);
            CHECK(std::abs(cdf - u) < 1e-9);
        }
    // g = 0 is the uniform sphere: cos(theta) = 2 u - 1
    for (double u : {0.0, 0.1, 0.5, 0.77})
        CHECK(std::abs(dot(axis, hg_sample(axis, 0.0, u, 0.2)) - (2 * u - 1)) < 1e-15);
    // the two branches meet continuously at |g| = 0.1
    for (double u : {0.01, 0.3, 0.9}) {
        CHECK(length(hg_sample(axis, 0.1 - 1e-13, u, 0.6) - hg_sample(axis, 0.1, u, 0.6)) < 1e-10);
        CHECK(length(hg_sample(axis, -0.1 + 1e-13, u, 0.6) - hg_sample(axis, -0.1, u, 0.6)) <
              1e-10);
    }
    // |g| -> 1: still unit vectors with cos(theta) in [-1, 1]
    for (double g : {0.999999, -0.999999, 1e-9, -1e-9})
        for (double u : {0.0, 1e-9, 0.5, 1 - 1e-9}) {
            const Vec3d d = hg_sample(axis, g, u, 0.8);
            CHECK(is_finite(d));
            CHECK(std::abs(length(d) - 1.0) < 1e-12);
        }
}

namespace {

struct Chi2 {
    test::ChiSquareResult r;
    double threshold;
};

/// n samples of hg_sample(axis, g_sample) binned by cos(theta) about axis in 50 equal-width
/// cells (expected counts: hg_pdf with g_pdf integrated by Gauss–Legendre) and by the azimuth
/// about axis in 36 cells (expected n/36; the azimuth is measured in a frame built
/// independently of the sampler's).
void hg_chi2(double g_sample, double g_pdf, int n, std::uint64_t key, Chi2& cos_test,
             Chi2& az_test) {
    const Vec3d axis = normalize(Vec3d{0.3, -0.5, 0.8});
    const Vec3d e1 = normalize(cross(axis, Vec3d{1, 0, 0})), e2 = cross(axis, e1);
    const int nc = 50, na = 36;
    std::vector<double> oc(nc, 0.0), ec(nc, 0.0), oa(na, 0.0), ea(na, double(n) / na);
    RngStream s(key, 0, 0, 0);
    for (int i = 0; i < n; ++i) {
        const Vec3d d = hg_sample(axis, g_sample, s.next_double(), s.next_double());
        const double c = dot(axis, d);
        double psi = std::atan2(dot(d, e2), dot(d, e1));
        if (psi < 0) psi += kTwoPi;
        oc[std::size_t(std::clamp(int((c + 1) * 0.5 * nc), 0, nc - 1))] += 1;
        oa[std::size_t(std::clamp(int(psi / kTwoPi * na), 0, na - 1))] += 1;
    }
    for (int b = 0; b < nc; ++b) {
        const double lo = -1 + 2.0 * b / nc, hi = -1 + 2.0 * (b + 1) / nc;
        ec[std::size_t(b)] =
            n * kTwoPi * integrate([g_pdf](double c) { return hg_phase(c, g_pdf); }, lo, hi, 64);
    }
    cos_test.r = test::chi_square(oc, ec);
    cos_test.threshold = chi2_upper_quantile(cos_test.r.dof, kHgAlpha);
    az_test.r = test::chi_square(oa, ea);
    az_test.threshold = chi2_upper_quantile(az_test.r.dof, kHgAlpha);
}

}  // namespace

TEST_CASE("HG sampling matches hg_pdf (chi-square, 1e6 samples per g)", "[materials][hg]") {
    std::uint64_t key = 100;
    for (double g : kHgG) {
        Chi2 c, a;
        hg_chi2(g, g, 1'000'000, ++key, c, a);
        INFO("g " << g << ": cos chi2 " << c.r.statistic << " dof " << c.r.dof << " threshold "
                  << c.threshold << "; azimuth chi2 " << a.r.statistic << " dof " << a.r.dof
                  << " threshold " << a.threshold);
        CHECK(c.r.dof >= 40);
        CHECK(c.r.statistic < c.threshold);
        CHECK(a.r.statistic < a.threshold);
    }
}

TEST_CASE("HG chi-square test rejects a wrong asymmetry (the test can fail)", "[materials][hg]") {
    Chi2 c, a;
    hg_chi2(0.5, 0.45, 1'000'000, 99, c, a);
    INFO("cos chi2 " << c.r.statistic << " dof " << c.r.dof << " threshold " << c.threshold << " p "
                     << c.r.p_value);
    CHECK(c.r.statistic > c.threshold);
    CHECK(c.r.p_value < 1e-10);
}

// ---------------------------------------------------------------------------------------------
// VPD

namespace {

/// Single scattering of a semi-infinite turbid canopy of spherical bi-Lambertian leaves,
/// written as tests/statistical/test_canopy.cpp and docs/validation.md section 3 write it:
/// Gamma(beta) / (G0 muv + Gv mu0), G = 0.5, cos beta = dot(w0, wv) with w0 = -wi the
/// incoming propagation direction and wv = wo towards the sensor.
double turbid_single(const Vec3d& wi, const Vec3d& wo, double rho, double tau) {
    const Vec3d w0 = -wi, wv = wo;
    const double cb = dot(w0, wv), beta = std::acos(std::clamp(cb, -1.0, 1.0));
    const double gamma = (rho + tau) / (3 * kPi) * (std::sin(beta) - beta * cb) + tau / 3 * cb;
    const double G0 = 0.5, Gv = 0.5;
    return gamma / (G0 * wv.z + Gv * wi.z);
}

VpdParams bilambertian(double rho, double tau) {
    VpdParams p;
    p.omega = rho + tau;
    p.phase = VpdPhase::bilambertian(rho, tau);
    p.kappa1 = 0.5;
    p.kappa2 = 0.0;
    p.lambda = 2.0;
    p.radius = 0.02;
    return p;
}

/// Maximum of the VPD directional albedo over incidence zeniths 0, 1, ..., 89 degrees.
double vpd_max_albedo(const VpdParams& p) {
    double a = 0;
    for (int deg = 0; deg <= 89; ++deg)
        a = std::max(a, brdf::detail::directional_albedo(
                            [&p](const Vec3d& wi, const Vec3d& wo) { return vpd_brf(p, wi, wo); },
                            std::cos(radians(double(deg))), 24, 48));
    return a;
}

}  // namespace

TEST_CASE("VPD hot-spot factor is 2 at the exact hot spot and tends to 1 away from it",
          "[materials][vpd]") {
    VpdParams p = bilambertian(0.45, 0.4);
    for (double sza : {0.0, 20.0, 45.0, 70.0, 85.0})
        for (double saz : {0.0, 123.0}) {
            const Vec3d wi = dir_deg(sza, saz);
            CHECK(vpd_hotspot_factor(p, wi, wi) == 2.0);
        }
    // along the principal plane away from the hot spot (sun at 30 degrees), decreasing towards 1
    // up to 56 degrees on the forward side (beyond about 60 degrees muv Delta, and so V, falls
    // again: cos(thv) (tan 30 + tan thv) peaks at thv = 60)
    const Vec3d wi = dir_deg(30, 0);
    double prev = 2.0;
    for (double vza = 28; vza >= -56; vza -= 2) {
        const Vec3d wo = vza >= 0 ? dir_deg(vza, 0) : dir_deg(-vza, 180);
        const double h = vpd_hotspot_factor(p, wi, wo);
        CHECK(h < prev);
        CHECK(h > 1.0);
        prev = h;
    }
    CHECK(prev - 1.0 < 0.02);
    CHECK(vpd_hotspot_factor(p, wi, dir_deg(60, 90)) - 1.0 < 0.02);
    // and to 1 everywhere off the hot spot as the sun fleck shrinks
    VpdParams tiny = p;
    tiny.radius = 1e-6;
    CHECK(vpd_hotspot_factor(tiny, wi, dir_deg(35, 0)) - 1.0 < 1e-3);
    CHECK(vpd_hotspot_factor(tiny, wi, dir_deg(60, 90)) - 1.0 < 1e-4);
    CHECK(vpd_hotspot_factor(tiny, wi, wi) == 2.0);
    // a larger sun fleck (or sparser leaves) widens the hot spot
    const Vec3d near = dir_deg(35, 0);
    VpdParams wide = p;
    wide.radius = 0.2;
    CHECK(vpd_hotspot_factor(wide, wi, near) > vpd_hotspot_factor(p, wi, near));
    // hot spot on: the BRF at the hot spot is the single scattering doubled, plus M
    p.multiple = false;
    VpdParams off = p;
    off.hotspot = false;
    CHECK(vpd_brf(p, wi, wi) == Approx(2 * vpd_brf(off, wi, wi)).epsilon(1e-14));
}

TEST_CASE("VPD hot-spot factor follows the published V, Delta in tangents and azimuth",
          "[materials][vpd]") {
    // H = 1 + 1/(1 + V), V = 4 (1 - 4/(3 pi)) muv (Delta / (2 r)) / (Lambda kappa_v),
    // Delta^2 = tan^2 th0 + tan^2 thv - 2 tan th0 tan thv cos phi, phi = 0 on the hot-spot side
    VpdParams p;
    const VpdKappas k = vpd_kappas_from_chi(0.35);  // kappa_v != kappa_0 matters
    p.kappa1 = k.kappa1;
    p.kappa2 = k.kappa2;
    p.lambda = 1.7;
    p.radius = 0.03;
    const double geometries[][4] = {
        {30, 0, 45, 90}, {30, 0, 40, 0}, {20, 50, 60, 230}, {55, 10, 5, 300}, {70, 0, 69, 2}};
    for (const auto& g : geometries) {
        const double t0 = std::tan(radians(g[0])), tv = std::tan(radians(g[2])),
                     phi = radians(g[3] - g[1]);
        const double delta = std::sqrt(t0 * t0 + tv * tv - 2 * t0 * tv * std::cos(phi));
        const double muv = std::cos(radians(g[2])), kv = p.kappa1 + p.kappa2 * muv;
        const double v = 4 * (1 - 4 / (3 * kPi)) * muv * (delta / (2 * p.radius)) / (p.lambda * kv);
        const double h = vpd_hotspot_factor(p, dir_deg(g[0], g[1]), dir_deg(g[2], g[3]));
        INFO("sun " << g[0] << "/" << g[1] << " view " << g[2] << "/" << g[3] << ": V " << v
                    << " H " << h);
        CHECK(std::abs(h - (1 + 1 / (1 + v))) < 1e-12);
    }
}

TEST_CASE("VPD single scattering (hot spot off, no M) equals the turbid bi-Lambertian result",
          "[materials][vpd]") {
    for (auto leaf :
         {std::pair{0.45, 0.4}, std::pair{0.1, 0.05}, std::pair{0.0, 0.3}, std::pair{0.5, 0.0}}) {
        VpdParams p = bilambertian(leaf.first, leaf.second);
        p.hotspot = false;
        p.multiple = false;
        REQUIRE(vpd_check(p).empty());
        for (double sza : {0.0, 20.0, 30.0, 50.0, 75.0}) {
            const Vec3d wi = dir_deg(sza, 0);
            // nadir; principal plane on the hot-spot side (phi = 0), at the hot spot, on the
            // forward side (phi = 180); cross plane (phi = 90); and off-plane views
            const Vec3d views[] = {dir_deg(0, 0),    dir_deg(45, 0),   dir_deg(sza, 0),
                                   dir_deg(60, 180), dir_deg(30, 180), dir_deg(45, 90),
                                   dir_deg(70, 270), dir_deg(80, 135), dir_deg(10, 45)};
            for (const Vec3d& wo : views) {
                const double vpd = vpd_brf(p, wi, wo),
                             turbid = turbid_single(wi, wo, leaf.first, leaf.second);
                INFO("rho " << leaf.first << " tau " << leaf.second << " sza " << sza << " wo "
                            << wo.x << " " << wo.y << " " << wo.z << ": vpd " << vpd << " turbid "
                            << turbid);
                CHECK(std::abs(vpd - turbid) <= 1e-12 * std::abs(turbid));
            }
        }
    }
}

TEST_CASE("the spherical bi-Lambertian Gamma is the average over leaf normals",
          "[materials][vpd]") {
    // mean over normals uniform on the sphere of |w0.n| |w.n| f, f = rho when the propagation
    // directions w0, w cross the leaf, tau when they stay on one side (canopy_util.hpp)
    const int nz = 1000, np = 2000;
    const Vec3d w0 = normalize(Vec3d{0.2, 0.3, -0.9});
    const Vec3d e1 = normalize(cross(w0, Vec3d{0, 0, 1})), e2 = cross(w0, e1);
    for (auto leaf : {std::pair{0.45, 0.4}, std::pair{0.1, 0.6}})
        for (double beta_deg : {0.0, 30.0, 60.0, 90.0, 120.0, 150.0, 180.0}) {
            const double b = radians(beta_deg);
            const Vec3d w = w0 * std::cos(b) + e1 * (0.8 * std::sin(b)) + e2 * (0.6 * std::sin(b));
            double s = 0;
            for (int i = 0; i < nz; ++i)
                for (int j = 0; j < np; ++j) {
                    const double z = -1 + (i + 0.5) * 2.0 / nz, phi = (j + 0.5) * kTwoPi / np,
                                 r = std::sqrt(1 - z * z);
                    const Vec3d n{r * std::cos(phi), r * std::sin(phi), z};
                    const double a = dot(w0, n), c = dot(w, n);
                    s +=
                        std::abs(a) * std::abs(c) * ((a > 0) == (c > 0) ? leaf.second : leaf.first);
                }
            s /= double(nz) * np;
            const double gamma = bilambertian_spherical_gamma(dot(w0, w), leaf.first, leaf.second);
            INFO("rho " << leaf.first << " tau " << leaf.second << " beta " << beta_deg
                        << ": quadrature " << s << " closed form " << gamma);
            CHECK(std::abs(s - gamma) < 2e-5);
            // the other form in circulation, tau cos(beta) / pi, is not this average
            const double other =
                (leaf.first + leaf.second) / (3 * kPi) * (std::sin(b) - b * std::cos(b)) +
                leaf.second / kPi * std::cos(b);
            if (std::abs(std::cos(b)) > 0.4) CHECK(std::abs(s - other) > 1e-3);
        }
}

TEST_CASE("VPD phase functions integrate to 4 pi", "[materials][vpd]") {
    const VpdPhase phases[] = {VpdPhase::henyey_greenstein(0.0),  VpdPhase::henyey_greenstein(0.3),
                               VpdPhase::henyey_greenstein(-0.6), VpdPhase::legendre(0.5),
                               VpdPhase::legendre(-1.0),          VpdPhase::bilambertian(0.45, 0.4),
                               VpdPhase::bilambertian(0.1, 0.05), VpdPhase::bilambertian(0.0, 0.2)};
    for (const VpdPhase& ph : phases) {
        const double total =
            kTwoPi * integrate([&ph](double b) { return vpd_phase(ph, std::cos(b)) * std::sin(b); },
                               0.0, kPi, 400);
        INFO("kind " << int(ph.kind) << " integral / 4 pi = " << total / (4 * kPi));
        CHECK(std::abs(total / (4 * kPi) - 1.0) < 1e-9);
    }
    CHECK(vpd_phase(VpdPhase::henyey_greenstein(0.0), 0.7) == Approx(1.0).epsilon(1e-15));
    // forward (beta = 0) vs backward for positive asymmetry
    CHECK(vpd_phase(VpdPhase::henyey_greenstein(0.4), 1.0) >
          vpd_phase(VpdPhase::henyey_greenstein(0.4), -1.0));
    CHECK(vpd_phase(VpdPhase::legendre(0.4), 1.0) == Approx(1.4));
}

TEST_CASE("VPD is non-negative, finite, and zero below the horizon", "[materials][vpd]") {
    RngStream s(31, 3, 0, 0);
    for (int i = 0; i < 20000; ++i) {
        VpdParams p;
        const int kind = int(s.next_double() * 3);
        const VpdKappas k = vpd_kappas_from_chi(-0.4 + s.next_double());
        p.kappa1 = k.kappa1;
        p.kappa2 = k.kappa2;
        p.omega = s.next_double();
        if (kind == 0) p.phase = VpdPhase::henyey_greenstein(-0.95 + 1.9 * s.next_double());
        if (kind == 1) p.phase = VpdPhase::legendre(-1.0 + 2.0 * s.next_double());
        if (kind == 2) {
            const double rho = s.next_double(), tau = (1 - rho) * s.next_double();
            p.phase = VpdPhase::bilambertian(rho, tau);
            p.omega = rho + tau;
            p.kappa1 = 0.5;
            p.kappa2 = 0.0;
        }
        p.lambda = 0.1 + 5 * s.next_double();
        p.radius = 0.005 + 0.5 * s.next_double();
        p.multiple = s.next_double() < 0.5;
        p.hotspot = s.next_double() < 0.7;
        REQUIRE(vpd_check(p) == "");
        const Vec3d a = sample_uniform_hemisphere(s.next_double(), s.next_double());
        const Vec3d b = sample_uniform_hemisphere(s.next_double(), s.next_double());
        const double f = vpd_brf(p, a, b);
        CHECK(f >= 0.0);
        CHECK(std::isfinite(f));
        CHECK(vpd_brf(p, a, -b) == 0.0);
        CHECK(vpd_brf(p, -a, b) == 0.0);
    }
}

TEST_CASE("VPD directional albedo <= 1 for sane parameters, above 1 at omega = 1",
          "[materials][vpd]") {
    VpdParams hg;
    hg.omega = 0.9;
    hg.phase = VpdPhase::henyey_greenstein(-0.2);
    hg.lambda = 1.0;
    hg.radius = 0.05;
    VpdParams leaves = bilambertian(0.45, 0.4);
    VpdParams erect;
    const VpdKappas k = vpd_kappas_from_chi(-0.3);
    erect.omega = 0.95;
    erect.phase = VpdPhase::legendre(-0.5);
    erect.lambda = 0.5;
    erect.radius = 0.1;
    erect.kappa1 = k.kappa1;
    erect.kappa2 = k.kappa2;
    VpdParams bright = hg;
    bright.omega = 0.99;
    bright.phase = VpdPhase::henyey_greenstein(0.0);
    bright.radius = 0.1;
    for (const VpdParams& p : {hg, leaves, erect, bright}) {
        REQUIRE(vpd_check(p).empty());
        const double a = vpd_max_albedo(p);
        INFO("omega " << p.omega << ": max directional albedo " << a);
        CHECK(a <= 1.0);
        CHECK(a > 0.3);
    }
    // The quadrature against a closed form: isotropic, omega = 1, no hot spot, light at nadir:
    // (1/pi) int (1 + 2 mu0)(1 + 2 muv) / (4 (mu0 + muv)) muv d omega = (3/2) ln 2 = 1.0397 > 1.
    // VPD's approximate H function (1 + x) / (1 + x sqrt(1 - omega)) is not conservative at
    // omega = 1 (Chandrasekhar's exact H(1) is 2.9078, not 3).
    VpdParams white = hg;
    white.omega = 1.0;
    white.phase = VpdPhase::henyey_greenstein(0.0);
    white.hotspot = false;
    const double a_white = brdf::detail::directional_albedo(
        [&white](const Vec3d& wi, const Vec3d& wo) { return vpd_brf(white, wi, wo); }, 1.0, 24, 48);
    CHECK(std::abs(a_white - 1.5 * std::log(2.0)) < 1e-9);
}

TEST_CASE("VPD is reciprocal only without hot spot and with kappa2 = 0", "[materials][vpd]") {
    VpdParams p;
    p.omega = 0.8;
    p.phase = VpdPhase::henyey_greenstein(0.25);
    p.hotspot = false;
    const Vec3d a = dir_deg(25, 10), b = dir_deg(55, 140);
    CHECK(vpd_brf(p, a, b) == Approx(vpd_brf(p, b, a)).epsilon(1e-13));
    VpdParams hot = p;
    hot.hotspot = true;
    CHECK(std::abs(vpd_brf(hot, a, b) - vpd_brf(hot, b, a)) > 1e-6);  // V uses muv only
    VpdParams tilted = p;
    const VpdKappas k = vpd_kappas_from_chi(0.4);
    tilted.kappa1 = k.kappa1;
    tilted.kappa2 = k.kappa2;
    CHECK(std::abs(vpd_brf(tilted, a, b) - vpd_brf(tilted, b, a)) > 1e-4);
}

TEST_CASE("vpd_kappas_from_chi: Goudriaan's fit, refused outside [-0.4, 0.6]", "[materials][vpd]") {
    const VpdKappas s = vpd_kappas_from_chi(0.0);
    CHECK(s.kappa1 == 0.5);
    CHECK(s.kappa2 == 0.0);
    const VpdKappas h = vpd_kappas_from_chi(0.6);
    CHECK(h.kappa1 == Approx(0.5 - 0.633 * 0.6 - 0.33 * 0.36));
    CHECK(h.kappa2 == Approx(0.877 * (1 - 2 * h.kappa1)));
    for (double chi = -0.4; chi <= 0.6 + 1e-12; chi += 0.05) {
        const VpdKappas k = vpd_kappas_from_chi(std::min(chi, 0.6));
        CHECK(k.kappa1 > 0.0);
        CHECK(k.kappa1 + k.kappa2 > 0.0);
    }
    CHECK_THROWS_AS(vpd_kappas_from_chi(0.61), Error);
    CHECK_THROWS_AS(vpd_kappas_from_chi(-0.41), Error);
    CHECK_THROWS_AS(vpd_kappas_from_chi(std::nan("")), Error);
}

TEST_CASE("vpd_check refuses bad parameters with a message", "[materials][vpd]") {
    VpdParams good;
    good.omega = 0.5;
    REQUIRE(vpd_check(good).empty());
    auto refused = [](VpdParams p, const char* word) {
        const std::string m = vpd_check(p);
        INFO("message: '" << m << "', expected to mention '" << word << "'");
        CHECK(m.find(word) != std::string::npos);
    };
    VpdParams p = good;
    p.omega = -0.1;
    refused(p, "omega");
    p.omega = 1.1;
    refused(p, "omega");
    p.omega = std::nan("");
    refused(p, "omega");
    p = good;
    p.lambda = 0.0;
    refused(p, "lambda");
    p.lambda = -1.0;
    refused(p, "lambda");
    p.lambda = std::numeric_limits<double>::infinity();
    refused(p, "lambda");
    p = good;
    p.radius = 0.0;
    refused(p, "radius");
    p = good;
    p.kappa1 = 0.0;
    refused(p, "kappa");
    p.kappa1 = 0.3;
    p.kappa2 = -0.4;  // kappa(1) < 0
    refused(p, "kappa");
    p = good;
    p.phase = VpdPhase::henyey_greenstein(1.0);
    refused(p, "asymmetry");
    p.phase = VpdPhase::henyey_greenstein(-1.0);
    refused(p, "asymmetry");
    p.phase = VpdPhase::legendre(1.5);
    refused(p, "a1");
    VpdParams leaf = bilambertian(0.45, 0.4);
    REQUIRE(vpd_check(leaf).empty());
    p = leaf;
    p.omega = 0.8;
    refused(p, "must equal");
    p = leaf;
    const VpdKappas k = vpd_kappas_from_chi(0.3);
    p.kappa1 = k.kappa1;
    p.kappa2 = k.kappa2;
    refused(p, "spherical");
    p = leaf;
    p.phase = VpdPhase::bilambertian(0.7, 0.5);
    p.omega = 1.2;
    refused(p, "omega");
    p.omega = 1.0;
    p.phase = VpdPhase::bilambertian(0.7, 0.5);
    refused(p, "sum");
}
