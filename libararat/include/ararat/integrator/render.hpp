#pragma once
/// \file
/// Render loops for the three sensors. Work is cut into fixed chunks of samples; every sample
/// draws from its own counter-based stream keyed by (seed, view or pixel, sample index), and
/// chunk results are merged in chunk order, so results are bitwise identical for any thread
/// count (docs/architecture.md, determinism). Parallelism is injected (ParallelFor) to keep
/// this header std-only; the job module passes a oneTBB loop.
///
/// Stratified dimensions (RSR wavelengths, albedo directions, pixel jitter) are paired by an
/// independent keyed permutation of the stratum index per dimension (permute_index), never by
/// the sample index itself: stratum i of one dimension tied to stratum i of another integrates
/// along the diagonal instead of over the product, which biases any result whose spectral and
/// angular (or spatial) variations do not separate.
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
    /// E_total per band on a horizontal plane: E_sun cos(theta_sun) (a solar disc: integrated
    /// over the disc, clipped at the horizon) + E_diffuse, with E_diffuse = pi L_sky (isotropic)
    /// or the integral of L cos over a sky map.
    std::vector<double> e_total() const {
        std::vector<double> e;
        for (std::size_t b = 0; b < bands->size(); ++b) {
            const auto& w = bands->bands[b];
            const double diffuse = sky_map ? sky_map->irradiance(b) : kPi * band_mean(w, sky->radiance);
            e.push_back(band_mean(w, sun->irradiance) * sun->horizontal_factor() + diffuse);
        }
        return e;
    }
};

struct RenderCounts {
    TraceCounters counters;
    std::uint64_t samples = 0;
};

inline constexpr std::uint64_t kChunk = 1024;
/// Stream ids (RngStream's pixel key): views of a brf sensor use 0, 1, ..., the albedo sensor
/// kAlbedoStream, pixel p of a camera kCameraStream + p (all below 2^48).
inline constexpr std::uint64_t kAlbedoStream = 1ull << 40;
inline constexpr std::uint64_t kCameraStream = 2ull << 40;

