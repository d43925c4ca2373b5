#pragma once
/// \file
/// The materials of a run as the integrator sees them (docs/physics.md, "Materials"): a closed
/// set of models behind one interface, evaluated for a whole spectral bundle at once.
///  - bi-Lambertian (`srm`): rho applies when wi and wo are on the same side of the surface,
///    tau otherwise (Lewis & Muller 1992, eq. 8);
///  - Rahman-Pinty-Verstraete (`rpv`, reflection only; materials/rpv.hpp) and Verstraete-Pinty-
///    Dickinson (`vpd`, reflection only, for backgrounds; materials/vpd.hpp), sampled by a
///    cosine lobe mixed with their band-averaged Henyey-Greenstein lobe;
///  - transparent: rays pass through;
///  - mix: a weighted mixture of any of the scattering models (one-sample selection by weight;
///    the pdf is the mixture's);
///  - matmap: an image over (u,v) that selects one of the other materials per texel
///    (resolve() before anything else; transparent texels are cut-outs).
/// The interface is resolve / transparent / eval / pdf / sample (materials/bsdf.hpp for the
/// conventions). One sampling pdf serves all bands: a model samples by its band-averaged lobe
/// and weights per band. Only the materials and bands in use are tabulated (model only what a
/// scene needs): impulse-only runs store values per band; runs with RSR bands resample every
/// spectrum on a 1 nm grid covering all RSR supports.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/materials/bsdf.hpp"
#include "ararat/materials/henyey_greenstein.hpp"
#include "ararat/materials/rpv.hpp"
#include "ararat/materials/vpd.hpp"

namespace ararat {

enum class MaterialKind : std::uint8_t { lambertian, rpv, vpd, transparent, mix, matmap, bump, reflectance_map };

/// The wavelengths one path carries: one per band (the band centre for impulse bands, an RSR
/// sample otherwise).
struct PathWavelengths {
    float nm[kMaxBands] = {};
};

/// A material map: one material index per texel, row-major; row 0 holds v in [0, 1/rows)
/// and column 0 holds u in [0, 1/cols) (docs/scene-format.md, "matmap").
struct MaterialMap {
    int cols = 0, rows = 0;
    std::vector<std::uint32_t> texels;
    std::uint32_t at(Real u, Real v) const {
        const int i = std::clamp(int(v * Real(rows)), 0, rows - 1);
        const int j = std::clamp(int(u * Real(cols)), 0, cols - 1);
        return texels[std::size_t(i) * std::size_t(cols) + std::size_t(j)];
    }
};

/// A reflectance map (`srmmap`): an opaque Lambertian reflector whose reflectance varies over
/// (u,v), texels laid out like MaterialMap, each holding a spectrum tabulated at `nm`
/// (ascending; linear between, constant beyond; one wavelength: every wavelength).
struct ReflectanceMap {
    int cols = 0, rows = 0;
    std::vector<double> nm;
    std::vector<float> rho;  ///< texel-major: texel t = row * cols + col, value (t, w) at t * nm.size() + w
    std::size_t texel(Real u, Real v) const {
        const int i = std::clamp(int(v * Real(rows)), 0, rows - 1);
        const int j = std::clamp(int(u * Real(cols)), 0, cols - 1);
        return std::size_t(i) * std::size_t(cols) + std::size_t(j);
    }
    /// The reflectance of texel t at wavelength x (nm).
    float at(std::size_t t, double x) const {
        const float* r = rho.data() + t * nm.size();
        if (nm.size() == 1 || x <= nm.front()) return r[0];
        if (x >= nm.back()) return r[nm.size() - 1];
        const std::size_t k = std::size_t(std::upper_bound(nm.begin(), nm.end(), x) - nm.begin());
        const double f = (x - nm[k - 1]) / (nm[k] - nm[k - 1]);
        return float(double(r[k - 1]) + f * (double(r[k]) - double(r[k - 1])));
    }
};

/// A bump map: heights (metres) on a grid over (u,v), laid out like MaterialMap, that displace
/// the surface along its normal; only the shading normal changes (docs/physics.md, "Bump
/// maps"). Derivatives by central differences of the bilinear height field, one texel apart.
struct BumpMap {
    int cols = 0, rows = 0;
    std::vector<float> height;  ///< metres, row-major (row = v)
    bool along_u = true, along_v = true;

