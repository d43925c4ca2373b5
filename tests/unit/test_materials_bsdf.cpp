// Tests of every model behind the MaterialTable interface (ararat/materials/material_table.hpp,
// bsdf.hpp; docs/physics.md "Materials", docs/validation.md): bi-Lambertian (reflecting only,
// and transmitting with a given P_T), RPV (the three RAMI-IV parameter sets, a strongly forward
// Theta and a nearly isotropic one sampled by the cosine lobe alone), VPD (Henyey-Greenstein,
// Legendre and bi-Lambertian phase functions), mixtures of RPV and Lambertian, and a shading
// normal tilted 20 degrees from the geometric normal (Lambertian and RPV). For each:
//  - chi-square of sample() against pdf() over the whole sphere of wi, with the void samples
//    (sample() false) as one more cell whose expected mass is 1 - integral of pdf (Sidak over
//    every chi-square test of this file), and negative controls that must fail;
//  - weight = eval / pdf for every sample; pdf integrates to 1 - void mass (<= 1);
//  - directional albedo by sampling (E[weight]) and by quadrature of eval agree and are <= 1,
//    at grazing views too; the albedo for light from one direction (the physical bound) <= 1;
//  - reciprocity where the model has it, and VPD's documented lack of it with the hot spot;
//  - non-negativity and finiteness; eval > 0 only where pdf > 0 (no unsampled integrand);
//  - spectral bundles against single-band tables; load-time refusals naming the material.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/materials/bsdf.hpp"
#include "ararat/materials/material_table.hpp"
#include "ararat/materials/rpv.hpp"
#include "ararat/materials/vpd.hpp"
#include "catch.hpp"
#include "stat_util.hpp"

using namespace ararat;

