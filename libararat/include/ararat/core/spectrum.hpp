#pragma once
/// \file
/// Wavebands and spectral ray bundles. One geometric path carries all N bands (docs/physics.md).
/// N is chosen at run time when the scene loads (1 <= N <= kMaxBands); a bundle is a fixed-size
/// value type, so the hot path never allocates.
#include <algorithm>
#include <cmath>
#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/error.hpp"

namespace ararat {

inline constexpr std::size_t kMaxBands = 64;

/// Per-band values of one path (throughput, radiance, reflectance...). Only the first size()
/// entries are meaningful; arithmetic touches only those.
class SpectralBundle {
public:
    /// An empty bundle (size 0). Storage beyond size() is never read, so it is not cleared:
    /// bundles are created per path vertex and must cost nothing beyond their N bands.
    SpectralBundle() {}
    SpectralBundle(std::size_t n, float value) : n_(std::uint32_t(n)) { std::fill_n(v_, n, value); }
    SpectralBundle(const SpectralBundle& o) : n_(o.n_) { std::copy_n(o.v_, n_, v_); }
    SpectralBundle& operator=(const SpectralBundle& o) {
        n_ = o.n_;
        std::copy_n(o.v_, n_, v_);
        return *this;
    }

    std::size_t size() const { return n_; }
    float operator[](std::size_t i) const { return v_[i]; }
    float& operator[](std::size_t i) { return v_[i]; }
    const float* data() const { return v_; }

    float max_value() const {
        float m = 0.f;
        for (std::uint32_t i = 0; i < n_; ++i) m = std::max(m, v_[i]);
        return m;
    }
    bool is_black() const { return max_value() <= 0.f; }

    SpectralBundle& operator*=(const SpectralBundle& o) {
        for (std::uint32_t i = 0; i < n_; ++i) v_[i] *= o.v_[i];
        return *this;
    }
    SpectralBundle& operator+=(const SpectralBundle& o) {
        for (std::uint32_t i = 0; i < n_; ++i) v_[i] += o.v_[i];
        return *this;
    }
    SpectralBundle& operator*=(float s) {
        for (std::uint32_t i = 0; i < n_; ++i) v_[i] *= s;
        return *this;
    }
    friend SpectralBundle operator*(SpectralBundle a, const SpectralBundle& b) { return a *= b; }
    friend SpectralBundle operator+(SpectralBundle a, const SpectralBundle& b) { return a += b; }
    friend SpectralBundle operator*(SpectralBundle a, float s) { return a *= s; }
    friend SpectralBundle operator*(float s, SpectralBundle a) { return a *= s; }

private:
    std::uint32_t n_ = 0;
    float v_[kMaxBands];
};

/// A tabulated function of wavelength, linearly interpolated, constant beyond its ends.
struct Tabulated {
    std::vector<double> x;  ///< strictly increasing (wavelength, nm)
    std::vector<double> y;

    double operator()(double xq) const {
        if (x.empty()) return 0.0;
        if (xq <= x.front()) return y.front();
        if (xq >= x.back()) return y.back();
        const auto it = std::upper_bound(x.begin(), x.end(), xq);
        const std::size_t i = std::size_t(it - x.begin());
        const double f = (xq - x[i - 1]) / (x[i] - x[i - 1]);
        return y[i - 1] + f * (y[i] - y[i - 1]);
    }
};

/// One waveband: an impulse at centre_nm, or a relative spectral response (RSR) curve.
struct Waveband {
    std::string name;
    double centre_nm = 0.0;
    Tabulated rsr;  ///< empty for an impulse response

    bool is_impulse() const { return rsr.x.empty(); }

    /// The wavelength of stratum `stratum` of `n_strata` (equal areas of the cumulative RSR),
    /// jittered by u in [0,1). An impulse band returns its centre.
    double sample_wavelength(std::size_t stratum, std::size_t n_strata, double u) const {
        if (is_impulse() || n_strata == 0) return centre_nm;
        const double target = (double(stratum) + u) / double(n_strata) * cdf_.back();
        const auto it = std::lower_bound(cdf_.begin(), cdf_.end(), target);
        std::size_t i = std::size_t(std::max<std::ptrdiff_t>(1, it - cdf_.begin()));
        i = std::min(i, cdf_.size() - 1);
        // Invert the piecewise-quadratic CDF of a piecewise-linear density on [x[i-1], x[i]].
        const double x0 = rsr.x[i - 1], x1 = rsr.x[i], y0 = rsr.y[i - 1], y1 = rsr.y[i];
        const double a = target - cdf_[i - 1], w = x1 - x0, slope = (y1 - y0) / w;
        double dx;
        if (std::abs(slope) < 1e-12 * std::max(1e-300, std::abs(y0) / w)) {
            dx = y0 > 0 ? a / y0 : 0.0;
        } else {
            const double disc = std::max(0.0, y0 * y0 + 2.0 * slope * a);
            dx = (std::sqrt(disc) - y0) / slope;
        }
        return x0 + std::clamp(dx, 0.0, w);
    }

    /// Prepares the cumulative RSR; throws JobError if the curve is invalid.
    void finalize(const std::string& where) {
        if (is_impulse()) return;
        if (rsr.x.size() < 2 || rsr.x.size() != rsr.y.size())
            throw JobError(where, 0, "band '" + name + "': RSR needs at least two samples");
        cdf_.assign(rsr.x.size(), 0.0);
        double num = 0.0;
        for (std::size_t i = 1; i < rsr.x.size(); ++i) {
            if (!(rsr.x[i] > rsr.x[i - 1]))
                throw JobError(where, 0, "band '" + name + "': RSR wavelengths must increase");
            if (rsr.y[i] < 0 || rsr.y[i - 1] < 0)
                throw JobError(where, 0, "band '" + name + "': negative RSR value");
            const double area = 0.5 * (rsr.y[i] + rsr.y[i - 1]) * (rsr.x[i] - rsr.x[i - 1]);
            cdf_[i] = cdf_[i - 1] + area;
            num += area * 0.5 * (rsr.x[i] + rsr.x[i - 1]);
        }
        if (!(cdf_.back() > 0.0)) throw JobError(where, 0, "band '" + name + "': RSR is zero everywhere");
        if (centre_nm == 0.0) centre_nm = num / cdf_.back();
    }

private:
    std::vector<double> cdf_;
};

/// The N bands of a run.
struct WavebandSet {
    std::vector<Waveband> bands;
    std::size_t size() const { return bands.size(); }
    bool all_impulse() const {
        return std::all_of(bands.begin(), bands.end(), [](const Waveband& b) { return b.is_impulse(); });
    }
    static WavebandSet impulses(const std::vector<double>& centres_nm) {
        WavebandSet s;
        for (double c : centres_nm) {
            Waveband b;
            b.name = std::to_string(int(c + 0.5)) + "nm";
            b.centre_nm = c;
            s.bands.push_back(std::move(b));
        }
        return s;
    }
};

}  // namespace ararat