    /// h at (u, v): bilinear between texel centres, clamped at the edges.
    double at(double u, double v) const {
        const double x = std::clamp(u * cols - 0.5, 0.0, double(cols - 1)), y = std::clamp(v * rows - 0.5, 0.0, double(rows - 1));
        const int j = std::min(int(x), std::max(0, cols - 2)), i = std::min(int(y), std::max(0, rows - 2));
        const double fx = cols > 1 ? x - j : 0.0, fy = rows > 1 ? y - i : 0.0;
        auto h = [&](int a, int b) {
            return double(height[std::size_t(std::min(a, rows - 1)) * std::size_t(cols) + std::size_t(std::min(b, cols - 1))]);
        };
        return (1 - fy) * ((1 - fx) * h(i, j) + fx * h(i, j + 1)) + fy * ((1 - fx) * h(i + 1, j) + fx * h(i + 1, j + 1));
    }

    /// The normal of the displaced surface p + h n at uv, oriented like n (n: the unit shading
    /// normal; dpdu, dpdv: the surface derivatives). n itself where they are not known.
    Vec3r perturb(const Vec3r& n, const Vec2r& uv, const Vec3r& dpdu, const Vec3r& dpdv) const {
        const Vec3d pu(dpdu), pv(dpdv), nd(n);
        const Vec3d c = cross(pu, pv);
        if (!(length_squared(c) > 0)) return n;
        const double du = 1.0 / cols, dv = 1.0 / rows, u = uv.x, v = uv.y;
        const double hu = along_u ? (at(u + du, v) - at(u - du, v)) / (2 * du) : 0.0;
        const double hv = along_v ? (at(u, v + dv) - at(u, v - dv)) / (2 * dv) : 0.0;
        // (pu + hu n) x (pv + hv n) = pu x pv + hv (pu x n) + hu (n x pv)
        Vec3d np = c + cross(pu, nd) * hv + cross(nd, pv) * hu;
        if (dot(c, nd) < 0) np = -np;
        const double len = length(np);
        if (!(len > 0) || !std::isfinite(len)) return n;
        return Vec3r(np * (1.0 / len));
    }
};

class MaterialTable {
public:
    struct Entry {
        std::string name;
        MaterialKind kind = MaterialKind::lambertian;
        float p_transmit = 0.f;  ///< bi-Lambertian: probability of sampling the transmission side
        bool ground = false;     ///< surfaces of this material are ground (single-uncollided tally)
        std::size_t values = 0;  ///< first per-band channel in values_
        std::uint32_t first = 0, count = 0;  ///< mix: components in mix_; matmap: index in maps_;
                                             ///< vpd: index in vpd_
        float lobe_g = 0.f;  ///< rpv, vpd: band-averaged Henyey-Greenstein asymmetry of the sampling lobe
        float lobe_p = 0.f;  ///< probability of sampling that lobe (else cosine-weighted)
    };

    /// bands: the run's wavebands.
    explicit MaterialTable(const WavebandSet& bands) : n_bands_(bands.size()) {
        impulse_ = bands.all_impulse();
        if (!impulse_) {
            double lo = 1e300, hi = -1e300;
            for (const auto& b : bands.bands) {
                if (b.is_impulse()) { lo = std::min(lo, b.centre_nm); hi = std::max(hi, b.centre_nm); }
                else { lo = std::min(lo, b.rsr.x.front()); hi = std::max(hi, b.rsr.x.back()); }
            }
            grid_lo_ = std::floor(lo);
            grid_n_ = std::size_t(std::ceil(hi) - grid_lo_) + 2;
        }
        centres_.reserve(bands.size());
        for (const auto& b : bands.bands) centres_.push_back(b.centre_nm);
    }

    std::size_t size() const { return entries_.size(); }
    std::size_t bands() const { return n_bands_; }
    const Entry& entry(std::uint32_t m) const { return entries_[m]; }
    /// The texel grid (cols, rows) of material m's map (a material map, a reflectance map, or a
    /// bump map over one of them), or (0, 0).
    std::pair<int, int> texel_grid(std::uint32_t m) const {
        if (m >= entries_.size()) return {0, 0};
        if (entries_[m].kind == MaterialKind::bump) m = entries_[m].count;
        if (m < entries_.size() && entries_[m].kind == MaterialKind::reflectance_map)
            return {rmaps_[entries_[m].first].cols, rmaps_[entries_[m].first].rows};
        const MaterialMap* mm = material_map(m);
        return mm ? std::pair<int, int>{mm->cols, mm->rows} : std::pair<int, int>{0, 0};
    }
    /// The material map of material m (a matmap, or a bump over one), or nullptr.
    const MaterialMap* material_map(std::uint32_t m) const {
        if (m >= entries_.size()) return nullptr;
        if (entries_[m].kind == MaterialKind::bump) m = entries_[m].count;
        return m < entries_.size() && entries_[m].kind == MaterialKind::matmap ? &maps_[entries_[m].first] : nullptr;
    }
    /// Marks material m as ground: light scattered once by it is single-uncollided.
    void set_ground(std::uint32_t m, bool ground) { entries_[m].ground = ground; }
    bool impulse() const { return impulse_; }
    /// The wavelengths at which a spectrum is tabulated (band centres, or the 1 nm grid).
    std::vector<double> sample_wavelengths() const {
        if (impulse_) return centres_;
        std::vector<double> w(grid_n_);
        for (std::size_t i = 0; i < grid_n_; ++i) w[i] = grid_lo_ + double(i);
        return w;
    }