namespace {

// ---------------------------------------------------------------------------------------------
// The models under test

const WavebandSet kBands = WavebandSet::impulses({650.0, 860.0});
constexpr std::size_t kNB = 2;

Tabulated constant(double v) { return Tabulated{{550.0}, {v}}; }
Tabulated two_bands(double a, double b) { return Tabulated{{650.0, 860.0}, {a, b}}; }

PathWavelengths band_wavelengths(const std::vector<double>& nm) {
    PathWavelengths w;
    for (std::size_t i = 0; i < nm.size(); ++i) w.nm[i] = float(nm[i]);
    return w;
}
const PathWavelengths kWl = band_wavelengths({650.0, 860.0});

const Vec3r kNg{0, 0, 1};  // the geometric normal of every test surface
/// The shading normal of the tilted cases: 20 degrees from ng towards azimuth 120 degrees (of
/// the x-y plane), perpendicular to the views' azimuth (30 degrees), so every tested view stays
/// above the shading hemisphere (cos = cos(theta_o) cos 20).
const Vec3r kTilted{Real(std::sin(radians(20.0)) * std::cos(radians(120.0))),
                    Real(std::sin(radians(20.0)) * std::sin(radians(120.0))),
                    Real(std::cos(radians(20.0)))};

struct Model {
    std::string name;
    std::shared_ptr<MaterialTable> table;
    std::uint32_t m = 0;
    Vec3r ns = kNg;
    bool reciprocal = true;
    bool vpd = false;
    const brdf::RpvParams* rpv = nullptr;  ///< an untilted RPV model: its parameters
};

/// The three parameter sets of tests/data/rpv/rami4_rpv_sza20.csv, a strongly forward Theta and
/// a Theta small enough (|Theta| < 0.05) to be sampled by the cosine lobe alone.
const brdf::RpvParams kRpvSets[5] = {{0.10, 0.60, -0.20, 0.10},
                                     {0.70, 0.95, 0.10, 0.70},
                                     {0.75, 0.95, 0.15, 0.75},
                                     {0.20, 0.80, 0.40, 0.20},
                                     {0.30, 1.20, 0.02, 0.50}};
const char* const kRpvNames[5] = {"rpv RAMI-IV set 1", "rpv RAMI-IV set 2", "rpv RAMI-IV set 3",
                                  "rpv forward Theta 0.4",
                                  "rpv Theta 0.02 (cosine lobe only), k 1.2"};
const brdf::RpvParams* const kRami = kRpvSets;

std::uint32_t add_rpv(MaterialTable& t, const std::string& name, const brdf::RpvParams& p) {
    return t.add_rpv(name, constant(p.rho0), constant(p.k), constant(p.theta), constant(p.rhoc),
                     "test");
}

brdf::VpdParams vpd_hg() {
    brdf::VpdParams p;
    p.phase = brdf::VpdPhase::henyey_greenstein(-0.2);
    p.lambda = 1.0;
    p.radius = 0.05;
    return p;  // multiple and hotspot on (the defaults)
}
brdf::VpdParams vpd_legendre() {
    brdf::VpdParams p;
    p.phase = brdf::VpdPhase::legendre(-0.5);
    const brdf::VpdKappas k = brdf::vpd_kappas_from_chi(-0.3);  // kappa2 != 0
    p.kappa1 = k.kappa1;
    p.kappa2 = k.kappa2;
    p.lambda = 0.5;
    p.radius = 0.1;
    return p;
}
/// Bi-Lambertian leaves 0.5 / 0.25: omega = 0.75 is exact in float (see the failing test at the
/// end of this file for 0.45 / 0.4).
brdf::VpdParams vpd_leaves() {
    brdf::VpdParams p;
    p.phase = brdf::VpdPhase::bilambertian(0.5, 0.25);
    p.lambda = 2.0;
    p.radius = 0.02;
    return p;
}

Model make(const std::string& name, const std::function<std::uint32_t(MaterialTable&)>& add,
           Vec3r ns = kNg, bool reciprocal = true, bool vpd = false) {
    Model md;
    md.name = name;
    md.table = std::make_shared<MaterialTable>(kBands);
    md.m = add(*md.table);
    md.ns = ns;
    md.reciprocal = reciprocal;
    md.vpd = vpd;
    return md;
}

/// The models under test, each built on first use (a process that tests one model builds one).
const std::vector<std::function<Model()>>& factories() {
    static const std::vector<std::function<Model()>> all = [] {
        std::vector<std::function<Model()>> v;
        v.push_back([] {
            return make("bi-Lambertian reflecting only (rho 0.5 / 0.8)", [](MaterialTable& t) {
                return t.add_lambertian("soil", two_bands(0.5, 0.8), {}, -1, "test");
            });
        });
        v.push_back([] {
            return make("bi-Lambertian rho 0.45 tau 0.4 P_T 0.3", [](MaterialTable& t) {
                return t.add_lambertian("leaf", constant(0.45), constant(0.4), 0.3, "test");
            });
        });
        for (int i = 0; i < 5; ++i)
            v.push_back([i] {
                Model md = make(kRpvNames[i],
                                [i](MaterialTable& t) { return add_rpv(t, "rpv", kRpvSets[i]); });
                md.rpv = &kRpvSets[i];
                return md;
            });
        v.push_back([] {
            return make(
                "vpd HG -0.2 omega 0.3/0.9, multiple, hot spot",
                [](MaterialTable& t) {
                    return t.add_vpd("vpd_hg", two_bands(0.3, 0.9), vpd_hg(), "test");
                },
                kNg, false, true);
        });
        v.push_back([] {
            return make(
                "vpd Legendre a1 -0.5 chi -0.3 omega 0.95",
                [](MaterialTable& t) {
                    return t.add_vpd("vpd_leg", constant(0.95), vpd_legendre(), "test");
                },
                kNg, false, true);
        });
        v.push_back([] {
            return make(
                "vpd bi-Lambertian leaves 0.5/0.25",
                [](MaterialTable& t) {
                    return t.add_vpd("vpd_leaf", constant(0.75), vpd_leaves(), "test");
                },
                kNg, false, true);
        });
        v.push_back([] {
            return make("mix 0.6 rpv set 1 + 0.4 Lambertian 0.3", [](MaterialTable& t) {
                const std::uint32_t r = add_rpv(t, "rpv", kRami[0]);
                const std::uint32_t l = t.add_lambertian("soil", constant(0.3), {}, -1, "test");
                return t.add_mix("mix", {r, l}, {0.6, 0.4}, "test");
            });
        });
        v.push_back([] {
            return make("mix 1 rpv set 2 + 3 bi-Lambertian 0.45/0.4", [](MaterialTable& t) {
                const std::uint32_t r = add_rpv(t, "rpv", kRami[1]);
                const std::uint32_t l =
                    t.add_lambertian("leaf", constant(0.45), constant(0.4), -1, "test");
                return t.add_mix("mix", {r, l}, {1.0, 3.0}, "test");
            });
        });
        v.push_back([] {
            return make(
                "bi-Lambertian 0.45/0.4 P_T 0.3, shading normal tilted 20 deg",
                [](MaterialTable& t) {
                    return t.add_lambertian("leaf", constant(0.45), constant(0.4), 0.3, "test");
                },
                kTilted);
        });
        v.push_back([] {
            return make(
                "rpv RAMI-IV set 1, shading normal tilted 20 deg",
                [](MaterialTable& t) { return add_rpv(t, "rpv", kRami[0]); }, kTilted);
        });
        return v;
    }();
    return all;
}
std::size_t model_count() { return factories().size(); }
const Model& model(std::size_t k) {
    static std::vector<std::unique_ptr<Model>> built(model_count());
    if (!built.at(k)) built[k] = std::make_unique<Model>(factories()[k]());
    return *built[k];
}

/// The view wo at zenith theta_deg from ng, azimuth 30 degrees in the x-y plane.
Vec3r view(double theta_deg) {
    const double t = radians(theta_deg), a = radians(30.0);
    return normalize(
        Vec3r(Real(std::sin(t) * std::cos(a)), Real(std::sin(t) * std::sin(a)), Real(std::cos(t))));
}

const double kChi2Views[] = {0.0, 40.0, 75.0};
const double kEnergyViews[] = {0.0, 40.0, 75.0, 80.0, 85.0};
constexpr int kChi2Tests = 14 * 3;  // the models x kChi2Views
const double kAlpha = test::sidak_alpha(1e-3, kChi2Tests);

// ---------------------------------------------------------------------------------------------
// One pass: n samples of sample() binned over the sphere against pdf() integrated per cell

constexpr int kZBins = 32, kPhiBins = 32;  // cells in (z = cos theta, phi) over the sphere
constexpr int kSub = 12,
              kFine = 96;  // quadrature subcells per cell side: everywhere, at discontinuities
constexpr int kSamples = 200'000;

struct Analysis {
    test::ChiSquareResult chi2;
    double n = 0, n_void = 0;
    double pdf_integral = 0;           ///< integral of pdf over the sphere (quadrature)
    double albedo_quad[kNB] = {0, 0};  ///< integral of eval over the sphere (quadrature)
    RunningStat albedo_mc[kNB];        ///< E[weight], void samples counted as 0
    double worst_weight = 0;           ///< largest |weight - eval/pdf| / max(weight, eval/pdf)
    double worst_pdf = 0;              ///< largest |s.pdf - pdf(s.wi)| / (pdf(s.wi) + 0.1)
    double worst_weight_cos = 1;       ///< |cos_s(wi)| at the worst weight
    int bad = 0;                       ///< samples with non-finite or negative values, non-unit wi
    std::string first_bad;
};

int cell_of(const Vec3r& d) {
    const double z = std::clamp(double(d.z), -1.0, 1.0);
    double phi = std::atan2(double(d.y), double(d.x));
    if (phi < 0) phi += kTwoPi;
    const int iz = std::clamp(int((z + 1.0) * 0.5 * kZBins), 0, kZBins - 1);
    const int ip = std::clamp(int(phi / kTwoPi * kPhiBins), 0, kPhiBins - 1);
    return iz * kPhiBins + ip;
}

struct CellIntegral {
    double pdf = 0, eval[kNB] = {0, 0};
    bool mixed = false;  ///< zero and non-zero values at the subcell midpoints
};

/// Midpoint rule over cell c on sub x sub subcells: the pdf of `density` and eval of `sampler`.
CellIntegral integrate_cell(const Model& sampler, const Shading& sh, const Model& density,
                            const Shading& shd, int c, int sub) {
    CellIntegral out;
    const int cz = c / kPhiBins, cp = c % kPhiBins;
    const double hz = 2.0 / kZBins, hp = kTwoPi / kPhiBins, dz = hz / sub, dp = hp / sub,
                 dw = dz * dp;
    bool zero = false, positive = false;
    for (int i = 0; i < sub; ++i) {
        const double z = -1.0 + cz * hz + (i + 0.5) * dz, r = std::sqrt(std::max(0.0, 1.0 - z * z));
        for (int j = 0; j < sub; ++j) {
            const double phi = cp * hp + (j + 0.5) * dp;
            const Vec3r d(Real(r * std::cos(phi)), Real(r * std::sin(phi)), Real(z));
            const double p = density.table->pdf(density.m, shd, d);
            const SpectralBundle f = sampler.table->eval(sampler.m, sh, d, kWl);
            out.pdf += p * dw;
            for (std::size_t b = 0; b < kNB; ++b) out.eval[b] += double(f[b]) * dw;
            const bool nonzero = p > 0 || !f.is_black();
            positive |= nonzero;
            zero |= !nonzero || !(p > 0) || f.is_black();
        }
    }
    out.mixed = zero && positive;
    return out;
}

std::vector<CellIntegral> integrate_cells(const Model& sampler, const Shading& sh,
                                          const Model& density, const Shading& shd, int sub) {
    std::vector<CellIntegral> out(std::size_t(kZBins * kPhiBins));
    for (int c = 0; c < kZBins * kPhiBins; ++c)
        out[std::size_t(c)] = integrate_cell(sampler, sh, density, shd, c, sub);
    return out;
}

/// Samples `sampler` at view wo; the expected counts come from `density`'s pdf (the same
/// model, or a deliberately different one for the negative controls).
Analysis analyse(const Model& sampler, const Model& density, const Vec3r& wo, int n,
                 std::uint64_t seed) {
    Analysis a;
    const int cells = kZBins * kPhiBins;
    std::vector<double> expected(std::size_t(cells) + 1, 0.0),
        observed(std::size_t(cells) + 1, 0.0);
    const Shading sh = Shading::make(wo, kNg, sampler.ns);
    const Shading shd = Shading::make(wo, kNg, density.ns);
    // Quadrature: midpoint rule on kSub x kSub subcells of every cell (solid angle = dz dphi).
    // A cell where the pdf or eval is zero at some subcell midpoints and not at others holds a
    // discontinuity (a horizon; the tilted shading normal's crosses cells): it and its
    // neighbours (a discontinuity may cut only a sliver of a cell) are integrated again on
    // kFine x kFine subcells.
    const std::vector<CellIntegral> coarse = integrate_cells(sampler, sh, density, shd, kSub);
    std::vector<char> mixed(std::size_t(cells), 0);
    for (int c = 0; c < cells; ++c)
        if (coarse[std::size_t(c)].mixed) {
            const int cz = c / kPhiBins, cp = c % kPhiBins;
            for (int dz = -1; dz <= 1; ++dz)
                for (int dp = -1; dp <= 1; ++dp) {
                    const int z = cz + dz, p = (cp + dp + kPhiBins) % kPhiBins;
                    if (z >= 0 && z < kZBins) mixed[std::size_t(z * kPhiBins + p)] = 1;
                }
        }
    for (int c = 0; c < cells; ++c) {
        const CellIntegral ci = mixed[std::size_t(c)]
                                    ? integrate_cell(sampler, sh, density, shd, c, kFine)
                                    : coarse[std::size_t(c)];
        expected[std::size_t(c)] = ci.pdf * n;
        a.pdf_integral += ci.pdf;
        for (std::size_t b = 0; b < kNB; ++b) a.albedo_quad[b] += ci.eval[b];
    }
    expected[std::size_t(cells)] = std::max(0.0, 1.0 - a.pdf_integral) * n;
    RngStream rng(seed, 0, 0, 0);
    for (int i = 0; i < n; ++i) {
        const float u0 = rng.next_float(), u1 = rng.next_float(), u2 = rng.next_float();
        BsdfSample s;
        a.n += 1;
        if (!sampler.table->sample(sampler.m, sh, u0, u1, u2, kWl, s)) {
            a.n_void += 1;
            observed[std::size_t(cells)] += 1;
            for (std::size_t b = 0; b < kNB; ++b) a.albedo_mc[b].add(0.0);
            continue;
        }
        observed[std::size_t(cell_of(s.wi))] += 1;
        const SpectralBundle e = sampler.table->eval(sampler.m, sh, s.wi, kWl);
        const double p = sampler.table->pdf(sampler.m, sh, s.wi);
        const bool finite = std::isfinite(s.pdf) && s.pdf > 0 && std::isfinite(p) && p > 0 &&
                            std::abs(double(length(s.wi)) - 1.0) < 1e-5;
        bool ok = finite;
        for (std::size_t b = 0; b < kNB; ++b) {
            ok = ok && std::isfinite(s.weight[b]) && s.weight[b] >= 0.f;
            const double w = s.weight[b], q = double(e[b]) / p, m = std::max(w, q);
            if (m > 0) {
                const double rel = std::abs(w - q) / m;
                if (rel > a.worst_weight) {
                    a.worst_weight = rel;
                    a.worst_weight_cos = std::abs(double(dot(s.wi, sh.frame.n)));
                }
            }
            a.albedo_mc[b].add(w);
        }
        // (a Lambertian's s.pdf takes the cosine from the sampled local direction, pdf() from the
        // world direction: equal to float rounding of a cosine, ~1e-7 absolute)
        if (p > 0) a.worst_pdf = std::max(a.worst_pdf, std::abs(double(s.pdf) - p) / (p + 0.1));
        if (!ok) {
            if (a.bad == 0)
                a.first_bad = "wi " + std::to_string(s.wi.x) + " " + std::to_string(s.wi.y) + " " +
                              std::to_string(s.wi.z) + " pdf " + std::to_string(s.pdf) +
                              " weight " + std::to_string(s.weight[0]);
            ++a.bad;
        }
    }
    a.chi2 = test::chi_square(observed, expected);
    return a;
}

/// Albedo for light from wl (the directional-hemispherical reflectance, the physical bound):
/// integral over viewer directions wo of f(wl -> wo) |cos_s(wo)|, by the midpoint rule on the
/// same grid as analyse(); f = eval(wo; wi = wl) / |cos_s(wl)| with the frame built for each wo,
/// over the viewer directions above their shading hemisphere.
void albedo_for_light(const Model& md, const Vec3r& wl, double out[kNB]) {
    const int nz = kZBins * kSub, np = kPhiBins * kSub;
    const double dz = 2.0 / nz, dp = kTwoPi / np, dw = dz * dp;
    for (std::size_t b = 0; b < kNB; ++b) out[b] = 0;
    for (int iz = 0; iz < nz; ++iz) {
        const double z = -1.0 + (iz + 0.5) * dz, r = std::sqrt(std::max(0.0, 1.0 - z * z));
        for (int ip = 0; ip < np; ++ip) {
            const double phi = (ip + 0.5) * dp;
            const Vec3r wo(Real(r * std::cos(phi)), Real(r * std::sin(phi)), Real(z));
            const Shading sh = Shading::make(wo, kNg, md.ns);
            // viewer directions below the shading hemisphere are left out (as bsdf_value does)
            const double ci = std::abs(double(dot(wl, sh.frame.n))),
                         co = double(dot(wo, sh.frame.n));
            if (!(ci > 0) || !(co > 0)) continue;
            const SpectralBundle f = md.table->eval(md.m, sh, wl, kWl);
            for (std::size_t b = 0; b < kNB; ++b) out[b] += double(f[b]) / ci * co * dw;
        }
    }
}

std::string describe(const Model& md, double theta_deg) {
    return md.name + " at view zenith " + std::to_string(int(theta_deg));
}

/// Every per-view check of model k: at the chi-square views (0, 40, 75 degrees) the chi-square
/// of sample() against pdf(), weight = eval / pdf, the pdf's integral against the void mass; at
/// every view (also 80, 85 degrees) the directional albedo by sampling and by quadrature.
void check_model(std::size_t k, const char* name) {
    REQUIRE(model_count() * std::size(kChi2Views) == std::size_t(kChi2Tests));
    const Model& md = model(k);
    REQUIRE(md.name == name);
    for (double th : kEnergyViews) {
        const Analysis a = analyse(md, md, view(th), kSamples, 1000 + 17 * k + std::uint64_t(th));
        const bool chi2_view =
            std::find(std::begin(kChi2Views), std::end(kChi2Views), th) != std::end(kChi2Views);
        if (chi2_view) {
            // sample() against pdf() over the sphere, the void samples as one more cell
            INFO(describe(md, th) << ": chi2 " << a.chi2.statistic << " dof " << a.chi2.dof << " p "
                                  << a.chi2.p_value << " (threshold p " << kAlpha << "); void "
                                  << a.n_void / a.n << " expected " << 1 - a.pdf_integral);
            CHECK(a.chi2.dof >= 100);
            CHECK(a.chi2.p_value > kAlpha);
        }
        if (chi2_view) {
            // every sample's weight is eval / pdf, its pdf is pdf(wi), its values finite
            INFO(describe(md, th) << ": worst |weight - eval/pdf| / weight " << a.worst_weight
                                  << " (at |cos_s| " << a.worst_weight_cos
                                  << "), worst |s.pdf - pdf(wi)| / (pdf + 0.1) " << a.worst_pdf
                                  << "; " << a.bad << " bad samples, first " << a.first_bad);
            CHECK(a.bad == 0);
            CHECK(a.worst_weight < 1e-5);
            CHECK(a.worst_pdf < 1e-5);
        }
        if (chi2_view) {
            // pdf integrates to 1 - the void mass, never above 1
            const double v = a.n_void / a.n, se = std::sqrt(std::max(v, 1.0 / a.n) * (1 - v) / a.n);
            INFO(describe(md, th) << ": integral of pdf " << a.pdf_integral << ", void fraction "
                                  << v << " +- " << se);
            CHECK(a.pdf_integral <= 1.0 + 2e-4);
            CHECK(std::abs((1.0 - a.pdf_integral) - v) <= 4 * se + 2e-4);
            if (k < 2) {
                // the cosine lobes of an untilted bi-Lambertian material lose nothing
                CHECK(a.n_void == 0);
                CHECK(std::abs(a.pdf_integral - 1.0) < 1e-4);
            }
        }
        // directional albedo: E[weight] = quadrature of eval over the sphere, <= 1
        double light[kNB];
        albedo_for_light(md, view(th), light);
        for (std::size_t b = 0; b < kNB; ++b) {
            const double mc = a.albedo_mc[b].mean, se = a.albedo_mc[b].stderr_mean(),
                         q = a.albedo_quad[b];
            INFO(describe(md, th) << " band " << b << ": E[weight] " << mc << " +- " << se
                                  << ", quadrature " << q
                                  << "; albedo for light from that direction " << light[b]);
            CHECK(se < 0.01 * std::max(mc, 0.01));
            CHECK(std::abs(mc - q) <= 4 * std::sqrt(se * se + 1e-4 * 1e-4));
            CHECK(q <= 1.0 + 1e-4);
            CHECK(mc <= 1.0 + 4 * se);
            CHECK(light[b] <= 1.0 + 1e-4);
            // reciprocal models: the two albedos are one integral
            if (md.reciprocal) CHECK(std::abs(light[b] - q) <= 2e-4 + 1e-3 * q);
            // the quadrature itself, against rpv.hpp's graded Gauss-Legendre albedo
            if (md.rpv) {
                const double ref = brdf::rpv_directional_albedo(*md.rpv, std::cos(radians(th)));
                INFO("rpv_directional_albedo " << ref);
                CHECK(std::abs(q - ref) < 5e-4);
            }
        }
    }
}

}  // namespace

