// The benchmark programs' list and quantile helpers (libararat/src/bench/bench_util.hpp, the
// internal library ararat::bench shared by `ararat bench` and tests/bench).
#include <vector>

#include "bench/bench_util.hpp"
#include "catch.hpp"

using namespace ararat;

TEST_CASE("bench helpers: comma lists of integers, quantiles", "[bench]") {
    using bench::int_list;
    CHECK(int_list("1,2", "--threads") == std::vector<int>{1, 2});
    CHECK(int_list("0,,4", "--threads") == std::vector<int>{1, 4});  // raised to lo, empty items skipped
    for (const char* bad : {"x", "1,two", "2x", "1.5"}) {
        INFO(bad);
        CHECK_THROWS_WITH(int_list(bad, "--threads"), Catch::Contains("--threads"));
    }
    CHECK(bench::median({3, 1, 2}) == 2);
    CHECK(bench::median({4, 1, 2, 3}) == 2.5);
    CHECK(bench::quantile({0, 10}, 0.25) == 2.5);
    CHECK(bench::quantile({}, 0.5) == 0);
}