    // --- construction -------------------------------------------------------------------

    /// Adds a bi-Lambertian material; p_transmit < 0 selects the default tau/(rho+tau) (band
    /// means). Throws JobError for rho, tau outside [0,1] or rho + tau > 1 at any band centre or
    /// grid wavelength, and for a P_T that would leave a non-black hemisphere unsampled.
    std::uint32_t add_lambertian(const std::string& name, const Tabulated& rho, const Tabulated& tau,
                                 double p_transmit, const std::string& where) {
        Entry e;
        e.name = name;
        const std::size_t n = stored();
        e.values = add_channel(rho);
        add_channel(tau);
        const float* r = values_.data() + e.values;
        const float* t = r + n;
        const std::vector<double> wl = sample_wavelengths();
        for (std::size_t i = 0; i < n; ++i)
            if (!(r[i] >= 0 && r[i] <= 1) || !(t[i] >= 0 && t[i] <= 1) || double(r[i]) + double(t[i]) > 1 + 1e-6)
                throw JobError(where, 0, "material '" + name + "': reflectance " + std::to_string(r[i]) +
                                             " and transmittance " + std::to_string(t[i]) + " at " +
                                             std::to_string(wl[i]) + " nm must be in [0,1] with sum <= 1");
        double sum_r = 0, sum_t = 0;
        for (double c : centres_) {
            sum_r += rho.x.empty() ? 0.0 : rho(c);
            sum_t += tau.x.empty() ? 0.0 : tau(c);
        }
        bool has_t = false, has_r = false;
        double grid_r = 0, grid_t = 0;
        for (std::size_t i = 0; i < n; ++i) {
            has_r |= r[i] > 0.f;
            has_t |= t[i] > 0.f;
            grid_r += r[i];
            grid_t += t[i];
        }
        // black at every band centre but not on the RSR grid: take P_T from the grid (never 0/0)
        if (!(sum_r + sum_t > 0)) { sum_r = grid_r; sum_t = grid_t; }
        double pt;
        if (!has_t) pt = 0.0;
        else if (!has_r) pt = 1.0;
        else if (p_transmit < 0) pt = sum_t / (sum_r + sum_t);
        else pt = p_transmit;
        if ((has_t && pt <= 0.0) || (has_r && pt >= 1.0) || pt < 0 || pt > 1)
            throw JobError(where, 0, "material '" + name + "': P_T = " + std::to_string(pt) +
                                         " never samples a hemisphere that scatters light (need 0 < P_T < 1)");
        // Guard against P_T so close to 0 or 1 that weights explode: clamp into [1e-3, 1-1e-3].
        if (has_t && has_r) pt = std::clamp(pt, 1e-3, 1.0 - 1e-3);
        e.p_transmit = float(pt);
        return push(std::move(e));
    }

    /// Adds an RPV material from its four parameter spectra (rhoc empty: rhoc = rho0).
    /// Throws JobError for parameters that rpv_check refuses (energy: directional albedo > 1 at
    /// some incidence) at any tabulated wavelength.
    std::uint32_t add_rpv(const std::string& name, const Tabulated& rho0, const Tabulated& k, const Tabulated& theta,
                          const Tabulated& rhoc, const std::string& where) {
        Entry e;
        e.name = name;
        e.kind = MaterialKind::rpv;
        e.values = add_channel(rho0);
        add_channel(k);
        add_channel(theta);
        add_channel(rhoc.x.empty() ? rho0 : rhoc);
        const std::size_t n = stored();
        const std::vector<double> wl = sample_wavelengths();
        std::vector<std::array<float, 4>> seen;
        for (std::size_t i = 0; i < n; ++i) {
            const std::array<float, 4> q{values_[e.values + i], values_[e.values + n + i], values_[e.values + 2 * n + i],
                                         values_[e.values + 3 * n + i]};
            if (std::find(seen.begin(), seen.end(), q) != seen.end()) continue;
            seen.push_back(q);
            const std::string msg = brdf::rpv_check({q[0], q[1], q[2], q[3]});
            if (!msg.empty())
                throw JobError(where, 0, "material '" + name + "' at " + std::to_string(wl[i]) + " nm: " + msg);
        }
        set_lobe(e, theta);
        return push(std::move(e));
    }