// One test case per model (ctest runs each in its own process, in parallel). The names are
// those of factories(); kChi2Tests counts their chi-square tests for the Sidak correction.
#define ARARAT_MODEL_TEST(k, name)                                                                 \
    TEST_CASE("table: " name ": sample() vs pdf() (chi-square), weight = eval / pdf, albedo <= 1", \
              "[materials][table][chi2]") {                                                        \
        check_model(k, name);                                                                      \
    }
ARARAT_MODEL_TEST(0, "bi-Lambertian reflecting only (rho 0.5 / 0.8)")
ARARAT_MODEL_TEST(1, "bi-Lambertian rho 0.45 tau 0.4 P_T 0.3")
ARARAT_MODEL_TEST(2, "rpv RAMI-IV set 1")
ARARAT_MODEL_TEST(3, "rpv RAMI-IV set 2")
ARARAT_MODEL_TEST(4, "rpv RAMI-IV set 3")
ARARAT_MODEL_TEST(5, "rpv forward Theta 0.4")
ARARAT_MODEL_TEST(6, "rpv Theta 0.02 (cosine lobe only), k 1.2")
ARARAT_MODEL_TEST(7, "vpd HG -0.2 omega 0.3/0.9, multiple, hot spot")
ARARAT_MODEL_TEST(8, "vpd Legendre a1 -0.5 chi -0.3 omega 0.95")
ARARAT_MODEL_TEST(9, "vpd bi-Lambertian leaves 0.5/0.25")
ARARAT_MODEL_TEST(10, "mix 0.6 rpv set 1 + 0.4 Lambertian 0.3")
ARARAT_MODEL_TEST(11, "mix 1 rpv set 2 + 3 bi-Lambertian 0.45/0.4")
ARARAT_MODEL_TEST(12, "bi-Lambertian 0.45/0.4 P_T 0.3, shading normal tilted 20 deg")
ARARAT_MODEL_TEST(13, "rpv RAMI-IV set 1, shading normal tilted 20 deg")
#undef ARARAT_MODEL_TEST

