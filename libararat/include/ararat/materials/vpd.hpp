#pragma once
/// \file
/// The Verstraete–Pinty–Dickinson canopy reflectance model (Verstraete, Pinty & Dickinson
/// 1990, "A physical model of the bidirectional reflectance of vegetation canopies. 1. Theory",
/// JGR 95(D8), 11755-11765): a semi-infinite turbid canopy of leaves with extinction
/// kappa(mu) = kappa1 + kappa2 mu (Goudriaan 1977), single scattering through a phase function
/// P with a hot-spot factor, plus an optional multiple-scattering term. Pure math, double
/// precision; docs/reflectance-models.md states the formulas, parameters and conventions.
///
/// Directions are unit Vec3d in the LOCAL frame of the surface (z = the normal on the viewer's
/// side): wi points from the surface TOWARDS THE LIGHT (mu0 = wi.z; in reverse tracing the
/// shadow ray or the sampled direction), wo from the surface TOWARDS THE VIEWER (muv = wo.z,
/// minus the incoming ray). A direction with z <= 0 gives 0.
///
/// Phase-angle convention: P is a function of the SCATTERING angle beta between the
/// propagation directions, cos beta = dot(-wi, wo) (beta = 0 forward scattering, beta = pi the
/// hot spot), normalised so that its integral over the sphere is 4 pi (P = 1 is isotropic).
///
/// VPD is not reciprocal in general: the hot-spot V uses muv and kappa_v only, and
/// kappa0 / (kappa0 muv + kappav mu0) is not symmetric unless kappa2 = 0.
#include <cmath>
#include <cstdint>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/materials/henyey_greenstein.hpp"

namespace ararat::brdf {

enum class VpdPhaseKind : std::uint8_t {
    henyey_greenstein,  ///< P = 4 pi hg_phase(cos beta, asymmetry)
    legendre,           ///< two Legendre terms: P = 1 + a1 cos beta
    bilambertian,       ///< bi-Lambertian leaves, spherical leaf angles: P = 8 Gamma(beta) / omega
};

/// The phase function of VPD: a closed set of kinds (no virtual dispatch).
struct VpdPhase {
    VpdPhaseKind kind = VpdPhaseKind::henyey_greenstein;
    double asymmetry = 0.0;  ///< henyey_greenstein: Theta in (-1, 1), > 0 forward
    double a1 = 0.0;         ///< legendre: |a1| <= 1 (P >= 0), > 0 forward
    double leaf_rho = 0.0;   ///< bilambertian: leaf reflectance
    double leaf_tau = 0.0;   ///< bilambertian: leaf transmittance (omega = rho + tau)