    /// Adds a VPD material: omega(lambda) and the other (wavelength-independent) parameters in p
    /// (p.omega is ignored). Throws JobError for parameters vpd_check refuses and for a
    /// directional albedo above 1 at the largest omega (the albedo grows with omega).
    std::uint32_t add_vpd(const std::string& name, const Tabulated& omega, brdf::VpdParams p, const std::string& where) {
        Entry e;
        e.name = name;
        e.kind = MaterialKind::vpd;
        e.values = add_channel(omega);
        const std::size_t n = stored();
        float hi = 0.f;
        std::size_t hi_at = 0;
        for (std::size_t i = 0; i < n; ++i) {
            p.omega = values_[e.values + i];
            const std::string msg = brdf::vpd_check(p);
            if (!msg.empty())
                throw JobError(where, 0, "material '" + name + "' at " + std::to_string(sample_wavelengths()[i]) +
                                             " nm: " + msg);
            if (values_[e.values + i] > hi) { hi = values_[e.values + i]; hi_at = i; }
        }
        p.omega = hi;
        double a = 0;
        for (double mu : brdf::rpv_albedo_grid())
            a = std::max(a, brdf::detail::directional_albedo(
                                [&p](const Vec3d& wi, const Vec3d& wo) { return brdf::vpd_brf(p, wi, wo); }, mu, 24, 48));
        if (a > 1.0)
            throw JobError(where, 0, "material '" + name + "' at " + std::to_string(sample_wavelengths()[hi_at]) +
                                         " nm: vpd parameters create energy: directional albedo " + std::to_string(a) +
                                         " > 1 for incidence zeniths up to 89 degrees (lower omega, or set multiple=0)");
        e.first = std::uint32_t(vpd_.size());
        vpd_.push_back(p);
        Tabulated g;
        if (p.phase.kind == brdf::VpdPhaseKind::henyey_greenstein) g = Tabulated{{0.0}, {p.phase.asymmetry}};
        set_lobe(e, g);
        return push(std::move(e));
    }

    /// A bump map over the earlier scattering material `base` (not a bump map or transparent).
    std::uint32_t add_bump(const std::string& name, std::uint32_t base, BumpMap map, const std::string& where) {
        if (base >= entries_.size() || entries_[base].kind == MaterialKind::bump ||
            entries_[base].kind == MaterialKind::transparent)
            throw JobError(where, 0, "bump map '" + name + "': the material under it must scatter light");
        if (map.cols <= 0 || map.rows <= 0 || map.height.size() != std::size_t(map.cols) * std::size_t(map.rows))
            throw JobError(where, 0, "bump map '" + name + "': empty or inconsistent image");
        for (float h : map.height)
            if (!std::isfinite(h)) throw JobError(where, 0, "bump map '" + name + "': a height is not finite");
        Entry e;
        e.name = name;
        e.kind = MaterialKind::bump;
        e.first = std::uint32_t(bumps_.size());
        e.count = base;
        bumps_.push_back(std::move(map));
        return push(std::move(e));
    }

    /// An opaque Lambertian reflector with a reflectance per texel (values in [0, 1]).
    std::uint32_t add_reflectance_map(const std::string& name, ReflectanceMap map, const std::string& where) {
        if (map.cols <= 0 || map.rows <= 0 || map.nm.empty() ||
            map.rho.size() != std::size_t(map.cols) * std::size_t(map.rows) * map.nm.size())
            throw JobError(where, 0, "reflectance map '" + name + "': empty or inconsistent image");
        for (std::size_t k = 0; k < map.rho.size(); ++k)
            if (!(map.rho[k] >= 0.f && map.rho[k] <= 1.f)) {
                const std::size_t t = k / map.nm.size();
                char buf[160];
                std::snprintf(buf, sizeof buf, "reflectance %g at row %zu, column %zu, %g nm is not in [0, 1]",
                              double(map.rho[k]), t / std::size_t(map.cols) + 1, t % std::size_t(map.cols) + 1,
                              map.nm[k % map.nm.size()]);
                throw JobError(where, 0, "reflectance map '" + name + "': " + buf);
            }
        Entry e;
        e.name = name;
        e.kind = MaterialKind::reflectance_map;
        e.first = std::uint32_t(rmaps_.size());
        rmaps_.push_back(std::move(map));
        return push(std::move(e));
    }