TEST_CASE("table: the chi-square test rejects a wrong pdf (negative controls)",
          "[materials][table][chi2]") {
    // 1. the transmitting Lambertian sampled with P_T 0.3, its pdf taken with P_T 0.33
    const Model wrong_pt = make("P_T 0.33", [](MaterialTable& t) {
        return t.add_lambertian("leaf", constant(0.45), constant(0.4), 0.33, "test");
    });
    // 2. RPV set 1 (Theta -0.2: half of the samples from an HG lobe) against a pure cosine pdf
    const Model cosine = make("cosine", [](MaterialTable& t) {
        return t.add_lambertian("soil", constant(0.5), {}, -1, "test");
    });
    // 3. RPV set 1 against the pdf of Theta -0.3 (an HG lobe asymmetry off by 0.1)
    const Model wrong_g = make("Theta -0.3", [](MaterialTable& t) {
        return add_rpv(t, "rpv", {0.10, 0.60, -0.30, 0.10});
    });
    // 4. the tilted Lambertian against the untilted one (ignores the void samples' mass)
    const std::pair<const Model*, const Model*> controls[] = {{&model(1), &wrong_pt},
                                                              {&model(2), &cosine},
                                                              {&model(2), &wrong_g},
                                                              {&model(12), &model(1)}};
    std::uint64_t seed = 77;
    for (const auto& [sampler, density] : controls) {
        const Analysis a = analyse(*sampler, *density, view(40.0), kSamples, ++seed);
        INFO(sampler->name << " against the pdf of " << density->name << ": chi2 "
                           << a.chi2.statistic << " dof " << a.chi2.dof << " p " << a.chi2.p_value);
        CHECK(a.chi2.p_value < 1e-10);
    }
}

