#pragma once
/// \file
/// Small fixed-size vectors. Vec3<double> places the scene; Vec3<Real> traces it.
#include <algorithm>
#include <cmath>
#include <cstddef>

#include "ararat/core/math.hpp"

namespace ararat {

template <class T>
struct Vec2 {
    T x{}, y{};
    constexpr Vec2() = default;
    constexpr Vec2(T x_, T y_) : x(x_), y(y_) {}
    constexpr T operator[](std::size_t i) const { return i == 0 ? x : y; }
    constexpr T& operator[](std::size_t i) { return i == 0 ? x : y; }
    friend constexpr Vec2 operator+(Vec2 a, Vec2 b) { return {a.x + b.x, a.y + b.y}; }
    friend constexpr Vec2 operator-(Vec2 a, Vec2 b) { return {a.x - b.x, a.y - b.y}; }
    friend constexpr Vec2 operator*(Vec2 a, T s) { return {a.x * s, a.y * s}; }
    friend constexpr bool operator==(Vec2 a, Vec2 b) = default;
};

template <class T>
struct Vec3 {
    T x{}, y{}, z{};
    constexpr Vec3() = default;
    constexpr Vec3(T x_, T y_, T z_) : x(x_), y(y_), z(z_) {}
    constexpr explicit Vec3(T s) : x(s), y(s), z(s) {}
    /// Conversion between precisions (explicit: narrowing must be visible).
    template <class U>
    constexpr explicit Vec3(const Vec3<U>& o) : x(T(o.x)), y(T(o.y)), z(T(o.z)) {}

    constexpr T operator[](std::size_t i) const { return i == 0 ? x : (i == 1 ? y : z); }
    constexpr T& operator[](std::size_t i) { return i == 0 ? x : (i == 1 ? y : z); }

    constexpr Vec3 operator-() const { return {-x, -y, -z}; }
    constexpr Vec3& operator+=(Vec3 o) { x += o.x; y += o.y; z += o.z; return *this; }
    constexpr Vec3& operator-=(Vec3 o) { x -= o.x; y -= o.y; z -= o.z; return *this; }
    constexpr Vec3& operator*=(T s) { x *= s; y *= s; z *= s; return *this; }
    constexpr Vec3& operator/=(T s) { return *this *= (T(1) / s); }

    friend constexpr Vec3 operator+(Vec3 a, Vec3 b) { return {a.x + b.x, a.y + b.y, a.z + b.z}; }
    friend constexpr Vec3 operator-(Vec3 a, Vec3 b) { return {a.x - b.x, a.y - b.y, a.z - b.z}; }
    friend constexpr Vec3 operator*(Vec3 a, Vec3 b) { return {a.x * b.x, a.y * b.y, a.z * b.z}; }
    friend constexpr Vec3 operator/(Vec3 a, Vec3 b) { return {a.x / b.x, a.y / b.y, a.z / b.z}; }
    friend constexpr Vec3 operator*(Vec3 a, T s) { return {a.x * s, a.y * s, a.z * s}; }
    friend constexpr Vec3 operator*(T s, Vec3 a) { return {a.x * s, a.y * s, a.z * s}; }
    friend constexpr Vec3 operator/(Vec3 a, T s) { return a * (T(1) / s); }
    friend constexpr bool operator==(Vec3 a, Vec3 b) = default;
};

using Vec3d = Vec3<double>;
using Vec3f = Vec3<float>;
using Vec3r = Vec3<Real>;
using Vec2d = Vec2<double>;
using Vec2r = Vec2<Real>;

template <class T> constexpr T dot(Vec3<T> a, Vec3<T> b) { return a.x * b.x + a.y * b.y + a.z * b.z; }
template <class T> constexpr T abs_dot(Vec3<T> a, Vec3<T> b) { T d = dot(a, b); return d < T(0) ? -d : d; }
template <class T>
constexpr Vec3<T> cross(Vec3<T> a, Vec3<T> b) {
    return {a.y * b.z - a.z * b.y, a.z * b.x - a.x * b.z, a.x * b.y - a.y * b.x};
}
template <class T> constexpr T length_squared(Vec3<T> a) { return dot(a, a); }
template <class T> inline T length(Vec3<T> a) { return std::sqrt(dot(a, a)); }
/// Unit vector along a; the caller guarantees a != 0.
template <class T> inline Vec3<T> normalize(Vec3<T> a) { return a / length(a); }
template <class T> constexpr Vec3<T> min(Vec3<T> a, Vec3<T> b) {
    return {std::min(a.x, b.x), std::min(a.y, b.y), std::min(a.z, b.z)};
}
template <class T> constexpr Vec3<T> max(Vec3<T> a, Vec3<T> b) {
    return {std::max(a.x, b.x), std::max(a.y, b.y), std::max(a.z, b.z)};
}
template <class T> inline Vec3<T> abs(Vec3<T> a) { return {std::abs(a.x), std::abs(a.y), std::abs(a.z)}; }
template <class T> constexpr T min_component(Vec3<T> a) { return std::min(a.x, std::min(a.y, a.z)); }
template <class T> constexpr T max_component(Vec3<T> a) { return std::max(a.x, std::max(a.y, a.z)); }
/// Index (0,1,2) of the largest component.
template <class T> constexpr int max_dimension(Vec3<T> a) {
    return (a.x > a.y) ? (a.x > a.z ? 0 : 2) : (a.y > a.z ? 1 : 2);
}
template <class T> inline bool is_finite(Vec3<T> a) {
    return std::isfinite(a.x) && std::isfinite(a.y) && std::isfinite(a.z);
}
/// Reflect v about the unit normal n (v points away from the surface).
template <class T> constexpr Vec3<T> reflect(Vec3<T> v, Vec3<T> n) { return T(2) * dot(v, n) * n - v; }

/// Unit vector of zenith theta (from +z) and azimuth phi clockwise from north (+y), as in
/// docs/physics.md.
inline Vec3d direction_from_angles(double zenith_rad, double azimuth_rad) {
    const double st = std::sin(zenith_rad);
    return {st * std::sin(azimuth_rad), st * std::cos(azimuth_rad), std::cos(zenith_rad)};
}

}  // namespace ararat
