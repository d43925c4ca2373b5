#pragma once
/// \file
/// Packets: up to four triangles or four discs stored lane by lane (structure of arrays) and
/// tested against one ray at once, one SIMD lane each (the leaves of homogeneous prototypes in
/// SceneGeometry). Each lane does exactly the arithmetic of the scalar test it stands for
/// (Triangle::intersect with its per-ray shear, Disc::intersect in double): the same operations
/// in the same order, so every decision, t and barycentric is bit-identical to the scalar
/// test's (the project builds with -ffp-contract=off), including the exact double-precision
/// edge functions of Woop et al. (2013), which are redone per lane in scalar code for the rare
/// lanes that need them. The closest hit of a packet is the one a scalar loop over the lanes
/// that lowers t_max after each hit would report: the smallest t, the earliest lane among equal t.
#include <algorithm>
#include <bit>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <limits>
#include <type_traits>

#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/simd.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/triangle.hpp"

namespace ararat {

/// Lanes per packet (one SSE register of floats).
inline constexpr int kPacket = 4;

namespace detail {
using PacketV = Simd<Real, kPacket>;
using PacketI = Simd<std::conditional_t<sizeof(Real) == 4, std::int32_t, std::int64_t>, kPacket>;
using PacketD = Simd<double, kPacket>;

inline PacketV load_lanes(const Real* p) {
    PacketV v;
    std::memcpy(&v, p, sizeof v);
    return v;
}
/// Lane-wise max(a, max(b, c)) written as std::max is (a < b ? b : a), as max_component does.
inline PacketV max3(PacketV a, PacketV b, PacketV c) {
    const PacketV bc = b < c ? c : b;
    return a < bc ? bc : a;
}
/// |x| by clearing the sign bit (as std::abs: abs(-0) = +0).
inline PacketV vabs(PacketV x) {
    PacketI bits;
    std::memcpy(&bits, &x, sizeof x);
    using Int = std::remove_cvref_t<decltype(bits[0])>;
    bits &= PacketI{} + std::numeric_limits<Int>::max();  // every bit but the sign
    std::memcpy(&x, &bits, sizeof x);
    return x;
}
/// Lane of the smallest t among the set bits of ok (the earliest among equal t).
inline int closest_lane(unsigned ok, const Real* t) {
    int best = std::countr_zero(ok);
    for (unsigned m = ok & (ok - 1); m != 0; m &= m - 1) {
        const int l = std::countr_zero(m);
        if (t[l] < t[best]) best = l;
    }
    return best;
}
}  // namespace detail

/// Up to kPacket triangles, lane by lane: p[vertex][axis][lane]; item[lane] is the caller's
/// number for the triangle (e.g. its index in the prototype). Unused lanes repeat the last
/// triangle and are never reported.
struct alignas(16) TriangleBlock {
    Real p[3][3][kPacket];
    std::uint32_t item[kPacket];

    /// Block of tris[0 .. count) (1 <= count <= kPacket), numbered first_item, first_item + 1, ...
    static TriangleBlock make(const Triangle* tris, std::uint32_t first_item, int count) {
        TriangleBlock b;
        for (int l = 0; l < kPacket; ++l) {
            const int s = std::min(l, count - 1);
            for (int a = 0; a < 3; ++a) {
                b.p[0][a][l] = tris[s].v0[a];
                b.p[1][a][l] = tris[s].v1[a];
                b.p[2][a][l] = tris[s].v2[a];
            }
            b.item[l] = first_item + std::uint32_t(s);
        }
        return b;
    }
};

/// Per-ray constants of the triangle packet test: the scalar test's (Triangle::RayShear) and
/// their lane broadcasts, computed once per ray and prototype level.
struct TrianglePacketRay {
    Triangle::RayShear rs;
    detail::PacketV ox, oy, oz, sx, sy, sz, t_min;
    Real org[3], dir[3];  ///< the ray (for the double-precision second chance of step 5)

