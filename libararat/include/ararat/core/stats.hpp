#pragma once
/// \file
/// Per-thread counters merged after a parallel loop (no atomics in the hot path), and a
/// numerically stable running mean/variance (Welford 1962; Chan et al. 1979 for merging).
#include <cmath>
#include <cstdint>

namespace ararat {

struct TraceCounters {
    std::uint64_t rays = 0;         ///< closest-hit queries
    std::uint64_t shadow_rays = 0;  ///< any-hit queries
    std::uint64_t depth_limited = 0;  ///< paths stopped by the safety depth limit
    /// rays that met more than max_transparent transparent surfaces in a row: absorbed (a view
    /// or scattered ray) or blocked (a shadow ray), one rule for both
    std::uint64_t transparent_limited = 0;
    TraceCounters& operator+=(const TraceCounters& o) {
        rays += o.rays;
        shadow_rays += o.shadow_rays;
        depth_limited += o.depth_limited;
        transparent_limited += o.transparent_limited;
        return *this;
    }
};

/// Running mean and variance of a sequence of samples.
struct RunningStat {
    std::uint64_t n = 0;
    double mean = 0.0;
    double m2 = 0.0;  ///< sum of squared deviations from the mean

    void add(double x) {
        ++n;
        const double d = x - mean;
        mean += d / double(n);
        m2 += d * (x - mean);
    }
    void merge(const RunningStat& o) {
        if (o.n == 0) return;
        if (n == 0) { *this = o; return; }
        const double nt = double(n + o.n);
        const double d = o.mean - mean;
        mean += d * double(o.n) / nt;
        m2 += o.m2 + d * d * double(n) * double(o.n) / nt;
        n += o.n;
    }
    /// Unbiased sample variance (0 with fewer than two samples).
    double variance() const { return n > 1 ? m2 / double(n - 1) : 0.0; }
    /// Standard error of the mean.
    double stderr_mean() const { return n > 1 ? std::sqrt(variance() / double(n)) : 0.0; }
};

}  // namespace ararat