namespace {

Vec3r random_direction(RngStream& r) {
    return sample_uniform_sphere<Real>(Real(r.next_float()), Real(r.next_float()));
}

/// f(wi -> wo) = eval / |cos_s(wi)| with the frame of viewer wo; -1 when wi's cosine is not
/// consistent with its side (f undefined there).
double bsdf_value(const Model& md, const Vec3r& wo, const Vec3r& wi, std::size_t band) {
    const Shading sh = Shading::make(wo, kNg, md.ns);
    const double c = double(lobe::consistent_cos(sh, wi, sh.transmits(wi)));
    const double co = double(lobe::consistent_cos(sh, wo, false));
    if (!(c > 1e-2) || !(co > 1e-2)) return -1;
    return double(md.table->eval(md.m, sh, wi, kWl)[band]) / c;
}

}  // namespace

TEST_CASE(
    "table: reciprocity f(wi, wo) = f(wo, wi) of Lambertian, RPV and mixtures; VPD's hot spot "
    "breaks it",
    "[materials][table][reciprocity]") {
    RngStream r(4242, 0, 0, 0);
    for (std::size_t k = 0; k < model_count(); ++k) {
        const Model& md = model(k);
        if (md.vpd) continue;
        double worst = 0;
        int compared = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3r a = random_direction(r), b = random_direction(r);
            for (std::size_t band = 0; band < kNB; ++band) {
                const double ab = bsdf_value(md, a, b, band), ba = bsdf_value(md, b, a, band);
                if (ab < 0 || ba < 0) continue;
                ++compared;
                worst = std::max(worst, std::abs(ab - ba) / std::max({ab, ba, 1e-6}));
            }
        }
        INFO(md.name << ": " << compared << " pairs, worst relative asymmetry " << worst);
        CHECK(compared > 10000);
        CHECK(worst < 1e-4);
    }
    // VPD is not reciprocal with the hot spot on (V uses muv and kappa_v only; vpd.hpp), and is
    // with the hot spot off and kappa2 = 0 (the HG and bi-Lambertian sets; Legendre has chi -0.3)
    for (std::size_t k = 0; k < model_count(); ++k) {
        const Model& md = model(k);
        if (!md.vpd) continue;
        double worst = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3r a = random_direction(r), b = random_direction(r);
            const double ab = bsdf_value(md, a, b, 1), ba = bsdf_value(md, b, a, 1);
            if (ab > 0 && ba > 0) worst = std::max(worst, std::abs(ab - ba) / std::max(ab, ba));
        }
        INFO(md.name << ": worst relative asymmetry " << worst);
        CHECK(worst > 5e-3);
    }
    for (brdf::VpdParams p : {vpd_hg(), vpd_leaves()}) {
        p.hotspot = false;
        const Model md = make("vpd without hot spot", [&p](MaterialTable& t) {
            return t.add_vpd(
                "v", constant(p.phase.kind == brdf::VpdPhaseKind::bilambertian ? 0.75 : 0.9), p,
                "test");
        });
        double worst = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3r a = random_direction(r), b = random_direction(r);
            const double ab = bsdf_value(md, a, b, 0), ba = bsdf_value(md, b, a, 0);
            if (ab >= 0 && ba >= 0)
                worst = std::max(worst, std::abs(ab - ba) / std::max({ab, ba, 1e-6}));
        }
        INFO("vpd phase kind " << int(p.phase.kind)
                               << " without hot spot: worst relative asymmetry " << worst);
        CHECK(worst < 1e-4);
    }
}

