#pragma once
/// \file
/// The Rahman–Pinty–Verstraete reflectance model (Rahman, Pinty & Verstraete 1993, "Coupled
/// surface-atmosphere reflectance (CSAR) model 2", JGR 98(D11), 20791-20801), in its 3- and
/// 4-parameter forms, with its directional albedo by quadrature. Pure math, double precision.
/// docs/reflectance-models.md states the formulas, the parameters and the angle conventions.
///
/// Directions are unit Vec3d in the LOCAL frame of the surface (z = the normal on the viewer's
/// side): wi points from the surface TOWARDS THE LIGHT (in reverse tracing, the shadow ray or
/// the sampled direction), wo from the surface TOWARDS THE VIEWER (minus the incoming ray).
/// Both are outward; a direction with z <= 0 gives 0.
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat::brdf {

/// RPV parameters. The 3-parameter form is rhoc = rho0.
struct RpvParams {
    double rho0 = 0.0;   ///< amplitude, >= 0
    double k = 1.0;      ///< Minnaert exponent, > 0 (k < 1 bowl-shaped, k > 1 bell-shaped)
    double theta = 0.0;  ///< HG asymmetry Theta, |Theta| < 1; < 0 backward (hot-spot side)
    double rhoc = 0.0;   ///< hot-spot parameter rho_c (1 - rhoc scales the hot-spot term)
};

/// RPV bidirectional reflectance factor (BRF = pi BRDF):
///   rho0 [mu_i mu_o (mu_i + mu_o)]^(k-1) F(g) [1 + (1 - rhoc) / (1 + G)],
///   F(g) = (1 - Theta^2) / (1 + 2 Theta cos g + Theta^2)^(3/2),
/// with the phase angle g between wi and wo, cos g = dot(wi, wo) (g = 0 is the hot spot, the
/// viewer looking along the light; Theta < 0 makes F peak there), and
///   G = |wi.xy / wi.z - wo.xy / wo.z|
///     = sqrt(tan^2 th_i + tan^2 th_o - 2 tan th_i tan th_o cos phi)
/// (zero at the hot spot), phi the azimuth between wi and wo (0 at the hot spot, where wo = wi).
/// Reciprocal in wi <-> wo.
/// Returns 0 when wi.z <= 0 or wo.z <= 0.
inline double rpv_brf(const RpvParams& p, const Vec3d& wi, const Vec3d& wo) {
    const double mu_i = wi.z, mu_o = wo.z;
    if (!(mu_i > 0.0) || !(mu_o > 0.0)) return 0.0;
    const double minnaert = std::pow(mu_i * mu_o * (mu_i + mu_o), p.k - 1.0);
    const double cos_g = dot(wi, wo);
    const double d = 1.0 + 2.0 * p.theta * cos_g + p.theta * p.theta;
    const double f = (1.0 - p.theta) * (1.0 + p.theta) / (d * std::sqrt(d));
    const double big_g = std::hypot(wi.x / mu_i - wo.x / mu_o, wi.y / mu_i - wo.y / mu_o);
    return p.rho0 * minnaert * f * (1.0 + (1.0 - p.rhoc) / (1.0 + big_g));
}

namespace detail {

struct QuadNode {
    double x, w;
};

/// n-point Gauss–Legendre nodes and weights on [0, 1]: Newton iteration on the three-term
/// recurrence of P_n from Tricomi's guess cos(pi (4j - 1) / (4n + 2)) (as Numerical Recipes'
/// gauleg). Exact for polynomials of degree <= 2n - 1.
inline std::vector<QuadNode> gauss_legendre_01(int n) {
    std::vector<QuadNode> r(std::size_t(n), QuadNode{0.0, 0.0});
    for (int i = 0; i < (n + 1) / 2; ++i) {
        double x = std::cos(kPi * (i + 0.75) / (n + 0.5)), dp = 1.0;
        for (int it = 0; it < 100; ++it) {
            double p0 = 1.0, p1 = x;  // P_0, P_1; recurrence up to P_n
            for (int j = 2; j <= n; ++j) {
                const double p2 = ((2.0 * j - 1.0) * x * p1 - (j - 1.0) * p0) / j;
                p0 = p1;
                p1 = p2;
            }
            dp = n * (x * p1 - p0) / (x * x - 1.0);  // P_n'(x)
            const double dx = p1 / dp;
            x -= dx;
            if (std::abs(dx) < 1e-16) break;
        }
        const double w = 2.0 / ((1.0 - x * x) * dp * dp);
        r[std::size_t(i)] = {0.5 * (1.0 - x), 0.5 * w};
        r[std::size_t(n - 1 - i)] = {0.5 * (1.0 + x), 0.5 * w};
    }
    return r;
}

/// Appends the nodes of `gl` mapped onto [a, b] and graded towards the end `at_a ? a : b` by
/// x = end +- (b - a) t^power (density of nodes ~ t^(power-1)), with the Jacobian in w.
inline void append_graded(std::vector<QuadNode>& out, const std::vector<QuadNode>& gl, double a,
                          double b, bool at_a, int power) {
    for (const QuadNode& q : gl) {
        const double tp = std::pow(q.x, power), jac = (b - a) * power * std::pow(q.x, power - 1);
        out.push_back({at_a ? a + (b - a) * tp : b - (b - a) * tp, q.w * jac});
    }
}

/// Nodes in mu_o on [0, 1] for a hemispherical integral whose integrand has a mu_o^k (k > 0)
/// endpoint singularity at 0 and a kink at the hot spot mu_o = mu_i: [0, mu_i/2] graded at 0
/// (t^3: the singular factor becomes t^(3k+2)), [mu_i/2, mu_i] and [mu_i, 1] graded at mu_i
/// (t^2), n Gauss–Legendre nodes each.
inline std::vector<QuadNode> hemisphere_mu_nodes(double mu_i, int n) {
    const std::vector<QuadNode> gl = gauss_legendre_01(n);
    std::vector<QuadNode> nodes;
    nodes.reserve(std::size_t(3 * n));
    append_graded(nodes, gl, 0.0, 0.5 * mu_i, true, 3);
    append_graded(nodes, gl, 0.5 * mu_i, mu_i, false, 2);
    if (mu_i < 1.0) append_graded(nodes, gl, mu_i, 1.0, true, 2);
    return nodes;
}

/// Nodes in the relative azimuth phi on [0, pi], graded towards the hot spot phi = 0 (t^2).
inline std::vector<QuadNode> azimuth_nodes(int n) {
    std::vector<QuadNode> nodes;
    append_graded(nodes, gauss_legendre_01(n), 0.0, kPi, true, 2);
    return nodes;
}

/// (1/pi) * integral over the upper hemisphere of brf(wi, wo) mu_o d omega_o, for light from
/// wi = (sqrt(1 - mu_i^2), 0, mu_i), of a brf even in the azimuth of wo (so phi on [0, pi],
/// doubled). brf: callable (const Vec3d& wi, const Vec3d& wo) -> double.
template <class Brf>
double directional_albedo(const Brf& brf, double mu_i, int n_mu, int n_phi) {
    const Vec3d wi{safe_sqrt(1.0 - mu_i * mu_i), 0.0, mu_i};
    const std::vector<QuadNode> mus = hemisphere_mu_nodes(mu_i, n_mu), phis = azimuth_nodes(n_phi);
    double sum = 0.0;
    for (const QuadNode& m : mus) {
        const double sin_o = safe_sqrt(1.0 - m.x * m.x);
        double inner = 0.0;
        for (const QuadNode& f : phis)
            inner += f.w * brf(wi, Vec3d{sin_o * std::cos(f.x), sin_o * std::sin(f.x), m.x});
        sum += m.w * m.x * inner;
    }
    return 2.0 * kInvPi * sum;
}

}  // namespace detail

/// Directional-hemispherical albedo of RPV for light from zenith cosine mu_i in (0, 1]:
/// (1/pi) * integral of rpv_brf(wi, wo) mu_o d omega_o over the upper hemisphere (by
/// reciprocity also the hemispherical-directional reflectance seen from mu_i). Product
/// Gauss–Legendre quadrature, 3 x 24 graded nodes in mu_o (detail::hemisphere_mu_nodes: the
/// mu_o^k singularity at grazing for k < 1 and the hot-spot kink are graded away) times 48
/// graded nodes in azimuth. Accuracy: 1e-4 absolute for k >= 0.1, |Theta| <= 0.6 and incidence
/// zeniths up to 89 degrees (tests/unit/test_materials_models.cpp checks it against a
/// brute-force 1500 x 1500 midpoint rule; the differences seen were below 2e-5); exact to
/// rounding for the Lambertian case. Returns 0 for mu_i <= 0.
inline double rpv_directional_albedo(const RpvParams& p, double mu_i) {
    if (!(mu_i > 0.0)) return 0.0;
    mu_i = std::min(mu_i, 1.0);
    return detail::directional_albedo(
        [&p](const Vec3d& wi, const Vec3d& wo) { return rpv_brf(p, wi, wo); }, mu_i, 24, 48);
}

/// The incidence zenith cosines rpv_max_albedo searches: mu_i = cos(theta) for theta = 0, 1,
/// ..., 89 degrees (the last, mu_i = 0.01745, near grazing). The grid has to stop short of
/// grazing: for k < 1 the RPV albedo grows without bound, like mu_i^(k-1), as mu_i -> 0 (the
/// first RAMI-IV table set, rho0 = 0.1, k = 0.6, Theta = -0.2, has albedo 0.83 at 89 degrees,
/// 1.10 at 89.5 and 2.1 at 89.9), so no k < 1 parameter set conserves energy at all angles.
inline std::vector<double> rpv_albedo_grid() {
    std::vector<double> mu;
    for (int deg = 0; deg <= 89; ++deg) mu.push_back(std::cos(radians(double(deg))));
    return mu;
}

/// The largest rpv_directional_albedo over rpv_albedo_grid() (90 albedos, about 0.1 s: once
/// per material, not per ray).
/// Parameters for which it exceeds 1 create energy and are to be refused (rpv_check), never
/// clamped.
inline double rpv_max_albedo(const RpvParams& p) {
    double a = 0.0;
    for (double mu : rpv_albedo_grid()) a = std::max(a, rpv_directional_albedo(p, mu));
    return a;
}

/// "" for usable parameters, else a message naming the first problem: a value not finite,
/// rho0 < 0, k <= 0, |Theta| >= 1, rhoc > 2 (the factor 1 + (1 - rhoc)/(1 + G) would be
/// negative at the hot spot), or rpv_max_albedo > 1.
inline std::string rpv_check(const RpvParams& p) {
    if (!std::isfinite(p.rho0) || !std::isfinite(p.k) || !std::isfinite(p.theta) ||
        !std::isfinite(p.rhoc))
        return "rpv parameters must be finite numbers";
    if (p.rho0 < 0.0) return "rpv rho0 = " + std::to_string(p.rho0) + " must be >= 0";
    if (!(p.k > 0.0)) return "rpv k = " + std::to_string(p.k) + " must be > 0";
    if (!(std::abs(p.theta) < 1.0))
        return "rpv theta = " + std::to_string(p.theta) + " must be in (-1, 1)";
    if (p.rhoc > 2.0)
        return "rpv rhoc = " + std::to_string(p.rhoc) +
               " must be <= 2 (else the BRF is negative at the hot spot)";
    const double a = rpv_max_albedo(p);
    if (a > 1.0)
        return "rpv parameters create energy: directional albedo " + std::to_string(a) +
               " > 1 for incidence zeniths up to 89 degrees";
    return {};
}

}  // namespace ararat::brdf
