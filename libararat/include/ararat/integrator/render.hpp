#pragma once
/// \file
/// Render loops for the three sensors. Work is cut into fixed chunks of samples; every sample
/// draws from its own counter-based stream keyed by (seed, view or pixel, sample index), and
/// chunk results are merged in chunk order, so results are bitwise identical for any thread
/// count (DESIGN §3 "Determinism"). Parallelism is injected (ParallelFor) to keep this header
/// std-only; the job module passes a oneTBB loop.
#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <functional>
#include <vector>

#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"
#include "ararat/illumination/sky_map.hpp"
#include "ararat/illumination/sun.hpp"
#include "ararat/integrator/path_tracer.hpp"
#include "ararat/integrator/tally.hpp"
#include "ararat/sensors/brf_sensor.hpp"

namespace ararat {

/// parallel_for(n, body): calls body(i) for every i in [0, n), in any order, on any threads.
using ParallelFor = std::function<void(std::size_t, const std::function<void(std::size_t)>&)>;
inline void serial_for(std::size_t n, const std::function<void(std::size_t)>& body) {
    for (std::size_t i = 0; i < n; ++i) body(i);
}

/// Progress callback: fraction done in [0, 1]. Called from worker threads (keep it cheap).
using Progress = std::function<void(double)>;

/// Illumination of a run evaluated for one path: wavelengths drawn per band (stratum of n).
struct SpectralSetup {
    const WavebandSet* bands = nullptr;
    const Sun* sun = nullptr;
    const IsotropicSky* sky = nullptr;
    const SkyMap* sky_map = nullptr;  ///< tabulated sky (per band), replaces `sky` when set

