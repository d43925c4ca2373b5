#pragma once
/// \file
/// Tallies (docs/physics.md): every estimate split into unscattered (sky light reaching the
/// sensor directly, order 0), single-uncollided (one scattering, by the ground), single-collided
/// (one scattering, by anything else) and multiple (two or more), so that
/// total = unscattered + uncollided + collided + multiple; and per order 1..K. Each with its
/// standard error from the per-sample variance.
#include <array>
#include <cstddef>
#include <vector>

#include "ararat/core/spectrum.hpp"
#include "ararat/core/stats.hpp"

namespace ararat {

inline constexpr int kMaxTalliedOrders = 32;

/// Quantity indices shared by SampleTally and TallyStats: total, uncollided, collided,
/// multiple, unscattered, then order k (1..K) at kOrder1 + k - 1.
enum TallyQuantity : std::size_t { kTotal = 0, kUncollided, kCollided, kMultiple, kUnscattered, kOrder1 };

/// Contributions of one primary sample (all its branches), per band: the kOrder1 fixed
/// quantities, then orders 1..K, each N bands. Only the (kOrder1 + K) x N values in use are
/// cleared (this is constructed once per camera path).
class SampleTally {
public:
    SampleTally(std::size_t bands, int orders) : nb_(bands), n_orders_(orders) {
        std::fill_n(v_, (kOrder1 + std::size_t(orders)) * bands, 0.f);
    }
    /// Adds light that reached the sensor after `order` scatterings (0: sky seen directly),
    /// the last of them by the ground when by_ground.
    void add(int order, bool by_ground, const SpectralBundle& c) {
        add_to(kTotal, c);
        if (order == 0) add_to(kUnscattered, c);
        else if (order == 1) add_to(by_ground ? kUncollided : kCollided, c);
        else add_to(kMultiple, c);
        if (order >= 1 && order <= n_orders_) add_to(kOrder1 + std::size_t(order) - 1, c);
    }
    float total(std::size_t b) const { return v_[b]; }
    float uncollided(std::size_t b) const { return v_[kUncollided * nb_ + b]; }
    float collided(std::size_t b) const { return v_[kCollided * nb_ + b]; }
    float multiple(std::size_t b) const { return v_[kMultiple * nb_ + b]; }
    float unscattered(std::size_t b) const { return v_[kUnscattered * nb_ + b]; }
    /// order k = 1..K
    float order(int k, std::size_t b) const { return v_[(kOrder1 + std::size_t(k) - 1) * nb_ + b]; }
    /// quantity q (a TallyQuantity, or kOrder1 + k - 1 for order k)
    float quantity(std::size_t q, std::size_t b) const { return v_[q * nb_ + b]; }
    int orders() const { return n_orders_; }
    std::size_t bands() const { return nb_; }

private:
    void add_to(std::size_t q, const SpectralBundle& c) {
        float* d = v_ + q * nb_;
        for (std::size_t b = 0; b < nb_; ++b) d[b] += c[b];
    }
    std::size_t nb_;
    int n_orders_;
    float v_[(kOrder1 + kMaxTalliedOrders) * kMaxBands];
};

/// Running statistics of every tallied quantity of one view, per band (index: quantity x band).
class TallyStats {
public:
    TallyStats() = default;
    TallyStats(std::size_t bands, int orders) : bands_(bands), orders_(orders),
        stats_((kOrder1 + std::size_t(orders)) * bands) {}

    /// Adds one sample, each band scaled by scale[b] (e.g. pi / E_total for a BRF).
    void add(const SampleTally& t, const std::vector<double>& scale) {
        const std::size_t nq = kOrder1 + std::size_t(orders_);
        for (std::size_t q = 0; q < nq; ++q)
            for (std::size_t b = 0; b < bands_; ++b) stats_[q * bands_ + b].add(double(t.quantity(q, b)) * scale[b]);
    }
    /// Merges another accumulator (call in a fixed order for bitwise-reproducible results).
    void merge(const TallyStats& o) {
        for (std::size_t i = 0; i < stats_.size(); ++i) stats_[i].merge(o.stats_[i]);
    }
    const RunningStat& total(std::size_t b) const { return stats_[b]; }
    const RunningStat& uncollided(std::size_t b) const { return stats_[kUncollided * bands_ + b]; }
    const RunningStat& collided(std::size_t b) const { return stats_[kCollided * bands_ + b]; }
    const RunningStat& multiple(std::size_t b) const { return stats_[kMultiple * bands_ + b]; }
    const RunningStat& unscattered(std::size_t b) const { return stats_[kUnscattered * bands_ + b]; }
    /// order k = 1..K
    const RunningStat& order(int k, std::size_t b) const {
        return stats_[(kOrder1 + std::size_t(k) - 1) * bands_ + b];
    }
    std::size_t bands() const { return bands_; }
    int orders() const { return orders_; }
    std::uint64_t samples() const { return stats_.empty() ? 0 : stats_[0].n; }

private:
    std::size_t bands_ = 0;
    int orders_ = 0;
    std::vector<RunningStat> stats_;
};

}  // namespace ararat
