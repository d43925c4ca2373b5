#pragma once
/// \file
/// Scalar constants and helpers shared by every module: the tracing precision typedef,
/// floating-point error bounds (pbrt-v4 §6.8 "gamma" bounds) and ulp stepping.
#include <bit>
#include <cmath>
#include <cstdint>
#include <limits>

namespace ararat {

/// Precision used by ray tracing (primitives, hierarchy, rays). Scene placement and transforms
/// are always double; geometry is converted (after re-centring) when the scene is built.
/// ARARAT_TRACE_DOUBLE (Real = double) is not a build option: the hierarchy (accel/) is float
/// by design (docs/build.md). Only the core/ and geometry/ headers compile with it, which the
/// test regression.precision_float_double uses to compare float and double primitive tests.
#ifdef ARARAT_TRACE_DOUBLE
using Real = double;
#else
using Real = float;
#endif

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kTwoPi = 2.0 * kPi;
inline constexpr double kInvPi = 1.0 / kPi;
inline constexpr double kDegToRad = kPi / 180.0;

template <class T>
inline constexpr T kInf = std::numeric_limits<T>::infinity();

/// Machine epsilon of T halved (unit roundoff), as in Higham / pbrt-v4.
template <class T>
inline constexpr T kMachineEps = std::numeric_limits<T>::epsilon() * T(0.5);

/// Bound on the relative error of n successive roundings: gamma_n = n u / (1 - n u).
template <class T>
constexpr T gamma(int n) {
    return (T(n) * kMachineEps<T>) / (T(1) - T(n) * kMachineEps<T>);
}

constexpr double radians(double deg) { return deg * kDegToRad; }
constexpr double degrees(double rad) { return rad / kDegToRad; }

template <class T>
constexpr T sqr(T x) { return x * x; }

template <class T>
constexpr T clamp(T x, T lo, T hi) { return x < lo ? lo : (x > hi ? hi : x); }

/// sqrt that returns 0 for tiny negative arguments produced by rounding.
template <class T>
inline T safe_sqrt(T x) { return std::sqrt(x > T(0) ? x : T(0)); }

/// The next representable float above / below v (for conservative bounds).
inline float next_float_up(float v) {
    if (std::isinf(v) && v > 0.f) return v;
    if (v == -0.f) v = 0.f;
    std::uint32_t ui = std::bit_cast<std::uint32_t>(v);
    ui = v >= 0.f ? ui + 1 : ui - 1;
    return std::bit_cast<float>(ui);
}
inline float next_float_down(float v) {
    if (std::isinf(v) && v < 0.f) return v;
    if (v == 0.f) v = -0.f;
    std::uint32_t ui = std::bit_cast<std::uint32_t>(v);
    ui = v > 0.f ? ui - 1 : ui + 1;
    return std::bit_cast<float>(ui);
}
inline double next_float_up(double v) {
    if (std::isinf(v) && v > 0.) return v;
    if (v == -0.) v = 0.;
    std::uint64_t ui = std::bit_cast<std::uint64_t>(v);
    ui = v >= 0. ? ui + 1 : ui - 1;
    return std::bit_cast<double>(ui);
}
inline double next_float_down(double v) {
    if (std::isinf(v) && v < 0.) return v;
    if (v == 0.) v = -0.;
    std::uint64_t ui = std::bit_cast<std::uint64_t>(v);
    ui = v > 0. ? ui - 1 : ui + 1;
    return std::bit_cast<double>(ui);
}

/// Round a product up by one ulp (used by the conservative slab test).
template <class T>
inline T round_up(T v) { return next_float_up(v); }

}  // namespace ararat
