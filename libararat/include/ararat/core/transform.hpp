#pragma once
/// \file
/// Affine transforms in double precision (scene placement, clones). A transform maps
/// prototype (local) coordinates to world coordinates: p_world = M p_local + t.
#include <array>
#include <cmath>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/vec.hpp"

namespace ararat {

struct Transform {
    /// Row-major linear part and translation.
    std::array<double, 9> m{1, 0, 0, 0, 1, 0, 0, 0, 1};
    Vec3d t{0, 0, 0};

    static Transform identity() { return {}; }
    static Transform translate(Vec3d d) { Transform r; r.t = d; return r; }
    static Transform scale(Vec3d s) {
        Transform r;
        r.m = {s.x, 0, 0, 0, s.y, 0, 0, 0, s.z};
        return r;
    }
    /// Rotation by angle_deg about a coordinate axis (0 = x, 1 = y, 2 = z), right-handed.
    static Transform rotate_axis(int axis, double angle_deg) {
        const double c = std::cos(radians(angle_deg)), s = std::sin(radians(angle_deg));
        Transform r;
        if (axis == 0) r.m = {1, 0, 0, 0, c, -s, 0, s, c};
        else if (axis == 1) r.m = {c, 0, s, 0, 1, 0, -s, 0, c};
        else r.m = {c, -s, 0, s, c, 0, 0, 0, 1};
        return r;
    }
    static Transform from_matrix(const std::array<double, 9>& row_major, Vec3d trans = {}) {
        Transform r;
        r.m = row_major;
        r.t = trans;
        return r;
    }

    Vec3d apply_vector(Vec3d v) const {
        return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[3] * v.x + m[4] * v.y + m[5] * v.z,
                m[6] * v.x + m[7] * v.y + m[8] * v.z};
    }
    Vec3d apply_point(Vec3d p) const { return apply_vector(p) + t; }
    /// Normals transform by the inverse transpose; the result is not normalised.
    Vec3d apply_normal(Vec3d n) const { return inverse().apply_vector_transposed(n); }
    Vec3d apply_vector_transposed(Vec3d v) const {
        return {m[0] * v.x + m[3] * v.y + m[6] * v.z, m[1] * v.x + m[4] * v.y + m[7] * v.z,
                m[2] * v.x + m[5] * v.y + m[8] * v.z};
    }
    double determinant() const {
        return m[0] * (m[4] * m[8] - m[5] * m[7]) - m[1] * (m[3] * m[8] - m[5] * m[6]) +
               m[2] * (m[3] * m[7] - m[4] * m[6]);
    }
    /// Inverse; the caller guarantees determinant() != 0 (loaders reject singular matrices).
    Transform inverse() const {
        const double id = 1.0 / determinant();
        Transform r;
        r.m = {(m[4] * m[8] - m[5] * m[7]) * id, (m[2] * m[7] - m[1] * m[8]) * id,
               (m[1] * m[5] - m[2] * m[4]) * id, (m[5] * m[6] - m[3] * m[8]) * id,
               (m[0] * m[8] - m[2] * m[6]) * id, (m[2] * m[3] - m[0] * m[5]) * id,
               (m[3] * m[7] - m[4] * m[6]) * id, (m[1] * m[6] - m[0] * m[7]) * id,
               (m[0] * m[4] - m[1] * m[3]) * id};
        r.t = -r.apply_vector(t);
        return r;
    }
    /// Composition: (a * b)(p) = a(b(p)).
    friend Transform operator*(const Transform& a, const Transform& b) {
        Transform r;
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j)
                r.m[3 * i + j] = a.m[3 * i] * b.m[j] + a.m[3 * i + 1] * b.m[3 + j] +
                                 a.m[3 * i + 2] * b.m[6 + j];
        r.t = a.apply_point(b.t);
        return r;
    }
    /// World box of a transformed box (Arvo 1990: per-axis min/max of the matrix terms).
    Bbox3<double> apply_box(const Bbox3<double>& b) const {
        if (b.empty()) return b;
        Bbox3<double> r{t, t};
        for (int i = 0; i < 3; ++i)
            for (int j = 0; j < 3; ++j) {
                const double e = m[3 * i + j] * b.lo[j], f = m[3 * i + j] * b.hi[j];
                r.lo[i] += std::min(e, f);
                r.hi[i] += std::max(e, f);
            }
        return r;
    }
};

/// A transform in tracing precision, as stored per clone (3x4 row-major).
template <class T>
struct Affine3 {
    T m[12];
    Affine3() = default;
    explicit Affine3(const Transform& x) {
        for (int i = 0; i < 3; ++i) {
            for (int j = 0; j < 3; ++j) m[4 * i + j] = T(x.m[3 * i + j]);
            m[4 * i + 3] = T(x.t[i]);
        }
    }
    Vec3<T> point(Vec3<T> p) const {
        return {m[0] * p.x + m[1] * p.y + m[2] * p.z + m[3], m[4] * p.x + m[5] * p.y + m[6] * p.z + m[7],
                m[8] * p.x + m[9] * p.y + m[10] * p.z + m[11]};
    }
    Vec3<T> vector(Vec3<T> v) const {
        return {m[0] * v.x + m[1] * v.y + m[2] * v.z, m[4] * v.x + m[5] * v.y + m[6] * v.z,
                m[8] * v.x + m[9] * v.y + m[10] * v.z};
    }
    /// M^T v: with M the world-to-local linear part, this maps a local normal to world.
    Vec3<T> vector_transposed(Vec3<T> v) const {
        return {m[0] * v.x + m[4] * v.y + m[8] * v.z, m[1] * v.x + m[5] * v.y + m[9] * v.z,
                m[2] * v.x + m[6] * v.y + m[10] * v.z};
    }
};

}  // namespace ararat