TEST_CASE(
    "table: eval, pdf and sampled weights are non-negative and finite; eval > 0 only where pdf > 0",
    "[materials][table]") {
    RngStream r(99, 0, 0, 0);
    for (std::size_t k = 0; k < model_count(); ++k) {
        const Model& md = model(k);
        int bad = 0, unsampled = 0, samples = 0;
        std::string first;
        for (int i = 0; i < 20000; ++i) {
            // any view (Shading::make turns ng towards it), grazing ones included
            Vec3r wo = random_direction(r);
            if (i % 10 == 0) wo = normalize(Vec3r(wo.x, wo.y, wo.z * Real(1e-3)));
            const Shading sh = Shading::make(wo, kNg, md.ns);
            const Vec3r wi = random_direction(r);
            const SpectralBundle f = md.table->eval(md.m, sh, wi, kWl);
            const float p = md.table->pdf(md.m, sh, wi);
            bool ok = std::isfinite(p) && p >= 0.f;
            for (std::size_t b = 0; b < kNB; ++b) ok = ok && std::isfinite(f[b]) && f[b] >= 0.f;
            if (!f.is_black() && !(p > 0.f)) ++unsampled;
            BsdfSample s;
            if (md.table->sample(md.m, sh, r.next_float(), r.next_float(), r.next_float(), kWl,
                                 s)) {
                ++samples;
                ok = ok && std::isfinite(s.pdf) && s.pdf > 0.f &&
                     std::abs(double(length(s.wi)) - 1.0) < 1e-5;
                for (std::size_t b = 0; b < kNB; ++b)
                    ok = ok && std::isfinite(s.weight[b]) && s.weight[b] >= 0.f;
            }
            if (!ok && bad++ == 0)
                first = "wo " + std::to_string(wo.x) + " " + std::to_string(wo.y) + " " +
                        std::to_string(wo.z) + " wi " + std::to_string(wi.x) + " " +
                        std::to_string(wi.y) + " " + std::to_string(wi.z);
        }
        INFO(md.name << ": " << bad << " bad values (first: " << first << "), " << unsampled
                     << " directions with eval > 0 and pdf 0, " << samples << " samples");
        CHECK(bad == 0);
        CHECK(unsampled == 0);
        CHECK(samples > 2000);
    }
}