    std::uint32_t add_transparent(const std::string& name) {
        Entry e;
        e.name = name;
        e.kind = MaterialKind::transparent;
        any_transparent_ = true;
        return push(std::move(e));
    }

    /// A weighted mixture of earlier scattering materials (weights > 0, normalised to sum 1).
    /// Mixtures of mixtures are flattened; transparent and mapped components are refused.
    std::uint32_t add_mix(const std::string& name, const std::vector<std::uint32_t>& components,
                          const std::vector<double>& weights, const std::string& where) {
        std::vector<std::pair<std::uint32_t, double>> leaves;
        double sum = 0;
        for (std::size_t c = 0; c < components.size(); ++c) {
            const Entry& k = entries_.at(components[c]);
            if (!(weights[c] > 0) || !std::isfinite(weights[c]))
                throw JobError(where, 0, "material '" + name + "': mix weight " + std::to_string(weights[c]) +
                                             " of '" + k.name + "' must be a positive number");
            if (k.kind == MaterialKind::transparent || k.kind == MaterialKind::matmap || k.kind == MaterialKind::bump)
                throw JobError(where, 0, "material '" + name + "': a mix cannot hold the " +
                                             (k.kind == MaterialKind::matmap ? "material map '"
                                              : k.kind == MaterialKind::bump ? "bump map '"
                                                                             : "transparent '") +
                                             k.name + "' (use a matmap to combine cut-outs with materials)");
            if (k.kind == MaterialKind::mix) {
                for (std::uint32_t i = 0; i < k.count; ++i)
                    leaves.emplace_back(mix_[k.first + i].first, weights[c] * double(mix_[k.first + i].second));
            } else {
                leaves.emplace_back(components[c], weights[c]);
            }
            sum += weights[c];
        }
        if (leaves.empty() || !(sum > 0)) throw JobError(where, 0, "material '" + name + "': mix weights sum to zero");
        Entry e;
        e.name = name;
        e.kind = MaterialKind::mix;
        e.first = std::uint32_t(mix_.size());
        e.count = std::uint32_t(leaves.size());
        for (const auto& [m, w] : leaves) mix_.emplace_back(m, float(w / sum));
        return push(std::move(e));
    }

    /// A material map over (u,v), in two steps so that its texels may name materials added
    /// after it: reserve_matmap adds the entry (resolving to nothing yet), set_matmap fills it.
    std::uint32_t reserve_matmap(const std::string& name) {
        Entry e;
        e.name = name;
        e.kind = MaterialKind::matmap;
        e.first = std::uint32_t(maps_.size());
        maps_.emplace_back();
        return push(std::move(e));
    }
    /// Every texel must name a material of this table that is not itself a map.
    void set_matmap(std::uint32_t m, MaterialMap map, const std::string& where) {
        const Entry& e = entries_.at(m);
        if (e.kind != MaterialKind::matmap) throw JobError(where, 0, "material '" + e.name + "' is not a material map");
        if (map.cols <= 0 || map.rows <= 0 || map.texels.size() != std::size_t(map.cols) * std::size_t(map.rows))
            throw JobError(where, 0, "material map '" + e.name + "': empty or inconsistent image");
        for (std::uint32_t t : map.texels)
            if (t >= entries_.size() || entries_[t].kind == MaterialKind::matmap ||
                (entries_[t].kind == MaterialKind::bump && entries_[entries_[t].count].kind == MaterialKind::matmap))
                throw JobError(where, 0, "material map '" + e.name + "': a texel names a material map or an unknown "
                                                                   "material");
        maps_[e.first] = std::move(map);
    }

    // --- the integrator's interface --------------------------------------------------------

    /// Whether any material lets rays through (then shadow rays walk their hits); kept as a flag,
    /// since every shadow ray asks.
    bool any_transparent() const { return any_transparent_; }
    bool any_maps() const { return !maps_.empty(); }
    bool any_bumps() const { return !bumps_.empty(); }

    /// The material that scatters at surface coordinates uv: m itself, or what its material
    /// map and bump map stand for (a map's texel may be a bump map over a plain material, a
    /// bump map's material may be a map; construction rules out longer chains and cycles).
    std::uint32_t resolve(std::uint32_t m, const Vec2r& uv) const {
        for (int k = 0; k < 3; ++k) {
            const Entry& e = entries_[m];
            if (e.kind == MaterialKind::matmap) m = maps_[e.first].at(uv.x, uv.y);
            else if (e.kind == MaterialKind::bump) m = e.count;
            else break;
        }
        return m;
    }
    /// The shading normal at a surface point of material m (before resolve): ns, perturbed by
    /// the bump map that m stands for at uv, if any.
    Vec3r shading_normal(std::uint32_t m, const Vec3r& ns, const Vec2r& uv, const Vec3r& dpdu, const Vec3r& dpdv) const {
        for (int k = 0; k < 3; ++k) {
            const Entry& e = entries_[m];
            if (e.kind == MaterialKind::matmap) {
                m = maps_[e.first].at(uv.x, uv.y);
            } else if (e.kind == MaterialKind::bump) {
                return bumps_[e.first].perturb(ns, uv, dpdu, dpdv);
            } else {
                break;
            }
        }
        return ns;
    }
    /// Whether a resolved material lets rays through.
    bool transparent(std::uint32_t m) const { return entries_[m].kind == MaterialKind::transparent; }

