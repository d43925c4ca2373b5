#pragma once
/// \file
/// Counter-based random streams (Salmon et al. 2011, "Parallel random numbers: as easy as
/// 1, 2, 3", SC'11: Philox4x32-10). A stream is keyed by (seed, pixel, sample, bounce), so
/// the numbers a path sees depend only on those keys, never on threads or scheduling.
#include <array>
#include <cstdint>

namespace ararat {

/// Philox4x32 with 10 rounds: a bijection of a 128-bit counter under a 64-bit key.
inline std::array<std::uint32_t, 4> philox4x32(std::array<std::uint32_t, 4> ctr,
                                               std::array<std::uint32_t, 2> key) {
    constexpr std::uint32_t kM0 = 0xD2511F53u, kM1 = 0xCD9E8D57u;
    constexpr std::uint32_t kW0 = 0x9E3779B9u, kW1 = 0xBB67AE85u;
    for (int round = 0; round < 10; ++round) {
        const std::uint64_t p0 = std::uint64_t(kM0) * ctr[0];
        const std::uint64_t p1 = std::uint64_t(kM1) * ctr[2];
        const std::uint32_t hi0 = std::uint32_t(p0 >> 32), lo0 = std::uint32_t(p0);
        const std::uint32_t hi1 = std::uint32_t(p1 >> 32), lo1 = std::uint32_t(p1);
        ctr = {hi1 ^ ctr[1] ^ key[0], lo1, hi0 ^ ctr[3] ^ key[1], lo0};
        key[0] += kW0;
        key[1] += kW1;
    }
    return ctr;
}

/// One independent stream of uniform numbers. Cheap to construct (no state beyond keys);
/// each call to next_u32 consumes one 32-bit word; 2^20 blocks of 4 words per stream.
class RngStream {
public:
    /// seed: the job's seed; pixel: any 64-bit sample-location id (view, pixel, ...);
    /// sample: index of the sample in that pixel; bounce: path vertex / sub-stream index.
    RngStream(std::uint64_t seed, std::uint64_t pixel, std::uint32_t sample, std::uint32_t bounce)
        : key_{std::uint32_t(seed), std::uint32_t(seed >> 32)},
          ctr_{std::uint32_t(pixel), std::uint32_t(pixel >> 32), sample, bounce << 20} {}

    std::uint32_t next_u32() {
        if (used_ == 4) {
            block_ = philox4x32(ctr_, key_);
            ++ctr_[3];  // low 20 bits: block index within this (bounce) sub-stream
            used_ = 0;
        }
        return block_[used_++];
    }
    /// Uniform in [0, 1) with 24 random bits (exactly representable in float).
    float next_float() { return float(next_u32() >> 8) * 0x1p-24f; }
    /// Uniform in [0, 1) with 53 random bits.
    double next_double() {
        const std::uint64_t a = next_u32() >> 5, b = next_u32() >> 6;
        return double(a * 67108864ull + b) * 0x1p-53;
    }

private:
    std::array<std::uint32_t, 2> key_;
    std::array<std::uint32_t, 4> ctr_;
    std::array<std::uint32_t, 4> block_{};
    int used_ = 4;
};

}  // namespace ararat