    static VpdPhase henyey_greenstein(double theta) {
        return {VpdPhaseKind::henyey_greenstein, theta, 0.0, 0.0, 0.0};
    }
    static VpdPhase legendre(double a1_) { return {VpdPhaseKind::legendre, 0.0, a1_, 0.0, 0.0}; }
    static VpdPhase bilambertian(double rho, double tau) {
        return {VpdPhaseKind::bilambertian, 0.0, 0.0, rho, tau};
    }
};

/// VPD parameters. Lengths in one unit of the caller's choice (radius in m, lambda in m^-1).
struct VpdParams {
    double omega = 0.0;   ///< single-scattering albedo of the leaves, in [0, 1]
    VpdPhase phase{};     ///< phase function P
    double lambda = 1.0;  ///< leaf area density Lambda (leaf area per volume), > 0
    double radius = 0.1;  ///< sun-fleck radius r (same length unit as 1/lambda), > 0
    double kappa1 = 0.5;  ///< kappa(mu) = kappa1 + kappa2 mu, > 0 on [0, 1] (spherical: 0.5, 0)
    double kappa2 = 0.0;
    bool multiple = true;  ///< add the multiple-scattering term M
    bool hotspot = true;   ///< apply the hot-spot factor (false: factor 1, single scattering
                           ///< of the turbid medium without hot spot)
};

struct VpdKappas {
    double kappa1, kappa2;
};

/// Goudriaan's (1977) linear fit of Ross's G function for the leaf-angle parameter chi_L in
/// [-0.4, 0.6] (-1 vertical, 0 spherical, 1 horizontal leaves):
///   kappa1 = phi1 = 0.5 - 0.633 chi - 0.33 chi^2,  kappa2 = phi2 = 0.877 (1 - 2 phi1).
/// Throws ararat::Error for chi outside the range of the fit (or not a number).
inline VpdKappas vpd_kappas_from_chi(double chi) {
    if (!(chi >= -0.4 && chi <= 0.6))
        throw Error("vpd leaf angle parameter chi_L = " + std::to_string(chi) +
                    " is outside [-0.4, 0.6], the range of Goudriaan's fit");
    const double phi1 = 0.5 - 0.633 * chi - 0.33 * chi * chi;
    return {phi1, 0.877 * (1.0 - 2.0 * phi1)};
}

/// kappa(mu) = kappa1 + kappa2 mu: the projected leaf area per unit leaf area in a direction of
/// zenith cosine mu (Ross's G).
inline double vpd_kappa(const VpdParams& p, double mu) { return p.kappa1 + p.kappa2 * mu; }

/// Area scattering phase function of bi-Lambertian leaves (reflectance rho, transmittance tau)
/// with a spherical leaf-angle distribution (Ross 1981; Shultis & Myneni 1988), normalised as
/// in docs/validation.md section 3 and tests/statistical/canopy_util.hpp: the mean over leaf
/// normals n of |w_in . n| |w_out . n| f (f = rho when the propagation directions w_in, w_out
/// cross the leaf, tau else), whose integral over all w_out is pi omega G = pi omega / 2:
///   Gamma(beta) = (omega / 3 pi) (sin beta - beta cos beta) + (tau / 3) cos beta,
/// cos_beta = dot(w_in, w_out) between the propagation directions (beta = 0 forward).
inline double bilambertian_spherical_gamma(double cos_beta, double rho, double tau) {
    const double c = clamp(cos_beta, -1.0, 1.0);
    const double beta = std::acos(c), sin_b = safe_sqrt(1.0 - c * c);
    return (rho + tau) / (3.0 * kPi) * (sin_b - beta * c) + tau / 3.0 * c;
}

/// The phase function P(beta), normalised to 4 pi over the sphere, cos_beta = dot(-wi, wo).
/// bilambertian: P = 8 Gamma / omega (= 4 Gamma / (omega kappa0) with kappa0 = 1/2), so that
/// the VPD single-scattering term is the turbid one, Gamma / (G0 muv + Gv mu0); 0 for black
/// leaves.
inline double vpd_phase(const VpdPhase& ph, double cos_beta) {
    switch (ph.kind) {
        case VpdPhaseKind::henyey_greenstein:
            return 4.0 * kPi * hg_phase(cos_beta, ph.asymmetry);
        case VpdPhaseKind::legendre:
            return 1.0 + ph.a1 * cos_beta;
        case VpdPhaseKind::bilambertian: {
            const double w = ph.leaf_rho + ph.leaf_tau;
            return w > 0.0
                       ? 8.0 * bilambertian_spherical_gamma(cos_beta, ph.leaf_rho, ph.leaf_tau) / w
                       : 0.0;
        }
    }
    return 0.0;
}

/// The hot-spot factor 1 + 1 / (1 + V) (named apart from the H function of vpd_chandrasekhar_h):
///   V = 4 (1 - 4 / (3 pi)) muv (Delta / (2 r)) / (Lambda kappa_v),
///   Delta = |wi.xy / wi.z - wo.xy / wo.z|
///         = sqrt(tan^2 th0 + tan^2 thv - 2 tan th0 tan thv cos phi),
/// phi the azimuth between wi and wo (0 on the hot-spot side): 2 at the hot spot wo = wi,
/// decreasing to 1 away from it. Ignores p.hotspot; 1 if wi.z <= 0 or wo.z <= 0.
inline double vpd_hotspot_factor(const VpdParams& p, const Vec3d& wi, const Vec3d& wo) {
    const double mu0 = wi.z, muv = wo.z;
    if (!(mu0 > 0.0) || !(muv > 0.0)) return 1.0;
    const double delta = std::hypot(wi.x / mu0 - wo.x / muv, wi.y / mu0 - wo.y / muv);
    const double v = 4.0 * (1.0 - 4.0 / (3.0 * kPi)) * muv * (delta / (2.0 * p.radius)) /
                     (p.lambda * vpd_kappa(p, muv));
    return 1.0 + 1.0 / (1.0 + v);
}

/// The approximate Chandrasekhar H function of the multiple-scattering term (distinct from
/// the hot-spot factor): (1 + x) / (1 + x sqrt(1 - omega)), x = mu / kappa(mu).
inline double vpd_chandrasekhar_h(double x, double omega) {
    return (1.0 + x) / (1.0 + x * std::sqrt(1.0 - omega));
}

/// VPD bidirectional reflectance factor (BRF = pi BRDF):
///   (omega / 4) kappa0 / (kappa0 muv + kappav mu0) [P(beta) H_hot + M],
/// kappa0 = kappa(mu0), kappav = kappa(muv), H_hot = vpd_hotspot_factor (1 with hotspot off),
/// M = Hc(mu0 / kappa0) Hc(muv / kappav) - 1 with Hc = vpd_chandrasekhar_h (0 with multiple
/// off). Returns 0 when wi.z <= 0 or wo.z <= 0. Parameters must pass vpd_check.
inline double vpd_brf(const VpdParams& p, const Vec3d& wi, const Vec3d& wo) {
    const double mu0 = wi.z, muv = wo.z;
    if (!(mu0 > 0.0) || !(muv > 0.0)) return 0.0;
    const double k0 = vpd_kappa(p, mu0), kv = vpd_kappa(p, muv);
    const double hot = p.hotspot ? vpd_hotspot_factor(p, wi, wo) : 1.0;
    const double m =
        p.multiple
            ? vpd_chandrasekhar_h(mu0 / k0, p.omega) * vpd_chandrasekhar_h(muv / kv, p.omega) - 1.0
            : 0.0;
    return 0.25 * p.omega * k0 / (k0 * muv + kv * mu0) *
           (vpd_phase(p.phase, -dot(wi, wo)) * hot + m);
}

/// "" for usable parameters, else a message naming the first problem: omega outside [0, 1];
/// lambda or radius not > 0 (or not finite); kappa(mu) <= 0 for some mu in [0, 1]; HG |Theta| >=
/// 1; Legendre |a1| > 1 (P < 0 somewhere); bi-Lambertian leaves with rho, tau outside [0, 1],
/// rho + tau > 1, omega != rho + tau, or a leaf-angle distribution other than spherical
/// (kappa1 = 0.5, kappa2 = 0, i.e. chi_L = 0: the closed-form Gamma is the spherical one).
inline std::string vpd_check(const VpdParams& p) {
    if (!(p.omega >= 0.0 && p.omega <= 1.0))
        return "vpd omega = " + std::to_string(p.omega) + " must be in [0, 1]";
    if (!(p.lambda > 0.0) || !std::isfinite(p.lambda))
        return "vpd leaf area density lambda = " + std::to_string(p.lambda) + " must be > 0";
    if (!(p.radius > 0.0) || !std::isfinite(p.radius))
        return "vpd sun-fleck radius r = " + std::to_string(p.radius) + " must be > 0";
    if (!std::isfinite(p.kappa1) || !std::isfinite(p.kappa2) || !(p.kappa1 > 0.0) ||
        !(p.kappa1 + p.kappa2 > 0.0))
        return "vpd kappa(mu) = " + std::to_string(p.kappa1) + " + " + std::to_string(p.kappa2) +
               " mu must be > 0 for every mu in [0, 1]";
    const VpdPhase& ph = p.phase;
    switch (ph.kind) {
        case VpdPhaseKind::henyey_greenstein:
            if (!(std::abs(ph.asymmetry) < 1.0))
                return "vpd Henyey-Greenstein asymmetry = " + std::to_string(ph.asymmetry) +
                       " must be in (-1, 1)";
            break;
        case VpdPhaseKind::legendre:
            if (!(std::abs(ph.a1) <= 1.0))
                return "vpd Legendre coefficient a1 = " + std::to_string(ph.a1) +
                       " must be in [-1, 1] (else the phase function is negative)";
            break;
        case VpdPhaseKind::bilambertian:
            if (!(ph.leaf_rho >= 0.0 && ph.leaf_rho <= 1.0 && ph.leaf_tau >= 0.0 &&
                  ph.leaf_tau <= 1.0) ||
                ph.leaf_rho + ph.leaf_tau > 1.0)
                return "vpd leaf reflectance " + std::to_string(ph.leaf_rho) +
                       " and transmittance " + std::to_string(ph.leaf_tau) +
                       " must be in [0, 1] with sum <= 1";
            if (std::abs(p.omega - (ph.leaf_rho + ph.leaf_tau)) > 1e-6)  // omega is tabulated in float
                return "vpd omega = " + std::to_string(p.omega) +
                       " must equal leaf reflectance + transmittance = " +
                       std::to_string(ph.leaf_rho + ph.leaf_tau) + " for bi-Lambertian leaves";
            if (std::abs(p.kappa1 - 0.5) > 1e-12 || std::abs(p.kappa2) > 1e-12)
                return "vpd bi-Lambertian leaves need the spherical leaf-angle distribution "
                       "(chi_L = 0: kappa1 = 0.5, kappa2 = 0)";
            break;
        default:
            return "vpd phase function kind unknown";
    }
    return {};
}

}  // namespace ararat::brdf
