#pragma once
/// \file
/// Small helpers shared by the benchmark programs (`ararat bench`, tests/bench/yardstick_*):
/// comma lists, medians and quantiles, CPU clocks. Benchmark code, in the internal library
/// ararat::bench (libararat/src/bench) rather than the public headers: the clocks are POSIX
/// (clock_gettime).
#include <time.h>

#include <algorithm>
#include <cstddef>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

namespace ararat::bench {

/// "a,b,,c" -> {"a", "b", "c"}.
inline std::vector<std::string> split_list(const std::string& s) {
    std::vector<std::string> out;
    std::stringstream ss(s);
    std::string item;
    while (std::getline(ss, item, ','))
        if (!item.empty()) out.push_back(item);
    return out;
}

/// "1,2" -> {1, 2}: a comma list of integers, each raised to at least lo. Throws
/// std::invalid_argument naming `what` and the item for anything that is not an integer.
inline std::vector<int> int_list(const std::string& s, const std::string& what, int lo = 1) {
    std::vector<int> out;
    for (const std::string& item : split_list(s)) {
        std::size_t used = 0;
        int n = 0;
        try {
            n = std::stoi(item, &used);
        } catch (const std::exception&) {
            used = 0;
        }
        if (used != item.size() || used == 0)
            throw std::invalid_argument(what + ": expected a comma list of integers, got '" + item + "'");
        out.push_back(std::max(lo, n));
    }
    return out;
}

/// Linear-interpolated quantile q in [0, 1] of v (0 for an empty v).
inline double quantile(std::vector<double> v, double q) {
    if (v.empty()) return 0.0;
    std::sort(v.begin(), v.end());
    const double x = q * double(v.size() - 1);
    const auto i = std::size_t(x);
    const double f = x - double(i);
    return i + 1 < v.size() ? v[i] * (1 - f) + v[i + 1] * f : v[i];
}
inline double median(std::vector<double> v) { return quantile(std::move(v), 0.5); }

/// CPU seconds of the whole process (all threads): robust against other load on a shared machine.
inline double process_cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}
/// CPU seconds of the calling thread.
inline double thread_cpu_seconds() {
    timespec ts;
    clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
    return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

}  // namespace ararat::bench