    /// f(wi, wo) |cos_s(wi)| per band for a resolved material m.
    [[gnu::always_inline]] SpectralBundle eval(std::uint32_t m, const Shading& sh, const Vec3r& wi,
                                               const PathWavelengths& wl) const {
        const Entry& e = entries_[m];
        if (e.kind == MaterialKind::lambertian) return eval_lambertian(e, sh, wi, wl);  // the hot path, inlined
        return eval_other(e, sh, wi, wl);
    }

    /// Solid-angle density with which sample() draws wi.
    float pdf(std::uint32_t m, const Shading& sh, const Vec3r& wi) const {
        const Entry& e = entries_[m];
        if (e.kind != MaterialKind::mix) return pdf_leaf(e, sh, wi);
        float p = 0.f;
        for (std::uint32_t i = 0; i < e.count; ++i) p += mix_[e.first + i].second * pdf_leaf(entries_[mix_[e.first + i].first], sh, wi);
        return p;
    }

    /// Draws wi from three uniform numbers; false when the sample carries nothing.
    [[gnu::always_inline]] bool sample(std::uint32_t m, const Shading& sh, float u0, float u1, float u2,
                                       const PathWavelengths& wl, BsdfSample& s) const {
        const Entry& e = entries_[m];
        if (e.kind == MaterialKind::lambertian) return sample_lambertian(e, sh, u0, u1, u2, wl, s);
        return sample_other(m, sh, u0, u1, u2, wl, s);
    }

private:
    std::size_t stored() const { return impulse_ ? n_bands_ : grid_n_; }

    /// Appends a spectrum tabulated at sample_wavelengths(); returns its offset.
    std::size_t add_channel(const Tabulated& t) {
        const std::size_t off = values_.size();
        const std::size_t n = stored();
        values_.resize(off + n);
        for (std::size_t i = 0; i < n; ++i) {
            const double x = impulse_ ? centres_[i] : grid_lo_ + double(i);
            values_[off + i] = t.x.empty() ? 0.f : float(t(x));
        }
        return off;
    }

    std::uint32_t push(Entry e) {
        entries_.push_back(std::move(e));
        return std::uint32_t(entries_.size() - 1);
    }

    /// A stored spectrum at the path's wavelengths.
    SpectralBundle channel(std::size_t off, const PathWavelengths& wl) const {
        SpectralBundle out(n_bands_, 0.f);
        const float* v = values_.data() + off;
        if (impulse_) {
            for (std::size_t b = 0; b < n_bands_; ++b) out[b] = v[b];
        } else {
            for (std::size_t b = 0; b < n_bands_; ++b) {
                const double x = std::clamp(double(wl.nm[b]) - grid_lo_, 0.0, double(grid_n_ - 1));
                const std::size_t i = std::min(std::size_t(x), grid_n_ - 2);
                const float f = float(x - double(i));
                out[b] = v[i] + f * (v[i + 1] - v[i]);
            }
        }
        return out;
    }

    /// Mixtures and every model but the bi-Lambertian one, out of line (the hot path stays small).
    [[gnu::noinline]] SpectralBundle eval_other(const Entry& e, const Shading& sh, const Vec3r& wi,
                                                const PathWavelengths& wl) const {
        if (e.kind != MaterialKind::mix) return eval_leaf(e, sh, wi, wl);
        SpectralBundle out(n_bands_, 0.f);
        for (std::uint32_t i = 0; i < e.count; ++i) {
            const auto& [c, w] = mix_[e.first + i];
            out += eval_leaf(entries_[c], sh, wi, wl) * w;
        }
        return out;
    }

