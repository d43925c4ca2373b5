#pragma once
/// \file
/// Tallies (DESIGN §1): every estimate split into single-uncollided (one scattering, by the
/// ground), single-collided (one scattering, by anything else), multiple (two or more) and per
/// order 1..K; each with its standard error from the per-sample variance.
#include <array>
#include <cstddef>
#include <vector>

#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"

namespace ararat {

inline constexpr int kMaxTalliedOrders = 32;

/// Contributions of one primary sample (all its branches), per band.
struct SampleTally {
    SpectralBundle total, uncollided, collided, multiple;
    std::array<SpectralBundle, kMaxTalliedOrders> by_order;
    int n_orders = 0;

    SampleTally(std::size_t bands, int orders) : total(bands, 0.f), uncollided(bands, 0.f),
        collided(bands, 0.f), multiple(bands, 0.f), n_orders(orders) {
        for (int k = 0; k < n_orders; ++k) by_order[std::size_t(k)] = SpectralBundle(bands, 0.f);
    }
    /// Adds light that reached the sensor after `order` scatterings (0: sky seen directly).
    void add(int order, bool by_ground, const SpectralBundle& c) {
        total += c;
        if (order == 1) (by_ground ? uncollided : collided) += c;
        else if (order >= 2) multiple += c;
        if (order >= 1 && order <= n_orders) by_order[std::size_t(order - 1)] += c;
    }
};

/// Running statistics of every tallied quantity of one view, per band.
/// Index: quantity q (0 total, 1 uncollided, 2 collided, 3 multiple, 4 + k order k+1) x band.
class TallyStats {
public:
    TallyStats() = default;
    TallyStats(std::size_t bands, int orders) : bands_(bands), orders_(orders),
        stats_((4 + std::size_t(orders)) * bands) {}

    /// Adds one sample, each band scaled by scale[b] (e.g. pi / E_total for a BRF).
    void add(const SampleTally& t, const std::vector<double>& scale) {
        for (std::size_t b = 0; b < bands_; ++b) {
            const double s = scale[b];
            stats_[0 * bands_ + b].add(double(t.total[b]) * s);
            stats_[1 * bands_ + b].add(double(t.uncollided[b]) * s);
            stats_[2 * bands_ + b].add(double(t.collided[b]) * s);
            stats_[3 * bands_ + b].add(double(t.multiple[b]) * s);
            for (int k = 0; k < orders_; ++k)
                stats_[(4 + std::size_t(k)) * bands_ + b].add(double(t.by_order[std::size_t(k)][b]) * s);
        }
    }
    /// Merges another accumulator (call in a fixed order for bitwise-reproducible results).
    void merge(const TallyStats& o) {
        for (std::size_t i = 0; i < stats_.size(); ++i) stats_[i].merge(o.stats_[i]);
    }
    const RunningStat& total(std::size_t b) const { return stats_[b]; }
    const RunningStat& uncollided(std::size_t b) const { return stats_[bands_ + b]; }
    const RunningStat& collided(std::size_t b) const { return stats_[2 * bands_ + b]; }
    const RunningStat& multiple(std::size_t b) const { return stats_[3 * bands_ + b]; }
    const RunningStat& order(int k, std::size_t b) const { return stats_[(4 + std::size_t(k)) * bands_ + b]; }
    std::size_t bands() const { return bands_; }
    int orders() const { return orders_; }
    std::uint64_t samples() const { return stats_.empty() ? 0 : stats_[0].n; }

private:
    std::size_t bands_ = 0;
    int orders_ = 0;
    std::vector<RunningStat> stats_;
};

}  // namespace ararat
