#pragma once
/// \file
/// Radiometric materials as the integrator sees them: for every material in use, its kind and
/// per-band reflectance rho and transmittance tau (bi-Lambertian, Lewis & Muller 1992 eq. 8:
/// rho applies when incident and exitant directions are on the same side of the surface, tau
/// otherwise).
/// Only the materials and bands in use are tabulated (docs/architecture.md: model only what a
/// scene needs).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/spectrum.hpp"

namespace ararat {

enum class MaterialKind : std::uint8_t { lambertian, transparent };

/// The wavelengths one path carries: one per band (the band centre for impulse bands, an RSR
/// sample otherwise).
struct PathWavelengths {
    float nm[kMaxBands] = {};
};

/// Per-band bi-Lambertian material data for a fixed set of bands.
class MaterialTable {
public:
    struct Entry {
        std::string name;
        MaterialKind kind = MaterialKind::lambertian;
        float p_transmit = 0.f;  ///< probability of sampling the transmission hemisphere
        bool ground = false;     ///< surfaces of this material are ground (single-uncollided tally)
    };

    /// bands: the run's wavebands. Impulse-only runs store values per band; runs with RSR
    /// bands resample every spectrum on a 1 nm grid covering all RSR supports.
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
    /// Marks material m as ground: light scattered once by it is single-uncollided.
    void set_ground(std::uint32_t m, bool ground) { entries_[m].ground = ground; }

    /// Adds a bi-Lambertian material; p_transmit < 0 selects the default tau/(rho+tau) (band
    /// means). Throws JobError for rho, tau outside [0,1] or rho + tau > 1 at any band centre or
    /// grid wavelength, and for a P_T that would leave a non-black hemisphere unsampled.
    std::uint32_t add_lambertian(const std::string& name, const Tabulated& rho, const Tabulated& tau,
                                 double p_transmit, const std::string& where) {
        Entry e;
        e.name = name;
        const std::size_t n = impulse_ ? n_bands_ : grid_n_;
        const std::size_t off = values_.size();
        values_.resize(off + 2 * n);
        double sum_r = 0, sum_t = 0;
        for (std::size_t i = 0; i < n; ++i) {
            const double wl = impulse_ ? centres_[i] : grid_lo_ + double(i);
            const double r = rho.x.empty() ? 0.0 : rho(wl), t = tau.x.empty() ? 0.0 : tau(wl);
            if (!(r >= 0 && r <= 1) || !(t >= 0 && t <= 1) || r + t > 1 + 1e-9)
                throw JobError(where, 0, "material '" + name + "': reflectance " + std::to_string(r) +
                                             " and transmittance " + std::to_string(t) + " at " +
                                             std::to_string(wl) + " nm must be in [0,1] with sum <= 1");
            values_[off + i] = float(r);
            values_[off + n + i] = float(t);
        }
        for (double c : centres_) {
            sum_r += rho.x.empty() ? 0.0 : rho(c);
            sum_t += tau.x.empty() ? 0.0 : tau(c);
        }
        bool has_t = false, has_r = false;
        double grid_r = 0, grid_t = 0;
        for (std::size_t i = 0; i < n; ++i) {
            has_r |= values_[off + i] > 0.f;
            has_t |= values_[off + n + i] > 0.f;
            grid_r += values_[off + i];
            grid_t += values_[off + n + i];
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
        offsets_.push_back(off);
        entries_.push_back(e);
        return std::uint32_t(entries_.size() - 1);
    }

    std::uint32_t add_transparent(const std::string& name) {
        Entry e;
        e.name = name;
        e.kind = MaterialKind::transparent;
        offsets_.push_back(values_.size());
        entries_.push_back(e);
        return std::uint32_t(entries_.size() - 1);
    }

    bool impulse() const { return impulse_; }
    bool any_transparent() const {
        return std::any_of(entries_.begin(), entries_.end(),
                           [](const Entry& e) { return e.kind == MaterialKind::transparent; });
    }

    /// rho (transmit = false) or tau (transmit = true) of material m at the path's wavelengths.
    SpectralBundle eval(std::uint32_t m, bool transmit, const PathWavelengths& wl) const {
        SpectralBundle out(n_bands_, 0.f);
        const std::size_t off = offsets_[m];
        if (entries_[m].kind != MaterialKind::lambertian) return out;
        if (impulse_) {
            const float* v = values_.data() + off + (transmit ? n_bands_ : 0);
            for (std::size_t b = 0; b < n_bands_; ++b) out[b] = v[b];
        } else {
            const float* v = values_.data() + off + (transmit ? grid_n_ : 0);
            for (std::size_t b = 0; b < n_bands_; ++b) {
                const double x = std::clamp(double(wl.nm[b]) - grid_lo_, 0.0, double(grid_n_ - 1));
                const std::size_t i = std::min(std::size_t(x), grid_n_ - 2);
                const float f = float(x - double(i));
                out[b] = v[i] + f * (v[i + 1] - v[i]);
            }
        }
        return out;
    }

private:
    std::size_t n_bands_;
    bool impulse_ = true;
    double grid_lo_ = 0;
    std::size_t grid_n_ = 0;
    std::vector<double> centres_;
    std::vector<Entry> entries_;
    std::vector<std::size_t> offsets_;
    std::vector<float> values_;  ///< per material: rho[n] then tau[n]
};

}  // namespace ararat
