// Statistics and independence of the counter-based streams (fixed keys, so deterministic).
#include <cmath>
#include <set>
#include <vector>

#include "ararat/core/rng.hpp"
#include "catch.hpp"
#include "stat_util.hpp"

using namespace ararat;

TEST_CASE("philox4x32-10 matches the Random123 known-answer vectors", "[rng]") {
    // From Random123's kat_vectors (philox4x32 10 rounds).
    auto r = philox4x32({0, 0, 0, 0}, {0, 0});
    CHECK(r == std::array<std::uint32_t, 4>{0x6627e8d5u, 0xe169c58du, 0xbc57ac4cu, 0x9b00dbd8u});
    r = philox4x32({0xffffffffu, 0xffffffffu, 0xffffffffu, 0xffffffffu}, {0xffffffffu, 0xffffffffu});
    CHECK(r == std::array<std::uint32_t, 4>{0x408f276du, 0x41c83b0eu, 0xa20bc7c6u, 0x6d5451fdu});
    r = philox4x32({0x243f6a88u, 0x85a308d3u, 0x13198a2eu, 0x03707344u}, {0xa4093822u, 0x299f31d0u});
    CHECK(r == std::array<std::uint32_t, 4>{0xd16cfe09u, 0x94fdccebu, 0x5001e420u, 0x24126ea1u});
}

TEST_CASE("streams are reproducible and keyed", "[rng]") {
    RngStream a(7, 11, 13, 2), b(7, 11, 13, 2);
    for (int i = 0; i < 100; ++i) REQUIRE(a.next_u32() == b.next_u32());
    // every key component changes the stream
    std::set<std::uint32_t> firsts;
    for (auto s : {RngStream(7, 11, 13, 2), RngStream(8, 11, 13, 2), RngStream(7, 12, 13, 2),
                   RngStream(7, 11, 14, 2), RngStream(7, 11, 13, 3), RngStream(7, 11ull << 32, 13, 2)}) {
        firsts.insert(s.next_u32());
    }
    CHECK(firsts.size() == 6);
}

TEST_CASE("uniform floats pass chi-square over 1000 cells", "[rng]") {
    RngStream s(1, 2, 3, 0);
    const int cells = 1000, n = 1'000'000;
    std::vector<double> obs(cells, 0.0), exp(cells, double(n) / cells);
    for (int i = 0; i < n; ++i) {
        const float u = s.next_float();
        REQUIRE(u >= 0.f);
        REQUIRE(u < 1.f);
        obs[std::size_t(u * cells)] += 1;
    }
    const auto r = test::chi_square(obs, exp);
    INFO("chi2 " << r.statistic << " dof " << r.dof << " p " << r.p_value);
    CHECK(r.p_value > 1e-3);
}

TEST_CASE("consecutive pairs are uniform in 2-D (serial test)", "[rng]") {
    RngStream s(99, 0, 0, 0);
    const int side = 32, n = 1'000'000;
    std::vector<double> obs(side * side, 0.0), exp(side * side, double(n) / (side * side));
    for (int i = 0; i < n; ++i) {
        const int a = int(s.next_double() * side), b = int(s.next_double() * side);
        obs[std::size_t(a * side + b)] += 1;
    }
    const auto r = test::chi_square(obs, exp);
    INFO("chi2 " << r.statistic << " dof " << r.dof << " p " << r.p_value);
    CHECK(r.p_value > 1e-3);
}

TEST_CASE("neighbouring keys give uncorrelated streams", "[rng]") {
    // Pairs of streams that differ in one key (adjacent pixels, samples, bounces): the
    // correlation of their outputs over n draws is ~N(0, 1/n); 5 sigma bound.
    const int n = 200'000;
    const double bound = 5.0 / std::sqrt(double(n));
    auto corr = [&](RngStream x, RngStream y) {
        double sx = 0, sy = 0, sxx = 0, syy = 0, sxy = 0;
        for (int i = 0; i < n; ++i) {
            const double a = x.next_double(), b = y.next_double();
            sx += a; sy += b; sxx += a * a; syy += b * b; sxy += a * b;
        }
        const double cov = sxy / n - sx / n * sy / n;
        return cov / std::sqrt((sxx / n - sx / n * sx / n) * (syy / n - sy / n * sy / n));
    };
    CHECK(std::abs(corr(RngStream(1, 5, 0, 0), RngStream(1, 6, 0, 0))) < bound);
    CHECK(std::abs(corr(RngStream(1, 5, 0, 0), RngStream(1, 5, 1, 0))) < bound);
    CHECK(std::abs(corr(RngStream(1, 5, 0, 0), RngStream(1, 5, 0, 1))) < bound);
    CHECK(std::abs(corr(RngStream(1, 5, 0, 0), RngStream(2, 5, 0, 0))) < bound);
}

TEST_CASE("every output bit is balanced", "[rng]") {
    RngStream s(3, 1, 4, 1);
    const int n = 400'000;
    int ones[32] = {};
    for (int i = 0; i < n; ++i) {
        const std::uint32_t v = s.next_u32();
        for (int b = 0; b < 32; ++b) ones[b] += int((v >> b) & 1u);
    }
    // binomial(n, 1/2): sigma = sqrt(n)/2; 5 sigma per bit, 32 bits
    for (int b = 0; b < 32; ++b) CHECK(std::abs(ones[b] - n / 2) < 5 * std::sqrt(double(n)) / 2);
}