    PathLight light_for(std::uint64_t stratum, std::uint64_t n_strata, RngStream& rng) const {
        PathLight l;
        const std::size_t nb = bands->size();
        l.e_sun = SpectralBundle(nb, 0.f);
        l.l_sky = SpectralBundle(nb, 0.f);
        for (std::size_t b = 0; b < nb; ++b) {
            const Waveband& w = bands->bands[b];
            const double wl = w.is_impulse() ? w.centre_nm
                                             : w.sample_wavelength(std::size_t(stratum % std::max<std::uint64_t>(1, n_strata)),
                                                                   std::size_t(n_strata), rng.next_double());
            l.wavelengths.nm[b] = float(wl);
            l.e_sun[b] = sun->irradiance.y.empty() ? 0.f : float(sun->irradiance(wl));
            l.l_sky[b] = sky->radiance.y.empty() ? 0.f : float(sky->radiance(wl));
        }
        return l;
    }
    /// Band-averaged value of a spectrum: RSR-weighted mean, or the value at an impulse.
    static double band_mean(const Waveband& w, const Tabulated& f) {
        if (f.y.empty()) return 0.0;
        if (w.is_impulse()) return f(w.centre_nm);
        double num = 0, den = 0;
        const auto& x = w.rsr.x;
        for (std::size_t i = 1; i < x.size(); ++i) {  // trapezoid on a fine sub-grid
            const int sub = 16;
            for (int j = 0; j < sub; ++j) {
                const double a = x[i - 1] + (x[i] - x[i - 1]) * (j + 0.5) / sub;
                const double r = w.rsr(a);
                num += r * f(a);
                den += r;
            }
        }
        return den > 0 ? num / den : 0.0;
    }
    /// E_total per band on a horizontal plane: E_sun cos(theta_sun) + E_diffuse, with
    /// E_diffuse = pi L_sky (isotropic) or the integral of L cos over a sky map.
    std::vector<double> e_total() const {
        std::vector<double> e;
        for (std::size_t b = 0; b < bands->size(); ++b) {
            const auto& w = bands->bands[b];
            const double diffuse = sky_map ? sky_map->irradiance(b) : kPi * band_mean(w, sky->radiance);
            e.push_back(band_mean(w, sun->irradiance) * std::max(0.0, sun->direction.z) + diffuse);
        }
        return e;
    }
};

struct RenderCounts {
    TraceCounters counters;
    std::uint64_t samples = 0;
};

inline constexpr std::uint64_t kChunk = 1024;

/// Optional per-view BRF maps of a brf sensor: the target rectangle cut into width x height
/// cells (column 0 at the west edge, row 0 at the north edge); each primary sample adds to the
/// cell its target point falls in. Sums are kept in 2^-24 fixed point in atomic 64-bit
/// integers, so they are exact and independent of the order threads add them in (bitwise
/// determinism without per-chunk copies of the images).
class BrfImages {
public:
    BrfImages(int width, int height, std::size_t views, std::size_t bands)
        : w_(width), h_(height), nb_(bands), views_(views),
          sum_(std::size_t(width) * std::size_t(height) * bands * views),
          sum2_(sum_.size()), n_(std::size_t(width) * std::size_t(height) * views) {}
    int width() const { return w_; }
    int height() const { return h_; }
    void add(std::size_t view, double u1, double u2, const SampleTally& t, const std::vector<double>& scale) {
        const int x = std::min(w_ - 1, int(u1 * w_)), y = h_ - 1 - std::min(h_ - 1, int(u2 * h_));
        const std::size_t px = view * std::size_t(w_) * std::size_t(h_) + std::size_t(y) * std::size_t(w_) + std::size_t(x);
        n_[px].fetch_add(1, std::memory_order_relaxed);
        for (std::size_t b = 0; b < nb_; ++b) {
            const double v = double(t.total(b)) * scale[b];
            sum_[px * nb_ + b].fetch_add(std::llround(v * kScale), std::memory_order_relaxed);
            sum2_[px * nb_ + b].fetch_add(std::llround(v * v * kScale), std::memory_order_relaxed);
        }
    }
    /// Mean and standard error of the mean of pixel (x, y) of a view, band b.
    void pixel(std::size_t view, int x, int y, std::size_t b, float& mean, float& se) const {
        const std::size_t px = view * std::size_t(w_) * std::size_t(h_) + std::size_t(y) * std::size_t(w_) + std::size_t(x);
        const double n = double(n_[px].load());
        if (n < 1) { mean = 0; se = 0; return; }
        const double m = double(sum_[px * nb_ + b].load()) / kScale / n;
        const double m2 = double(sum2_[px * nb_ + b].load()) / kScale / n;
        mean = float(m);
        se = n > 1 ? float(std::sqrt(std::max(0.0, m2 - m * m) * n / (n - 1) / n)) : 0.f;
    }

private:
    static constexpr double kScale = 16777216.0;  // 2^24
    int w_, h_;
    std::size_t nb_, views_;
    std::vector<std::atomic<std::int64_t>> sum_, sum2_;
    std::vector<std::atomic<std::uint32_t>> n_;
};

/// One reflectance-factor estimate per view (BRF with a sun, HDRF with sun + sky): n_rays
/// uniform samples over the target. first_sample lets a caller add rounds (target_rel_error).
template <class G>
std::vector<TallyStats> render_brf(const PathTracer<G>& tracer, const SpectralSetup& spec,
                                   const std::vector<ViewDirection>& views, const TargetArea& target,
                                   std::uint64_t first_sample, std::uint64_t n_rays, std::uint64_t total_strata,
                                   std::uint64_t seed, int orders, const ParallelFor& pfor, RenderCounts& counts,
                                   const Progress& progress = {}, BrfImages* images = nullptr) {
    const std::size_t nb = spec.bands->size();
    const std::vector<double> e = spec.e_total();
    std::vector<double> scale(nb);
    for (std::size_t b = 0; b < nb; ++b) scale[b] = e[b] > 0 ? kPi / e[b] : 0.0;
    const std::uint64_t chunks_per_view = (n_rays + kChunk - 1) / kChunk;
    const std::size_t n_jobs = views.size() * chunks_per_view;
    std::vector<TallyStats> partial(n_jobs, TallyStats(nb, orders));
    std::vector<TraceCounters> partial_counts(n_jobs);
    std::atomic<std::size_t> done{0};
    pfor(n_jobs, [&](std::size_t job) {
        const std::size_t v = job / chunks_per_view;
        const std::uint64_t c = job % chunks_per_view;
        const Vec3d to_sensor = views[v].towards_sensor();
        const std::uint64_t lo = first_sample + c * kChunk, hi = std::min(first_sample + n_rays, lo + kChunk);
        for (std::uint64_t i = lo; i < hi; ++i) {
            RngStream rng(seed, std::uint64_t(v), std::uint32_t(i), 0);
            RngStream rng_wl(seed, std::uint64_t(v), std::uint32_t(i), 1);
            const PathLight light = spec.light_for(i, total_strata, rng_wl);
            const double u1 = rng.next_double(), u2 = rng.next_double();
            SampleTally t(nb, orders);
            tracer.trace(brf_primary_ray(target, to_sensor, u1, u2), light, rng, t, partial_counts[job]);
            partial[job].add(t, scale);
            if (images) images->add(v, u1, u2, t, scale);
        }
        if (progress) progress(double(done.fetch_add(1) + 1) / double(n_jobs));
    });
    std::vector<TallyStats> out(views.size(), TallyStats(nb, orders));
    for (std::size_t job = 0; job < n_jobs; ++job) {
        out[job / chunks_per_view].merge(partial[job]);
        counts.counters += partial_counts[job];
    }
    counts.samples += n_jobs ? views.size() * n_rays : 0;
    return out;
}

/// Directional-hemispherical reflectance (albedo): exitant directions cosine-distributed over
/// the hemisphere, stratified in (cos^2 theta, phi) (seed eq. 13), positions uniform over the
/// target. The mean of pi L / E_total over such rays is the albedo. Stratification makes the
/// reported standard error conservative.
template <class G>
TallyStats render_albedo(const PathTracer<G>& tracer, const SpectralSetup& spec, const TargetArea& target,
                         std::uint64_t n_rays, std::uint64_t seed, int orders, const ParallelFor& pfor,
                         RenderCounts& counts, const Progress& progress = {}) {
    const std::size_t nb = spec.bands->size();
    const std::vector<double> e = spec.e_total();
    std::vector<double> scale(nb);
    for (std::size_t b = 0; b < nb; ++b) scale[b] = e[b] > 0 ? kPi / e[b] : 0.0;
    const std::uint64_t side = std::max<std::uint64_t>(1, std::uint64_t(std::sqrt(double(n_rays))));
    const std::uint64_t chunks = (n_rays + kChunk - 1) / kChunk;
    std::vector<TallyStats> partial(chunks, TallyStats(nb, orders));
    std::vector<TraceCounters> partial_counts(chunks);
    std::atomic<std::size_t> done{0};
    pfor(chunks, [&](std::size_t c) {
        const std::uint64_t lo = c * kChunk, hi = std::min(n_rays, lo + kChunk);
        for (std::uint64_t i = lo; i < hi; ++i) {
            RngStream rng(seed, 1ull << 40, std::uint32_t(i), 0);
            RngStream rng_wl(seed, 1ull << 40, std::uint32_t(i), 1);
            const PathLight light = spec.light_for(i, n_rays, rng_wl);
            // stratum (a, b) of a side x side grid over the unit square; leftovers random
            double s1 = rng.next_double(), s2 = rng.next_double();
            if (i < side * side) {
                s1 = (double(i / side) + s1) / double(side);
                s2 = (double(i % side) + s2) / double(side);
            }
            const Vec3d local = sample_cosine_hemisphere<double>(s1, s2);
            const double u1 = rng.next_double(), u2 = rng.next_double();
            SampleTally t(nb, orders);
            tracer.trace(brf_primary_ray(target, local, u1, u2), light, rng, t, partial_counts[c]);
            partial[c].add(t, scale);
        }
        if (progress) progress(double(done.fetch_add(1) + 1) / double(chunks));
    });
    TallyStats out(nb, orders);
    for (std::size_t c = 0; c < chunks; ++c) {
        out.merge(partial[c]);
        counts.counters += partial_counts[c];
    }
    counts.samples += n_rays;
    return out;
}

/// Radiance image of a pinhole camera: spp stratified samples per pixel (jittered grid).
/// Returns per pixel (row-major, top row first) the tally statistics of radiance; the caller
/// reduces them to images.
template <class G>
std::vector<TallyStats> render_perspective(const PathTracer<G>& tracer, const SpectralSetup& spec,
                                           const PerspectiveCamera& cam, std::uint64_t spp, std::uint64_t seed,
                                           int orders, const ParallelFor& pfor, RenderCounts& counts,
                                           const Progress& progress = {}) {
    const std::size_t nb = spec.bands->size();
    const std::vector<double> scale(nb, 1.0);  // radiance, not reflectance
    const std::size_t n_pix = std::size_t(cam.width) * std::size_t(cam.height);
    std::vector<TallyStats> pix(n_pix, TallyStats(nb, orders));
    std::vector<TraceCounters> row_counts(std::size_t(cam.height));
    const std::uint64_t side = std::max<std::uint64_t>(1, std::uint64_t(std::sqrt(double(spp))));
    std::atomic<std::size_t> done{0};
    pfor(std::size_t(cam.height), [&](std::size_t y) {
        for (std::size_t x = 0; x < std::size_t(cam.width); ++x) {
            const std::size_t p = y * std::size_t(cam.width) + x;
            for (std::uint64_t s = 0; s < spp; ++s) {
                RngStream rng(seed, (2ull << 40) + p, std::uint32_t(s), 0);
                RngStream rng_wl(seed, (2ull << 40) + p, std::uint32_t(s), 1);
                const PathLight light = spec.light_for(s, spp, rng_wl);
                double j1 = rng.next_double(), j2 = rng.next_double();
                if (s < side * side) {
                    j1 = (double(s % side) + j1) / double(side);
                    j2 = (double(s / side) + j2) / double(side);
                }
                SampleTally t(nb, orders);
                tracer.trace(cam.ray(double(x) + j1, double(y) + j2), light, rng, t, row_counts[y]);
                pix[p].add(t, scale);
            }
        }
        if (progress) progress(double(done.fetch_add(1) + 1) / double(cam.height));
    });
    for (const auto& c : row_counts) counts.counters += c;
    counts.samples += n_pix * spp;
    return pix;
}

}  // namespace ararat
