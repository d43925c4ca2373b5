#pragma once
/// \file
/// Tabulated sky radiance L_b(theta, phi) per band (docs/job.md `[sky] radiance = "map.exr"`):
/// a grid of n_theta zenith rows (row 0 at the zenith, row n_theta - 1 at the horizon) by n_phi
/// azimuth columns (column 0 starts at north, azimuth clockwise, docs/physics.md); radiance constant
/// over each cell. Sampled in proportion to (sum of bands) L cos(theta) over solid angle, which
/// is the ideal density for Lambertian surfaces; black cells are never sampled.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

class SkyMap {
public:
    SkyMap() = default;
    /// values: n_theta * n_phi * n_bands radiances, row-major (theta, phi, band).
    SkyMap(int n_theta, int n_phi, std::size_t n_bands, std::vector<float> values, const std::string& where)
        : nt_(n_theta), np_(n_phi), nb_(n_bands), v_(std::move(values)) {
        if (nt_ < 1 || np_ < 1 || v_.size() != std::size_t(nt_) * std::size_t(np_) * nb_)
            throw JobError(where, 0, "sky map: inconsistent size");
        for (float x : v_)
            if (!(x >= 0) || !std::isfinite(x)) throw JobError(where, 0, "sky map: radiances must be finite and >= 0");
        // cell weights: sum_b L_b * integral of cos over the cell's solid angle
        cell_cdf_.assign(std::size_t(nt_) * std::size_t(np_) + 1, 0.0);
        e_.assign(nb_, 0.0);
        const double dphi = kTwoPi / np_;
        for (int i = 0; i < nt_; ++i) {
            const double cosw = cos_weight(i) * dphi;
            for (int j = 0; j < np_; ++j) {
                double sum = 0;
                for (std::size_t b = 0; b < nb_; ++b) {
                    const double l = v_[index(i, j) + b];
                    sum += l;
                    e_[b] += l * cosw;
                }
                const std::size_t c = std::size_t(i) * std::size_t(np_) + std::size_t(j);
                cell_cdf_[c + 1] = cell_cdf_[c] + sum * cosw;
            }
        }
    }

    bool enabled() const { return !cell_cdf_.empty() && cell_cdf_.back() > 0; }
    std::size_t bands() const { return nb_; }
    /// Downward irradiance on a horizontal plane, band b: integral of L cos over the sky.
    double irradiance(std::size_t b) const { return e_[b]; }

    /// Radiance arriving from direction w (unit, pointing at the sky) in every band.
    void eval(const Vec3r& w, SpectralBundle& out) const {
        const int c = cell_of(w);
        if (c < 0) {
            for (std::size_t b = 0; b < nb_; ++b) out[b] = 0.f;
            return;
        }
        const float* v = v_.data() + std::size_t(c) * nb_;
        for (std::size_t b = 0; b < nb_; ++b) out[b] = v[b];
    }

    /// A direction drawn with density pdf(w) (per steradian) proportional to sum_b L_b cos.
    Vec3r sample(float u1, float u2, float& pdf) const {
        const double total = cell_cdf_.back();
        const double target = double(u1) * total;
        auto it = std::upper_bound(cell_cdf_.begin(), cell_cdf_.end(), target);
        std::size_t c = std::size_t(std::max<std::ptrdiff_t>(1, it - cell_cdf_.begin())) - 1;
        c = std::min(c, cell_cdf_.size() - 2);  // cdf[c] <= target < cdf[c+1]: never a black cell
        const double width = cell_cdf_[c + 1] - cell_cdf_[c];
        // reuse the residual of u1 for the position inside the cell (azimuth), u2 for zenith
        const double r = width > 0 ? std::clamp((target - cell_cdf_[c]) / width, 0.0, 1.0 - 1e-12) : 0.5;
        const int i = int(c / std::size_t(np_)), j = int(c % std::size_t(np_));
        // cos-weighted within the cell: sin^2 theta uniform between the cell's bounds
        const double t0 = theta_lo(i), t1 = theta_lo(i + 1);
        const double s0 = std::sin(t0) * std::sin(t0), s1 = std::sin(t1) * std::sin(t1);
        const double s2 = s0 + double(u2) * (s1 - s0);
        const double sin_t = std::sqrt(s2), cos_t = std::sqrt(std::max(0.0, 1 - s2));
        const double phi = (double(j) + r) * kTwoPi / np_;
        const Vec3r w{Real(sin_t * std::sin(phi)), Real(sin_t * std::cos(phi)), Real(cos_t)};
        pdf = float(pdf_cell(int(c), cos_t));
        return w;
    }
    /// Density of sample() at direction w (0 below the horizon and in black cells).
    float pdf(const Vec3r& w) const {
        const int c = cell_of(w);
        if (c < 0) return 0.f;
        return float(pdf_cell(c, double(w.z)));
    }

private:
    std::size_t index(int i, int j) const { return (std::size_t(i) * std::size_t(np_) + std::size_t(j)) * nb_; }
    double theta_lo(int i) const { return (kPi / 2) * double(i) / double(nt_); }
    /// integral over the row of cos(theta) sin(theta) d theta = (sin^2 t1 - sin^2 t0) / 2
    double cos_weight(int i) const {
        const double a = std::sin(theta_lo(i)), b = std::sin(theta_lo(i + 1));
        return 0.5 * (b * b - a * a);
    }
    int cell_of(const Vec3r& w) const {
        if (!(w.z > 0)) return -1;
        const double theta = std::acos(std::min(1.0, double(w.z)));
        double phi = std::atan2(double(w.x), double(w.y));  // clockwise from north
        if (phi < 0) phi += kTwoPi;
        const int i = std::min(nt_ - 1, int(theta / (kPi / 2) * nt_));
        const int j = std::min(np_ - 1, int(phi / kTwoPi * np_));
        return i * np_ + j;
    }
    double pdf_cell(int c, double cos_t) const {
        const double p_cell = (cell_cdf_[std::size_t(c) + 1] - cell_cdf_[std::size_t(c)]) / cell_cdf_.back();
        const int i = c / np_;
        return p_cell * cos_t / (cos_weight(i) * (kTwoPi / np_));
    }

    int nt_ = 0, np_ = 0;
    std::size_t nb_ = 0;
    std::vector<float> v_;
    std::vector<double> cell_cdf_;
    std::vector<double> e_;
};

}  // namespace ararat