    explicit TrianglePacketRay(const Ray& r) : rs(r), org{r.org.x, r.org.y, r.org.z}, dir{r.dir.x, r.dir.y, r.dir.z} {
        const Real o[3] = {r.org.x, r.org.y, r.org.z};  // indexed loads, not operator[]'s branches
        ox = detail::PacketV{} + o[rs.kx];
        oy = detail::PacketV{} + o[rs.ky];
        oz = detail::PacketV{} + o[rs.kz];
        sx = detail::PacketV{} + rs.sx;
        sy = detail::PacketV{} + rs.sy;
        sz = detail::PacketV{} + rs.sz;
        t_min = detail::PacketV{} + r.t_min;
    }
};

namespace detail {

/// Mask of the lanes of b (the first count) hit in (pr's t_min, t_max), with per lane t, 1/det
/// and the scaled barycentrics v, w (Triangle::intersect, step for step).
[[gnu::always_inline]] inline unsigned triangle_block_test(const TriangleBlock& b, int count, Real t_max,
                                                           const TrianglePacketRay& pr, PacketV& t_out,
                                                           PacketV& inv_det_out, PacketV& v_out,
                                                           PacketV& w_out) {
    using V = PacketV;
    const int kx = pr.rs.kx, ky = pr.rs.ky, kz = pr.rs.kz;
    // 1-2. a = v0 - org etc. on the permuted axes (a row per axis: the permutation is free),
    //      then the shear.
    const V a_x = load_lanes(b.p[0][kx]) - pr.ox, a_y = load_lanes(b.p[0][ky]) - pr.oy,
            a_z = load_lanes(b.p[0][kz]) - pr.oz;
    const V b_x = load_lanes(b.p[1][kx]) - pr.ox, b_y = load_lanes(b.p[1][ky]) - pr.oy,
            b_z = load_lanes(b.p[1][kz]) - pr.oz;
    const V c_x = load_lanes(b.p[2][kx]) - pr.ox, c_y = load_lanes(b.p[2][ky]) - pr.oy,
            c_z = load_lanes(b.p[2][kz]) - pr.oz;
    const V ax = a_x - pr.sx * a_z, ay = a_y - pr.sy * a_z;
    const V bx = b_x - pr.sx * b_z, by = b_y - pr.sy * b_z;
    const V cx = c_x - pr.sx * c_z, cy = c_y - pr.sy * c_z;
    // 3. Scaled barycentrics; exact signs where one is zero (on an edge or vertex).
    V u = cx * by - cy * bx;
    V v = ax * cy - ay * cx;
    V w = bx * ay - by * ax;
    const unsigned live = (1u << count) - 1u;
    const V zero{};
    unsigned exact = lane_mask((u == zero) | (v == zero) | (w == zero)) & live;
    if (exact != 0) [[unlikely]] {
        do {
            const int l = std::countr_zero(exact);
            exact &= exact - 1;
            u[l] = det2_exact(cx[l], by[l], cy[l], bx[l]);
            v[l] = det2_exact(ax[l], cy[l], ay[l], cx[l]);
            w[l] = det2_exact(bx[l], ay[l], by[l], ax[l]);
        } while (exact != 0);
    }
    const auto mixed = ((u < zero) | (v < zero) | (w < zero)) & ((u > zero) | (v > zero) | (w > zero));
    const V det = u + v + w;
    unsigned ok = live & ~lane_mask(mixed | (det == zero));
    if (ok == 0) return 0;
    // 4. Distance.
    const V az = pr.sz * a_z, bz = pr.sz * b_z, cz = pr.sz * c_z;
    const V t_scaled = u * az + v * bz + w * cz;
    const V inv_det = Real(1) / det;
    const V t = t_scaled * inv_det;
    ok &= lane_mask((t > pr.t_min) & (t < t_max));
    if (ok == 0) return 0;
    // 5. pbrt-v4 §6.8.7 conservative t > 0.
    const V max_zt = max3(vabs(az), vabs(bz), vabs(cz));
    const V max_xt = max3(vabs(ax), vabs(bx), vabs(cx));
    const V max_yt = max3(vabs(ay), vabs(by), vabs(cy));
    const V delta_z = gamma<Real>(3) * max_zt;
    const V delta_x = gamma<Real>(5) * (max_xt + max_zt);
    const V delta_y = gamma<Real>(5) * (max_yt + max_zt);
    const V delta_e = Real(2) * (gamma<Real>(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    const V max_e = max3(vabs(u), vabs(v), vabs(w));
    const V delta_t =
        Real(3) * (gamma<Real>(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) * vabs(inv_det);
    V t_hit = t;
    if (unsigned unsure = ok & ~lane_mask(t > delta_t); unsure != 0) [[unlikely]] {
        // Triangle::intersect's second chance in double, lane by lane (rare)
        ok &= ~unsure;
        const Real o[3] = {pr.org[0], pr.org[1], pr.org[2]}, d[3] = {pr.dir[0], pr.dir[1], pr.dir[2]};
        do {
            const int l = std::countr_zero(unsure);
            unsure &= unsure - 1;
            Real q[3][3];
            for (int k = 0; k < 3; ++k)
                for (int a = 0; a < 3; ++a) q[k][a] = b.p[k][a][l];
            const Real tr = refine_t(q, o, d, kx, ky, kz, pr.t_min[l], t_max);
            if (tr > Real(0)) {
                t_hit[l] = tr;
                ok |= 1u << l;
            }
        } while (unsure != 0);
    }
    t_out = t_hit;
    inv_det_out = inv_det;
    v_out = v;
    w_out = w;
    return ok;
}

}  // namespace detail

/// Closest hit among the first count (1..kPacket) lanes of b in (r.t_min, r.t_max), pr built
/// from r: the lane, or -1 on a miss (hit untouched). Same result as Triangle::intersect over
/// the lanes in order, lowering t_max after each hit.
[[gnu::always_inline]] inline int intersect_block(const TriangleBlock& b, int count, const Ray& r,
                                                  const TrianglePacketRay& pr, PrimHit& hit) {
    if (!pr.rs.valid) return -1;
    detail::PacketV t, inv_det, v, w;
    const unsigned ok = detail::triangle_block_test(b, count, r.t_max, pr, t, inv_det, v, w);
    if (ok == 0) return -1;
    Real tl[kPacket];
    std::memcpy(tl, &t, sizeof tl);
    const int l = detail::closest_lane(ok, tl);
    hit.t = t[l];
    hit.b0 = v[l] * inv_det[l];
    hit.b1 = w[l] * inv_det[l];
    return l;
}
/// Whether any of the first count lanes of b is hit in (r.t_min, r.t_max).
[[gnu::always_inline]] inline bool occluded_block(const TriangleBlock& b, int count, const Ray& r,
                                                  const TrianglePacketRay& pr) {
    if (!pr.rs.valid) return false;
    detail::PacketV t, inv_det, v, w;
    return detail::triangle_block_test(b, count, r.t_max, pr, t, inv_det, v, w) != 0;
}

/// Up to kPacket discs, lane by lane: centre c[axis][lane], unit normal n[axis][lane],
/// radius r[lane]; item as for TriangleBlock.
struct alignas(16) DiscBlock {
    Real c[3][kPacket];
    Real n[3][kPacket];
    Real r[kPacket];
    std::uint32_t item[kPacket];

    /// Block of discs[0 .. count), numbered as for TriangleBlock::make.
    static DiscBlock make(const Disc* discs, std::uint32_t first_item, int count) {
        DiscBlock b;
        for (int l = 0; l < kPacket; ++l) {
            const int s = std::min(l, count - 1);
            for (int a = 0; a < 3; ++a) {
                b.c[a][l] = discs[s].centre[a];
                b.n[a][l] = discs[s].normal[a];
            }
            b.r[l] = discs[s].radius;
            b.item[l] = first_item + std::uint32_t(s);
        }
        return b;
    }
};

/// Per-ray constants of the disc packet test: origin and direction widened to double lanes.
struct DiscPacketRay {
    detail::PacketD ox, oy, oz, dx, dy, dz;
    explicit DiscPacketRay(const Ray& r) {
        ox = detail::PacketD{} + double(r.org.x);
        oy = detail::PacketD{} + double(r.org.y);
        oz = detail::PacketD{} + double(r.org.z);
        dx = detail::PacketD{} + double(r.dir.x);
        dy = detail::PacketD{} + double(r.dir.y);
        dz = detail::PacketD{} + double(r.dir.z);
    }
};

namespace detail {
inline PacketD widen(const Real* p) { return __builtin_convertvector(load_lanes(p), PacketD); }

/// Mask of the lanes of b hit in (r.t_min, r.t_max) and, per lane, t_d (double), as
/// Disc::intersect computes them.
[[gnu::always_inline]] inline unsigned disc_block_test(const DiscBlock& b, int count, const Ray& r,
                                                       const DiscPacketRay& dr, PacketD& t_out) {
    using D = PacketD;
    const D nx = widen(b.n[0]), ny = widen(b.n[1]), nz = widen(b.n[2]);
    const D fx = dr.ox - widen(b.c[0]), fy = dr.oy - widen(b.c[1]), fz = dr.oz - widen(b.c[2]);
    const D dn = dr.dx * nx + dr.dy * ny + dr.dz * nz;
    const D t = -(fx * nx + fy * ny + fz * nz) / dn;
    const D qx = fx + dr.dx * t, qy = fy + dr.dy * t, qz = fz + dr.dz * t;
    const D rad = widen(b.r);
    const auto inside = (qx * qx + qy * qy + qz * qz) <= rad * rad;  // false for NaN
    // accept_t: the float t strictly inside (t_min, t_max)
    const PacketV tr = __builtin_convertvector(t, PacketV);
    const auto in_range = (tr > r.t_min) & (tr < r.t_max);
    unsigned ok = lane_mask(inside) & ~lane_mask(dn == D{}) & lane_mask(in_range) & ((1u << count) - 1u);
    t_out = t;
    return ok;
}
}  // namespace detail

/// Closest hit among the first count lanes of b (as Disc::intersect over the lanes in order):
/// the lane, or -1 on a miss (hit untouched).
[[gnu::always_inline]] inline int intersect_block(const DiscBlock& b, int count, const Ray& r,
                                                  const DiscPacketRay& dr, PrimHit& hit) {
    detail::PacketD t;
    const unsigned ok = detail::disc_block_test(b, count, r, dr, t);
    if (ok == 0) return -1;
    Real tl[kPacket];
    for (int l = 0; l < kPacket; ++l) tl[l] = Real(t[l]);
    const int l = detail::closest_lane(ok, tl);
    hit.t = tl[l];
    hit.b0 = Real(t[l] - double(tl[l]));
    hit.b1 = 0;
    return l;
}
[[gnu::always_inline]] inline bool occluded_block(const DiscBlock& b, int count, const Ray& r,
                                                  const DiscPacketRay& dr) {
    detail::PacketD t;
    return detail::disc_block_test(b, count, r, dr, t) != 0;
}

}  // namespace ararat
