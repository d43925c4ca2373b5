#pragma once
/// \file
/// Adaptive sampling to a requested standard error per stream (a view, a pixel, the albedo),
/// with error bars that stay calibrated (docs/physics.md, "Adaptive sampling").
///
/// Stopping when the running estimate's own standard error looks small enough (sequential
/// stopping) biases both the value and its error: runs that happen to have a small sample
/// variance stop early, so the reported error is too small exactly when it matters. Instead,
/// two stages (Stein 1945): a *pilot* of p samples estimates each stream's variance and mean;
/// from them the stream's sample count n = ceil(s^2 / tol^2), tol = max(rel |mean|, abs) in the
/// worst band, bounded by [min, max]; then n *fresh* samples (indices after the pilot's) make the
/// estimate and its standard error. n depends on the pilot only, never on the samples it
/// counts, so the estimate is a fixed-count estimate given n: unbiased, with the usual error
/// bar. The pilot costs p samples per stream and is not part of the estimate.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "ararat/integrator/render.hpp"

namespace ararat {

struct AdaptiveTarget {
    double rel = 0;  ///< relative standard error asked for (SE / |value|), 0: none
    double abs = 0;  ///< absolute standard error asked for (for values near zero), 0: none
    std::uint64_t pilot = 0;  ///< samples per stream of the pilot
    std::uint64_t min = 1, max = 1;  ///< bounds of the estimate's samples per stream
    bool enabled() const { return rel > 0 || abs > 0; }
    /// The standard error asked for of a value.
    double tolerance(double value) const { return std::max(rel * std::abs(value), abs); }
};

/// Samples a stream needs for its estimate's standard error to meet the target in every band,
/// from its pilot: ceil(variance / tolerance^2), the largest over bands, within [min, max]. A
/// band with zero tolerance (relative target, zero mean) and non-zero variance needs max.
inline std::uint64_t required_samples(const TallyStats& pilot, const AdaptiveTarget& t) {
    double need = 0;
    for (std::size_t b = 0; b < pilot.bands(); ++b) {
        const RunningStat& s = pilot.total(b);
        const double var = s.variance(), tol = t.tolerance(s.mean);
        if (var <= 0) continue;
        need = tol > 0 ? std::max(need, var / (tol * tol)) : double(t.max);
    }
    const double n = std::ceil(need);
    if (!(n < double(t.max))) return t.max;
    return std::max(t.min, std::uint64_t(n));
}

/// The largest achieved standard error over tolerance of a stream's estimate, over bands (at
/// most 1: the target is met); 0 when every band has zero variance.
inline double error_ratio(const TallyStats& s, const AdaptiveTarget& t) {
    double r = 0;
    for (std::size_t b = 0; b < s.bands(); ++b) {
        const double se = s.total(b).stderr_mean(), tol = t.tolerance(s.total(b).mean);
        if (se > 0) r = std::max(r, tol > 0 ? se / tol : INFINITY);
    }
    return r;
}

/// What an adaptive render did, per stream and in all.
struct AdaptiveReport {
    std::uint64_t pilot_samples = 0;        ///< pilot samples of all streams (not in the estimates)
    std::vector<std::uint64_t> samples;     ///< per stream: the estimate's samples
    std::size_t at_max = 0;                 ///< streams that needed more than max (capped)
    /// streams whose achieved error exceeds the target by more than 10 % (a count from the
    /// pilot's variance meets it only to within the pilot's own sampling error)
    std::size_t missed = 0;
    double worst_ratio = 0;                 ///< the largest achieved SE / tolerance
};

/// render_streams with `min` samples per stream, or (target enabled) with a pilot and then the
/// samples each stream needs (two stages, above). Progress runs from 0 to 1 over both stages
/// (the pilot's share is its part of the smallest total).
template <class G, Sensor S>
std::vector<TallyStats> render_adaptive(const PathTracer<G>& tracer, const SpectralSetup& spec, const S& sensor,
                                        const AdaptiveTarget& t, std::uint64_t seed, int orders,
                                        const RenderControl& ctl, RenderCounts& counts, AdaptiveReport& report,
                                        BrfImages* images = nullptr) {
    const std::size_t n = sensor.streams();
    if (!t.enabled()) {
        report.samples.assign(n, t.min);
        auto out = render_streams(tracer, spec, sensor, std::vector<StreamRun>(n, {0, t.min}), seed, orders, ctl,
                                  counts, images);
        for (std::size_t k = 0; k < n; ++k) report.samples[k] = out[k].samples();
        return out;
    }
    const double share = double(t.pilot) / double(t.pilot + t.min);
    RenderControl pc = ctl;
    if (ctl.progress) pc.progress = [&](double f) { ctl.progress(share * f); };
    const std::uint64_t before = counts.samples;
    const auto pilot = render_streams(tracer, spec, sensor, std::vector<StreamRun>(n, {0, t.pilot}), seed, orders, pc,
                                      counts, nullptr);
    report.pilot_samples = counts.samples - before;
    std::vector<StreamRun> runs(n);
    for (std::size_t k = 0; k < n; ++k) {
        runs[k] = {t.pilot, required_samples(pilot[k], t)};
        if (runs[k].count >= t.max && t.max > t.min) ++report.at_max;
    }
    if (counts.stopped) {
        report.samples.assign(n, 0);
        return std::vector<TallyStats>(n, TallyStats(spec.bands->size(), orders));
    }
    RenderControl fc = ctl;
    if (ctl.progress) fc.progress = [&](double f) { ctl.progress(share + (1 - share) * f); };
    auto out = render_streams(tracer, spec, sensor, runs, seed, orders, fc, counts, images);
    report.samples.resize(n);
    for (std::size_t k = 0; k < n; ++k) {
        report.samples[k] = out[k].samples();
        const double r = error_ratio(out[k], t);
        report.worst_ratio = std::max(report.worst_ratio, r);
        if (r > 1.1) ++report.missed;
    }
    return out;
}

}  // namespace ararat
