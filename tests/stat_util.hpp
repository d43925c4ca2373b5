#pragma once
// Statistical helpers for tests: chi-square goodness of fit with pooling of low-count cells
// and a Sidak-corrected threshold (pbrt-v4 / Mitsuba style).
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <numeric>
#include <utility>
#include <vector>

namespace ararat::test {

/// Regularised upper incomplete gamma Q(a, x) (Numerical Recipes: series or continued fraction).
inline double gamma_q(double a, double x) {
    if (x <= 0) return 1.0;
    const double gln = std::lgamma(a);
    if (x < a + 1) {
        double ap = a, sum = 1.0 / a, del = sum;
        for (int n = 0; n < 10000; ++n) {
            ap += 1;
            del *= x / ap;
            sum += del;
            if (std::abs(del) < std::abs(sum) * 1e-15) break;
        }
        return 1.0 - sum * std::exp(-x + a * std::log(x) - gln);
    }
    double b = x + 1 - a, c = 1e300, d = 1 / b, h = d;
    for (int i = 1; i < 10000; ++i) {
        const double an = -i * (i - a);
        b += 2;
        d = an * d + b;
        if (std::abs(d) < 1e-300) d = 1e-300;
        c = b + an / c;
        if (std::abs(c) < 1e-300) c = 1e-300;
        d = 1 / d;
        const double del = d * c;
        h *= del;
        if (std::abs(del - 1) < 1e-15) break;
    }
    return std::exp(-x + a * std::log(x) - gln) * h;
}

struct ChiSquareResult {
    double statistic = 0;
    int dof = 0;
    double p_value = 1;
};

/// Pearson chi-square of observed counts against expected counts; cells whose expected count
/// is below min_expected are pooled together (and the pool dropped if still too small).
inline ChiSquareResult chi_square(const std::vector<double>& observed, const std::vector<double>& expected,
                                  double min_expected = 5.0) {
    std::vector<std::size_t> idx(expected.size());
    std::iota(idx.begin(), idx.end(), 0);
    std::sort(idx.begin(), idx.end(), [&](std::size_t a, std::size_t b) { return expected[a] < expected[b]; });
    ChiSquareResult r;
    double pool_obs = 0, pool_exp = 0;
    int cells = 0;
    for (std::size_t i : idx) {
        if (expected[i] < min_expected) {
            pool_obs += observed[i];
            pool_exp += expected[i];
        } else {
            r.statistic += (observed[i] - expected[i]) * (observed[i] - expected[i]) / expected[i];
            ++cells;
        }
    }
    if (pool_exp >= min_expected) {
        r.statistic += (pool_obs - pool_exp) * (pool_obs - pool_exp) / pool_exp;
        ++cells;
    } else if (pool_obs > 0 && pool_exp == 0) {
        r.statistic = 1e300;  // samples where the pdf is zero: certain failure
    }
    r.dof = cells - 1;
    r.p_value = r.dof > 0 ? gamma_q(0.5 * r.dof, 0.5 * r.statistic) : 1.0;
    return r;
}

/// Significance per test when n_tests independent tests share an overall level alpha (Sidak).
inline double sidak_alpha(double alpha, int n_tests) { return 1.0 - std::pow(1.0 - alpha, 1.0 / n_tests); }

}  // namespace ararat::test