TEST_CASE("table: a bundle of 3 bands gives the per-band values of 3 single-band tables (rpv, vpd)",
          "[materials][table][spectral]") {
    const std::vector<double> nm{500.0, 650.0, 860.0};
    const WavebandSet b3 = WavebandSet::impulses(nm);
    const PathWavelengths w3 = band_wavelengths(nm);
    const Tabulated rho0{nm, {0.05, 0.1, 0.4}}, k{nm, {0.6, 0.75, 0.9}}, th{nm, {-0.2, -0.1, 0.05}},
        rc{nm, {0.05, 0.2, 0.3}}, omega{nm, {0.2, 0.5, 0.9}};
    MaterialTable t3(b3);
    const std::uint32_t r3 = t3.add_rpv("rpv", rho0, k, th, rc, "test");
    const std::uint32_t v3 = t3.add_vpd("vpd", omega, vpd_hg(), "test");
    std::vector<MaterialTable> singles;
    for (double c : nm) {
        singles.emplace_back(WavebandSet::impulses({c}));
        singles.back().add_rpv("rpv", rho0, k, th, rc, "test");
        singles.back().add_vpd("vpd", omega, vpd_hg(), "test");
    }
    RngStream r(5, 0, 0, 0);
    for (std::uint32_t which : {r3, v3}) {
        double worst_eval = 0, worst_weight = 0;
        int nonzero = 0;
        for (int i = 0; i < 20000; ++i) {
            const Vec3r wo = random_direction(r), wi = random_direction(r);
            const Shading sh = Shading::make(wo, kNg, kNg);
            const SpectralBundle f3 = t3.eval(which, sh, wi, w3);
            REQUIRE(f3.size() == 3);
            BsdfSample s;
            const bool sampled =
                t3.sample(which, sh, r.next_float(), r.next_float(), r.next_float(), w3, s);
            for (std::size_t b = 0; b < 3; ++b) {
                const PathWavelengths w1 = band_wavelengths({nm[b]});
                const float f1 = singles[b].eval(which, sh, wi, w1)[0];
                nonzero += f1 > 0;
                worst_eval = std::max(
                    worst_eval, std::abs(double(f3[b]) - double(f1)) / std::max(1e-30, double(f1)));
                if (sampled) {
                    // one pdf (the band-averaged lobe) for all bands; per-band values of the single
                    // tables
                    const double q = double(singles[b].eval(which, sh, s.wi, w1)[0]) /
                                     double(t3.pdf(which, sh, s.wi));
                    if (q > 0)
                        worst_weight =
                            std::max(worst_weight, std::abs(double(s.weight[b]) - q) / q);
                }
            }
        }
        INFO((which == r3 ? "rpv" : "vpd")
             << ": worst eval difference " << worst_eval << ", worst weight " << worst_weight
             << ", " << nonzero << " non-zero values");
        CHECK(nonzero > 10000);
        CHECK(worst_eval == 0.0);
        CHECK(worst_weight < 1e-5);
    }
    // an RSR run stores spectra on a 1 nm grid: at any wavelength of a path the per-band values
    // are those of an impulse table at that wavelength (the spectra are linear between whole nm).
    // (rho0 varies only near the ends: add_rpv checks the albedo at every distinct grid value,
    // about 45 ms each.)
    WavebandSet rsr;
    for (auto [lo, hi] : {std::pair{600.0, 640.0}, std::pair{660.0, 700.0}}) {
        Waveband b;
        b.name = "box";
        b.rsr = Tabulated{{lo, hi}, {1.0, 1.0}};
        b.finalize("test");
        rsr.bands.push_back(b);
    }
    MaterialTable tr(rsr);
    REQUIRE(!tr.impulse());
    const Tabulated rho0s{{600.0, 605.0, 695.0, 700.0}, {0.05, 0.15, 0.15, 0.3}},
        ks{{600.0, 603.0, 697.0, 700.0}, {0.8, 0.9, 0.9, 0.95}};
    const std::uint32_t rr = tr.add_rpv("rpv", rho0s, ks, constant(-0.1), constant(0.2), "test");
    const std::pair<double, double> path_nm[] = {
        {601.3, 695.5}, {603.75, 697.25}, {604.5, 699.9}, {620.0, 680.2}};
    double worst = 0;
    for (const auto& [w0, w1] : path_nm) {
        MaterialTable one(WavebandSet::impulses({w0, w1}));
        const std::uint32_t o =
            one.add_rpv("rpv", rho0s, ks, constant(-0.1), constant(0.2), "test");
        const PathWavelengths wl = band_wavelengths({w0, w1});
        for (int i = 0; i < 2000; ++i) {
            const Vec3r wo = random_direction(r), wi = random_direction(r);
            const Shading sh = Shading::make(wo, kNg, kNg);
            const SpectralBundle f = tr.eval(rr, sh, wi, wl), g = one.eval(o, sh, wi, wl);
            for (std::size_t b = 0; b < 2; ++b)
                if (g[b] > 0)
                    worst = std::max(worst, std::abs(double(f[b]) - double(g[b])) / double(g[b]));
        }
    }
    INFO("RSR table against impulse tables: worst relative difference " << worst);
    CHECK(worst < 1e-5);
}