/// Optional per-view BRF maps of a brf sensor: the target rectangle cut into width x height
/// cells (column 0 at the west edge, row 0 at the north edge); each primary sample adds to the
/// cell its target point falls in. Per cell and band a running mean and sum of squared
/// deviations in double (RunningStat): no underflow for dark cells, no overflow for bright
/// ones. Samples are added in sample order (render_brf buffers them per chunk and adds the
/// chunks in order), so the maps are bitwise independent of the thread count.
class BrfImages {
public:
    BrfImages(int width, int height, std::size_t views, std::size_t bands)
        : w_(width), h_(height), nb_(bands),
          stats_(std::size_t(width) * std::size_t(height) * bands * views) {}
    int width() const { return w_; }
    int height() const { return h_; }
    /// Index of the cell of target point (u1, u2) in view `view`.
    std::size_t cell(std::size_t view, double u1, double u2) const {
        const int x = std::min(w_ - 1, int(u1 * w_)), y = h_ - 1 - std::min(h_ - 1, int(u2 * h_));
        return view * std::size_t(w_) * std::size_t(h_) + std::size_t(y) * std::size_t(w_) + std::size_t(x);
    }
    /// Adds one sample's per-band values (already scaled) to a cell. Not thread-safe.
    void add(std::size_t cell, const double* values) {
        for (std::size_t b = 0; b < nb_; ++b) stats_[cell * nb_ + b].add(values[b]);
    }
    /// Mean and standard error of the mean of pixel (x, y) of a view, band b.
    void pixel(std::size_t view, int x, int y, std::size_t b, float& mean, float& se) const {
        const std::size_t px = view * std::size_t(w_) * std::size_t(h_) + std::size_t(y) * std::size_t(w_) + std::size_t(x);
        const RunningStat& st = stats_[px * nb_ + b];
        mean = float(st.mean);
        se = float(st.stderr_mean());
    }

private:
    int w_, h_;
    std::size_t nb_;
    std::vector<RunningStat> stats_;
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
    // With images, chunks run in waves whose per-sample cell values are buffered and then
    // added to the maps in chunk order (bounded memory: kWave chunks of samples).
    constexpr std::size_t kWave = 64;
    const std::size_t wave = images ? kWave : std::max<std::size_t>(1, n_jobs);
    std::vector<std::vector<std::size_t>> cells(images ? wave : 0);
    std::vector<std::vector<double>> values(images ? wave : 0);
    for (std::size_t w0 = 0; w0 < n_jobs; w0 += wave) {
        const std::size_t w1 = std::min(n_jobs, w0 + wave);
        pfor(w1 - w0, [&](std::size_t jj) {
            const std::size_t job = w0 + jj;
            const std::size_t v = job / chunks_per_view;
            const std::uint64_t c = job % chunks_per_view;
            const Vec3d to_sensor = views[v].towards_sensor();
            const std::uint64_t lo = first_sample + c * kChunk, hi = std::min(first_sample + n_rays, lo + kChunk);
            if (images) {
                cells[jj].clear();
                values[jj].clear();
            }
            for (std::uint64_t i = lo; i < hi; ++i) {
                RngStream rng(seed, std::uint64_t(v), i, 0);
                RngStream rng_wl(seed, std::uint64_t(v), i, 1);
                const PathLight light = spec.light_for(i, total_strata, rng_wl);
                const double u1 = rng.next_double(), u2 = rng.next_double();
                SampleTally t(nb, orders);
                tracer.trace(brf_primary_ray(target, to_sensor, u1, u2), light, rng, t, partial_counts[job]);
                partial[job].add(t, scale);
                if (images) {
                    cells[jj].push_back(images->cell(v, u1, u2));
                    for (std::size_t b = 0; b < nb; ++b) values[jj].push_back(double(t.total(b)) * scale[b]);
                }
            }
            if (progress) progress(double(done.fetch_add(1) + 1) / double(n_jobs));
        });
        if (images)
            for (std::size_t jj = 0; jj < w1 - w0; ++jj)
                for (std::size_t k = 0; k < cells[jj].size(); ++k) images->add(cells[jj][k], &values[jj][k * nb]);
    }
    std::vector<TallyStats> out(views.size(), TallyStats(nb, orders));
    for (std::size_t job = 0; job < n_jobs; ++job) {
        out[job / chunks_per_view].merge(partial[job]);
        counts.counters += partial_counts[job];
    }
    counts.samples += n_jobs ? views.size() * n_rays : 0;
    return out;
}

/// Directional-hemispherical reflectance (albedo): exitant directions cosine-distributed over
/// the hemisphere, stratified in (sin^2 theta, phi) (Lewis & Muller 1992, eq. 13), positions
/// uniform over the target. The mean of pi L / E_total over such rays is the albedo. The
/// wavelength strata are paired with the direction strata by a keyed permutation.
/// Stratification makes the reported standard error conservative.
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
    const std::uint64_t wl_key = mix64(seed ^ kAlbedoStream);
    pfor(chunks, [&](std::size_t c) {
        const std::uint64_t lo = c * kChunk, hi = std::min(n_rays, lo + kChunk);
        for (std::uint64_t i = lo; i < hi; ++i) {
            RngStream rng(seed, kAlbedoStream, i, 0);
            RngStream rng_wl(seed, kAlbedoStream, i, 1);
            const PathLight light = spec.light_for(permute_index(i, n_rays, wl_key), n_rays, rng_wl);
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

/// Radiance image of a pinhole camera: spp stratified samples per pixel (jittered grid), the
/// wavelength strata paired with the jitter cells by a keyed permutation per pixel.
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
            const std::uint64_t wl_key = mix64(seed ^ (kCameraStream + p));
            for (std::uint64_t s = 0; s < spp; ++s) {
                RngStream rng(seed, kCameraStream + p, s, 0);
                RngStream rng_wl(seed, kCameraStream + p, s, 1);
                const PathLight light = spec.light_for(permute_index(s, spp, wl_key), spp, rng_wl);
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
