#pragma once
/// \file
/// Counter-based random streams (Salmon et al. 2011, "Parallel random numbers: as easy as
/// 1, 2, 3", SC'11: Philox4x32-10). A stream is keyed by (seed, pixel, sample, bounce), so
/// the numbers a path sees depend only on those keys, never on threads or scheduling.
#include <array>
#include <bit>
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

/// SplitMix64 finaliser (Steele, Lea & Flood 2014): a fast 64-bit mixing bijection.
constexpr std::uint64_t mix64(std::uint64_t z) {
    z += 0x9E3779B97F4A7C15ull;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
    return z ^ (z >> 31);
}

/// A pseudo-random bijection of [0, n) keyed by `key`: a 4-round Feistel network on the
/// smallest even number of bits that holds n - 1, cycle-walking back into [0, n) (Black &
/// Rogaway 2002, "Ciphers with arbitrary finite domains"); at most 4 rounds of walking are
/// expected. Pairs the strata of two stratified dimensions at random (Latin-hypercube
/// pairing, McKay et al. 1979), so that stratum i of one is not tied to stratum i of another.
constexpr std::uint64_t permute_index(std::uint64_t i, std::uint64_t n, std::uint64_t key) {
    if (n <= 1) return 0;
    int bits = 64 - std::countl_zero(n - 1);
    bits += bits & 1;
    const int half = bits / 2;
    const std::uint64_t mask = (std::uint64_t(1) << half) - 1;
    const std::uint64_t k = mix64(key);
    do {
        std::uint64_t l = i >> half, r = i & mask;
        for (std::uint64_t round = 0; round < 4; ++round) {
            const std::uint64_t f = mix64(r ^ (k + round * 0xD1B54A32D192ED03ull)) & mask;
            const std::uint64_t t = l ^ f;
            l = r;
            r = t;
        }
        i = (l << half) | r;
    } while (i >= n);
    return i;
}

/// One independent stream of uniform numbers. Cheap to construct (no state beyond keys).
/// Counter words: ctr[0] = pixel bits 0-31; ctr[1] = pixel bits 32-47 | sample bits 32-47 << 16;
/// ctr[2] = sample bits 0-31; ctr[3] = bounce << 28 | block index (28 bits). Every key bit has
/// its own counter bit, so no two (pixel, sample, bounce) triples share a stream; a stream has
/// 2^28 blocks of 4 words and wraps onto itself past them, never onto another stream.
class RngStream {
public:
    static constexpr std::uint64_t kMaxPixel = 1ull << 48;   ///< pixel ids must be below this
    static constexpr std::uint64_t kMaxSample = 1ull << 48;  ///< sample indices must be below this
    static constexpr std::uint32_t kMaxBounce = 16;          ///< sub-streams per sample
    static constexpr std::uint32_t kBlockBits = 28;          ///< 2^28 blocks of 4 words per stream

    /// seed: the job's seed; pixel: a sample-location id below 2^48 (view, pixel, ...);
    /// sample: index of the sample in that pixel, below 2^48; bounce: sub-stream index < 16.
    RngStream(std::uint64_t seed, std::uint64_t pixel, std::uint64_t sample, std::uint32_t bounce)
        : key_{std::uint32_t(seed), std::uint32_t(seed >> 32)},
          ctr_{std::uint32_t(pixel), std::uint32_t((pixel >> 32) & 0xFFFFu) | std::uint32_t((sample >> 32) << 16),
               std::uint32_t(sample), (bounce & 0xFu) << kBlockBits},
          base3_(ctr_[3]) {}

    std::uint32_t next_u32() {
        if (used_ == 4) {
            block_ = philox4x32(ctr_, key_);
            // low 28 bits: block index within this (bounce) sub-stream; wraps within it
            ctr_[3] = base3_ | ((ctr_[3] + 1) & ((1u << kBlockBits) - 1));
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
    std::uint32_t base3_;
    std::array<std::uint32_t, 4> block_{};
    int used_ = 4;
};

}  // namespace ararat