TEST_CASE(
    "table: parameters that create energy or cannot scatter are refused at load, naming the "
    "material",
    "[materials][table][errors]") {
    MaterialTable t(kBands);
    auto message = [](const std::function<void()>& f) -> std::string {
        try {
            f();
        } catch (const JobError& e) {
            return e.what();
        } catch (...) {
            return "(not a JobError)";
        }
        return "(nothing thrown)";
    };
    // RPV: albedo > 1 even at normal incidence
    std::string m = message([&] { add_rpv(t, "glowing", {0.9, 0.3, -0.3, 0.9}); });
    INFO("rpv: " << m);
    CHECK(m.find("material 'glowing'") != std::string::npos);
    CHECK(m.find("energy") != std::string::npos);
    m = message([&] {
        t.add_rpv("glowing", constant(0.9), constant(0.3), constant(-0.3), {},
                  "lib.matlib:3");  // rhoc = rho0
    });
    INFO("rpv (rhoc defaulted): " << m);
    CHECK(m.rfind("lib.matlib:3: material 'glowing'", 0) == 0);
    // only one band bad: refused, naming its wavelength
    m = message([&] {
        t.add_rpv("half", two_bands(0.1, 0.9), two_bands(0.6, 0.3), constant(-0.3), {}, "test");
    });
    INFO("rpv, one bad band: " << m);
    CHECK(m.find("material 'half' at 860") != std::string::npos);
    m = message([&] { add_rpv(t, "theta1", {0.1, 0.8, 1.0, 0.1}); });
    CHECK(m.find("material 'theta1'") != std::string::npos);
    // VPD: omega = 1 with multiple scattering creates energy; without it, it loads
    brdf::VpdParams white;
    white.phase = brdf::VpdPhase::henyey_greenstein(0.0);
    m = message([&] { t.add_vpd("white", constant(1.0), white, "test"); });
    INFO("vpd: " << m);
    CHECK(m.find("material 'white'") != std::string::npos);
    CHECK(m.find("energy") != std::string::npos);
    CHECK(m.find("multiple=0") != std::string::npos);
    white.multiple = false;
    CHECK_NOTHROW(t.add_vpd("white_single", constant(1.0), white, "test"));
    m = message([&] {
        brdf::VpdParams p = vpd_hg();
        t.add_vpd("overbright", constant(1.2), p, "test");
    });
    CHECK(m.find("material 'overbright'") != std::string::npos);
    // mix: no transparent or mapped components, positive weights
    const std::uint32_t glass = t.add_transparent("glass");
    const std::uint32_t soil = t.add_lambertian("soil", constant(0.2), {}, -1, "test");
    m = message([&] { t.add_mix("blend", {soil, glass}, {0.5, 0.5}, "test"); });
    INFO("mix: " << m);
    CHECK(m.find("material 'blend'") != std::string::npos);
    CHECK(m.find("transparent 'glass'") != std::string::npos);
    MaterialMap map;
    map.cols = map.rows = 1;
    map.texels = {soil};
    const std::uint32_t mapped = t.reserve_matmap("map");
    t.set_matmap(mapped, map, "test");
    m = message([&] { t.add_mix("blend2", {soil, mapped}, {0.5, 0.5}, "test"); });
    CHECK(m.find("material map 'map'") != std::string::npos);
    m = message([&] { t.add_mix("blend3", {soil, soil}, {0.5, 0.0}, "test"); });
    CHECK(m.find("material 'blend3'") != std::string::npos);
    // bi-Lambertian: rho + tau > 1, and a P_T that never samples the transmitting side
    m = message([&] { t.add_lambertian("leaf", constant(0.6), constant(0.5), -1, "test"); });
    CHECK(m.find("material 'leaf'") != std::string::npos);
    m = message([&] { t.add_lambertian("leaf2", constant(0.4), constant(0.5), 0.0, "test"); });
    CHECK(m.find("material 'leaf2'") != std::string::npos);
    CHECK(m.find("P_T") != std::string::npos);
}

// MaterialTable stores omega(lambda) as float: bi-Lambertian leaves 0.45 / 0.4 (omega 0.85, not
// exact in float) must still load (vpd_check compares omega with rho + tau to 1e-6).
TEST_CASE("table: vpd bi-Lambertian leaves 0.45 / 0.4 (omega 0.85, not exact in float) load",
          "[materials][table][errors]") {
    MaterialTable t(kBands);
    brdf::VpdParams p = vpd_leaves();
    p.phase = brdf::VpdPhase::bilambertian(0.45, 0.4);
    std::string what;
    try {
        t.add_vpd("leaves", constant(0.85), p, "test");
    } catch (const JobError& e) {
        what = e.what();
    }
    INFO("add_vpd threw: " << what);
    CHECK(what.empty());
}