    [[gnu::noinline]] bool sample_other(std::uint32_t m, const Shading& sh, float u0, float u1, float u2,
                                        const PathWavelengths& wl, BsdfSample& s) const {
        const Entry& e = entries_[m];
        if (e.kind != MaterialKind::mix) return sample_leaf(e, sh, u0, u1, u2, wl, s);
        // one-sample selection of a component by weight, reusing u0 rescaled
        std::uint32_t pick = e.count - 1;
        float lo = 0.f;
        for (std::uint32_t i = 0; i + 1 < e.count; ++i) {
            const float w = mix_[e.first + i].second;
            if (u0 < lo + w) { pick = i; break; }
            lo += w;
        }
        const float wp = mix_[e.first + pick].second;
        const float v0 = std::clamp((u0 - lo) / wp, 0.f, 0x1.fffffep-1f);
        if (!sample_leaf(entries_[mix_[e.first + pick].first], sh, v0, u1, u2, wl, s)) return false;
        s.pdf = pdf(m, sh, s.wi);
        if (!(s.pdf > 0.f)) return false;
        s.weight = eval(m, sh, s.wi, wl) * (1.f / s.pdf);
        return !s.weight.is_black();
    }

    [[gnu::always_inline]] SpectralBundle eval_lambertian(const Entry& e, const Shading& sh, const Vec3r& wi, const PathWavelengths& wl) const {
        const bool t = sh.transmits(wi);
        const Real c = lobe::consistent_cos(sh, wi, t);
        if (!(c > Real(0))) return SpectralBundle(n_bands_, 0.f);
        SpectralBundle out = channel(e.values + (t ? stored() : 0), wl);
        out *= float(c * Real(kInvPi));
        return out;
    }

    [[gnu::always_inline]] bool sample_lambertian(const Entry& e, const Shading& sh, float u0, float u1, float u2, const PathWavelengths& wl,
                           BsdfSample& s) const {
        // hemisphere by P_T, then cosine-weighted: f |cos| / pdf = (rho or tau) / P(hemisphere)
        const bool t = u0 < e.p_transmit;
        const float ph = t ? e.p_transmit : 1.f - e.p_transmit;
        Real c;
        if (!lobe::sample_cosine(sh, t, u1, u2, s.wi, c)) return false;
        s.weight = channel(e.values + (t ? stored() : 0), wl);
        s.weight *= 1.f / ph;
        s.pdf = ph * float(c * Real(kInvPi));
        return !s.weight.is_black();
    }

    /// Every model but the bi-Lambertian one (kept out of line: the hot path stays small).
    [[gnu::noinline]] SpectralBundle eval_leaf(const Entry& e, const Shading& sh, const Vec3r& wi,
                                               const PathWavelengths& wl) const {
        if (e.kind == MaterialKind::lambertian) return eval_lambertian(e, sh, wi, wl);
        SpectralBundle out(n_bands_, 0.f);
        if (e.kind == MaterialKind::reflectance_map) {
            const Real c = lobe::consistent_cos(sh, wi, false);
            if (sh.transmits(wi) || !(c > Real(0))) return out;
            out = map_reflectance(e, sh, wl);
            out *= float(c * Real(kInvPi));
            return out;
        }
        if (e.kind != MaterialKind::rpv && e.kind != MaterialKind::vpd) return out;
        // reflection only, in the shading frame
        if (sh.transmits(wi)) return out;
        const Vec3d li(sh.frame.to_local(wi)), lo(sh.frame.to_local(sh.wo));
        if (!(li.z > 0) || !(lo.z > 0)) return out;
        const double scale = li.z * kInvPi;  // BRF / pi * cos
        if (e.kind == MaterialKind::rpv) {
            const std::size_t n = stored();
            const SpectralBundle r0 = channel(e.values, wl), k = channel(e.values + n, wl),
                                 th = channel(e.values + 2 * n, wl), rc = channel(e.values + 3 * n, wl);
            for (std::size_t b = 0; b < n_bands_; ++b)
                out[b] = float(brdf::rpv_brf({r0[b], k[b], th[b], rc[b]}, li, lo) * scale);
        } else {
            brdf::VpdParams p = vpd_[e.first];
            const SpectralBundle om = channel(e.values, wl);
            for (std::size_t b = 0; b < n_bands_; ++b) {
                p.omega = om[b];
                out[b] = float(brdf::vpd_brf(p, li, lo) * scale);
            }
        }
        return out;
    }

    /// A reflectance map's texel under sh.uv at the path's wavelengths.
    SpectralBundle map_reflectance(const Entry& e, const Shading& sh, const PathWavelengths& wl) const {
        const ReflectanceMap& r = rmaps_[e.first];
        const std::size_t t = r.texel(sh.uv.x, sh.uv.y);
        SpectralBundle out(n_bands_, 0.f);
        for (std::size_t b = 0; b < n_bands_; ++b) out[b] = r.at(t, double(wl.nm[b]));
        return out;
    }

