#pragma once
/// \file
/// Up to four consecutive triangles tested against one ray at once (one SIMD lane each), with
/// exactly the arithmetic of Triangle::intersect(r, rs, hit): the same operations in the same
/// order on each lane, so every lane's decision, t and barycentrics are bit-identical to the
/// scalar test's (the project builds with -ffp-contract=off), including the exact
/// double-precision edge functions of Woop et al. (2013), which are redone per lane in scalar
/// code for the rare lanes that need them. Used by the hierarchy's leaves (SceneGeometry),
/// where the triangles of a leaf sit next to each other in memory (leaf order).
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <type_traits>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/simd.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/triangle.hpp"

namespace ararat {

inline constexpr int kTrianglePacket = 4;

namespace detail {

using TriV = Simd<Real, kTrianglePacket>;
using TriM = decltype(TriV{} < TriV{});

/// Lane-wise max(a, max(b, c)) written as std::max is (a < b ? b : a), as max_component does.
inline TriV max3(TriV a, TriV b, TriV c) {
    const TriV bc = b < c ? c : b;
    return a < bc ? bc : a;
}
inline TriV vabs(TriV x) { return x < TriV{} ? -x : x; }

/// Vertex k (0, 1, 2) of t as lanes (x, y, z, next float of the struct): one unaligned load.
inline TriV load_vertex(const Triangle* t, int k) {
    static_assert(sizeof(Triangle) >= 4 * sizeof(Real) + 2 * sizeof(Vec3r) &&
                      offsetof(Triangle, v1) == sizeof(Vec3r) && offsetof(Triangle, v2) == 2 * sizeof(Vec3r),
                  "Triangle: three packed vertices followed by at least one more word");
    TriV v;
    std::memcpy(&v, reinterpret_cast<const unsigned char*>(t) + std::size_t(k) * sizeof(Vec3r), sizeof v);
    return v;
}
/// Rows 0..2 of the transpose of the 4 x 4 matrix with rows l0..l3.
inline void transpose3(TriV l0, TriV l1, TriV l2, TriV l3, TriV out[3]) {
    using I = Simd<std::conditional_t<sizeof(Real) == 4, std::int32_t, std::int64_t>, kTrianglePacket>;
#if defined(__clang__)
    const TriV t0 = __builtin_shufflevector(l0, l1, 0, 4, 1, 5), t1 = __builtin_shufflevector(l2, l3, 0, 4, 1, 5);
    const TriV t2 = __builtin_shufflevector(l0, l1, 2, 6, 3, 7), t3 = __builtin_shufflevector(l2, l3, 2, 6, 3, 7);
    out[0] = __builtin_shufflevector(t0, t1, 0, 1, 4, 5);
    out[1] = __builtin_shufflevector(t0, t1, 2, 3, 6, 7);
    out[2] = __builtin_shufflevector(t2, t3, 0, 1, 4, 5);
    (void)sizeof(I);
#else
    const TriV t0 = __builtin_shuffle(l0, l1, I{0, 4, 1, 5}), t1 = __builtin_shuffle(l2, l3, I{0, 4, 1, 5});
    const TriV t2 = __builtin_shuffle(l0, l1, I{2, 6, 3, 7}), t3 = __builtin_shuffle(l2, l3, I{2, 6, 3, 7});
    out[0] = __builtin_shuffle(t0, t1, I{0, 1, 4, 5});
    out[1] = __builtin_shuffle(t0, t1, I{2, 3, 6, 7});
    out[2] = __builtin_shuffle(t2, t3, I{0, 1, 4, 5});
#endif
}

/// Mask of lanes that hit in (r.t_min, r.t_max) and, per lane, t and the barycentrics
/// (b0 = v / det, b1 = w / det), for tris[0 .. count), 1 <= count <= 4.
[[gnu::always_inline]] inline unsigned triangle_packet_test(const Triangle* tris, int count, const Ray& r,
                                     const Triangle::RayShear& rs, TriV& t_out, TriV& inv_det_out,
                                     TriV& v_out, TriV& w_out) {
    const int kx = rs.kx, ky = rs.ky, kz = rs.kz;
    // Lanes past count repeat the last triangle (valid memory) and are masked off below.
    const Triangle* p[kTrianglePacket];
    for (int l = 0; l < kTrianglePacket; ++l) p[l] = tris + std::min(l, count - 1);
    // Per vertex: the four triangles' coordinates as rows x, y, z (a 4 x 4 transpose of one
    // 16-byte load per triangle), stored so that the ray's axis permutation is a row index.
    TriV rows[3][3];
    for (int k = 0; k < 3; ++k) {
        const TriV l0 = load_vertex(p[0], k), l1 = load_vertex(p[1], k), l2 = load_vertex(p[2], k),
                   l3 = load_vertex(p[3], k);
        transpose3(l0, l1, l2, l3, rows[k]);
    }
    const Real ox = r.org[kx], oy = r.org[ky], oz = r.org[kz];
    // a = v0 - org etc., permuted (x, y, z here are the axes kx, ky, kz).
    const TriV a_x = rows[0][kx] - ox, a_y = rows[0][ky] - oy, a_z = rows[0][kz] - oz;
    const TriV b_x = rows[1][kx] - ox, b_y = rows[1][ky] - oy, b_z = rows[1][kz] - oz;
    const TriV c_x = rows[2][kx] - ox, c_y = rows[2][ky] - oy, c_z = rows[2][kz] - oz;
    const Real sx = rs.sx, sy = rs.sy, sz = rs.sz;
    const TriV ax = a_x - sx * a_z, ay = a_y - sy * a_z;
    const TriV bx = b_x - sx * b_z, by = b_y - sy * b_z;
    const TriV cx = c_x - sx * c_z, cy = c_y - sy * c_z;
    TriV u = cx * by - cy * bx;
    TriV v = ax * cy - ay * cx;
    TriV w = bx * ay - by * ax;
    const unsigned live = (1u << count) - 1u;
    unsigned exact = lane_mask((u == TriV{}) | (v == TriV{}) | (w == TriV{})) & live;
    while (exact != 0) {  // on an edge or vertex: decide the signs exactly, as the scalar test
        const int l = std::countr_zero(exact);
        exact &= exact - 1;
        u[l] = det2_exact(cx[l], by[l], cy[l], bx[l]);
        v[l] = det2_exact(ax[l], cy[l], ay[l], cx[l]);
        w[l] = det2_exact(bx[l], ay[l], by[l], ax[l]);
    }
    const TriV zero{};
    const auto mixed = ((u < zero) | (v < zero) | (w < zero)) & ((u > zero) | (v > zero) | (w > zero));
    const TriV det = u + v + w;
    unsigned ok = live & ~lane_mask(mixed) & ~lane_mask(det == zero);
    if (ok == 0) return 0;
    const TriV az = sz * a_z, bz = sz * b_z, cz = sz * c_z;
    const TriV t_scaled = u * az + v * bz + w * cz;
    const TriV inv_det = Real(1) / det;
    const TriV t = t_scaled * inv_det;
    ok &= lane_mask((t > r.t_min) & (t < r.t_max));
    if (ok == 0) return 0;
    // pbrt-v4 §6.8.7 conservative t > 0 (see Triangle::intersect).
    const TriV max_zt = max3(vabs(az), vabs(bz), vabs(cz));
    const TriV max_xt = max3(vabs(ax), vabs(bx), vabs(cx));
    const TriV max_yt = max3(vabs(ay), vabs(by), vabs(cy));
    const TriV delta_z = gamma<Real>(3) * max_zt;
    const TriV delta_x = gamma<Real>(5) * (max_xt + max_zt);
    const TriV delta_y = gamma<Real>(5) * (max_yt + max_zt);
    const TriV delta_e =
        Real(2) * (gamma<Real>(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    const TriV max_e = max3(vabs(u), vabs(v), vabs(w));
    const TriV delta_t = Real(3) *
                         (gamma<Real>(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) *
                         vabs(inv_det);
    ok &= lane_mask(t > delta_t);
    t_out = t;
    inv_det_out = inv_det;
    v_out = v;
    w_out = w;
    return ok;
}

}  // namespace detail

/// Closest hit among tris[0 .. count) (1 <= count <= 4, consecutive in memory) in
/// (r.t_min, r.t_max): the lane index, or -1 on a miss (hit untouched). Identical to testing
/// the triangles one after another with Triangle::intersect(r, rs, hit), lowering t_max after
/// each hit: the smallest t wins, the earliest triangle among equal t.
inline int intersect_packet(const Triangle* tris, int count, const Ray& r,
                            const Triangle::RayShear& rs, PrimHit& hit) {
    if (!rs.valid) return -1;
    detail::TriV t, inv_det, v, w;
    const unsigned ok = detail::triangle_packet_test(tris, count, r, rs, t, inv_det, v, w);
    if (ok == 0) return -1;
    int best = std::countr_zero(ok);
    for (unsigned m = ok & (ok - 1); m != 0; m &= m - 1) {
        const int l = std::countr_zero(m);
        if (t[l] < t[best]) best = l;
    }
    hit.t = t[best];
    hit.b0 = v[best] * inv_det[best];
    hit.b1 = w[best] * inv_det[best];
    return best;
}

/// Whether any of tris[0 .. count) is hit in (r.t_min, r.t_max).
inline bool occluded_packet(const Triangle* tris, int count, const Ray& r,
                            const Triangle::RayShear& rs) {
    if (!rs.valid) return false;
    detail::TriV t, inv_det, v, w;
    return detail::triangle_packet_test(tris, count, r, rs, t, inv_det, v, w) != 0;
}

}  // namespace ararat