    /// rpv, vpd: band-averaged HG asymmetry of the sampling lobe and its probability.
    void set_lobe(Entry& e, const Tabulated& g) const {
        double sum = 0;
        for (double c : centres_) sum += g.x.empty() ? 0.0 : g(c);
        const double mean = centres_.empty() ? 0.0 : sum / double(centres_.size());
        e.lobe_g = float(std::clamp(mean, -0.95, 0.95));
        e.lobe_p = std::abs(mean) >= 0.05 ? 0.5f : 0.f;
    }

    /// Density of the rpv/vpd sampling: (1 - p) cos/pi + p [HG(wi) + HG(mirror(wi))], on the
    /// reflection side above the shading hemisphere only: the HG lobe about -wo is folded onto
    /// the upper hemisphere by mirroring its lower half in the surface (no sample is wasted, and
    /// the folded density is exact).
    float pdf_reflection_lobe(const Entry& e, const Shading& sh, const Vec3r& wi) const {
        if (sh.transmits(wi)) return 0.f;
        const Vec3d li(sh.frame.to_local(wi)), lo(sh.frame.to_local(sh.wo));
        if (!(li.z > 0)) return 0.f;
        double p = (1.0 - double(e.lobe_p)) * li.z * kInvPi;
        if (e.lobe_p > 0)
            p += double(e.lobe_p) * (brdf::hg_pdf(-lo, double(e.lobe_g), li) +
                                     brdf::hg_pdf(-lo, double(e.lobe_g), Vec3d{li.x, li.y, -li.z}));
        return float(p);
    }

    float pdf_leaf(const Entry& e, const Shading& sh, const Vec3r& wi) const {
        if (e.kind == MaterialKind::lambertian) {
            const bool t = sh.transmits(wi);
            const Real c = lobe::consistent_cos(sh, wi, t);
            return (t ? e.p_transmit : 1.f - e.p_transmit) * float(c * Real(kInvPi));
        }
        if (e.kind == MaterialKind::rpv || e.kind == MaterialKind::vpd) return pdf_reflection_lobe(e, sh, wi);
        if (e.kind == MaterialKind::reflectance_map && !sh.transmits(wi))
            return float(lobe::consistent_cos(sh, wi, false) * Real(kInvPi));
        return 0.f;
    }

    [[gnu::noinline]] bool sample_leaf(const Entry& e, const Shading& sh, float u0, float u1, float u2,
                                       const PathWavelengths& wl, BsdfSample& s) const {
        if (e.kind == MaterialKind::lambertian) return sample_lambertian(e, sh, u0, u1, u2, wl, s);
        if (e.kind == MaterialKind::reflectance_map) {  // cosine-weighted: weight = rho(uv)
            Real c;
            if (!lobe::sample_cosine(sh, false, u1, u2, s.wi, c)) return false;
            s.weight = map_reflectance(e, sh, wl);
            s.pdf = float(c * Real(kInvPi));
            return !s.weight.is_black();
        }
        if (e.kind != MaterialKind::rpv && e.kind != MaterialKind::vpd) return false;
        if (e.lobe_p > 0 && u0 < e.lobe_p) {
            const Vec3d lo(sh.frame.to_local(sh.wo));
            Vec3d d = brdf::hg_sample(-lo, double(e.lobe_g), double(u1), double(u2));
            d.z = std::abs(d.z);  // fold the lower half of the lobe onto the upper hemisphere
            if (!(d.z > 0)) return false;
            s.wi = normalize(sh.frame.to_world(Vec3r(d)));
        } else {
            Real c;
            if (!lobe::sample_cosine(sh, false, u1, u2, s.wi, c)) return false;
        }
        if (sh.transmits(s.wi)) return false;
        s.pdf = pdf_reflection_lobe(e, sh, s.wi);
        if (!(s.pdf > 0.f)) return false;
        s.weight = eval_leaf(e, sh, s.wi, wl) * (1.f / s.pdf);
        return !s.weight.is_black();
    }

    std::size_t n_bands_;
    bool impulse_ = true;
    double grid_lo_ = 0;
    std::size_t grid_n_ = 0;
    std::vector<double> centres_;
    std::vector<Entry> entries_;
    std::vector<float> values_;                          ///< per-band channels of every material
    std::vector<std::pair<std::uint32_t, float>> mix_;   ///< (component, normalised weight)
    std::vector<MaterialMap> maps_;
    std::vector<brdf::VpdParams> vpd_;  ///< per vpd material (omega in its channel)
    std::vector<BumpMap> bumps_;
    std::vector<ReflectanceMap> rmaps_;
    bool any_transparent_ = false;
};

}  // namespace ararat
