#pragma once
/// \file
/// Triangle with the watertight ray test of Woop, Benthin & Wald 2013 ("Watertight ray/triangle
/// intersection", JCGT 2(1):65-82), including their double-precision fallback for edge
/// functions that evaluate to zero, and the conservative t > 0 check of pbrt-v4 §6.8.7.
#include <cmath>
#include <cstdint>
#include <utility>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"

namespace ararat {

namespace detail {
/// a*d - b*c with a correctly-signed result: in double for float inputs (Woop et al. 2013 §4:
/// the products of floats are exact in double), Kahan's FMA algorithm for double inputs.
inline float det2_exact(float a, float d, float b, float c) {
    return float(double(a) * double(d) - double(b) * double(c));
}
inline double det2_exact(double a, double d, double b, double c) {
    const double w = b * c;
    const double e = std::fma(-b, c, w);  // exact rounding error of w
    const double f = std::fma(a, d, -w);
    return f + e;
}
}  // namespace detail

namespace detail {

/// Step 5 of the triangle test again, in double, for a hit whose float t is within its float
/// error bound (grazing rays, origins far from the triangle): the same sheared coordinates and
/// plane distance evaluated in double from the float vertices, origin and direction (p: the
/// three vertices; kx, ky, kz the test's permutation), accepted when t exceeds its double error
/// bound (pbrt-v4 §6.8.7 with gamma<double>). The inside decision stays the float test's, so
/// watertightness is unchanged; only the sign of t is re-decided. Returns t rounded to Real,
/// inside (t_min, t_max), or 0 for a rejection. Out of line: it runs about once in 10^5 tests.
[[gnu::noinline]] inline Real refine_t(const Real (&p)[3][3], const Real (&o)[3], const Real (&d)[3], int kx, int ky,
                                       int kz, Real t_min, Real t_max) {
    const double dz = double(d[kz]);
    if (!(dz != 0)) return 0;
    const double sx = double(d[kx]) / dz, sy = double(d[ky]) / dz, sz = 1.0 / dz;
    double x[3], y[3], z[3];
    for (int k = 0; k < 3; ++k) {
        const double ax = double(p[k][kx]) - double(o[kx]), ay = double(p[k][ky]) - double(o[ky]),
                     az = double(p[k][kz]) - double(o[kz]);
        x[k] = ax - sx * az;
        y[k] = ay - sy * az;
        z[k] = sz * az;
    }
    const double u = x[2] * y[1] - y[2] * x[1], v = x[0] * y[2] - y[0] * x[2], w = x[1] * y[0] - y[1] * x[0];
    const double det = u + v + w;
    if (!(det != 0)) return 0;
    const double t = (u * z[0] + v * z[1] + w * z[2]) / det;
    const double max_zt = std::max({std::abs(z[0]), std::abs(z[1]), std::abs(z[2])});
    const double max_xt = std::max({std::abs(x[0]), std::abs(x[1]), std::abs(x[2])});
    const double max_yt = std::max({std::abs(y[0]), std::abs(y[1]), std::abs(y[2])});
    const double delta_z = gamma<double>(3) * max_zt;
    const double delta_x = gamma<double>(5) * (max_xt + max_zt);
    const double delta_y = gamma<double>(5) * (max_yt + max_zt);
    const double delta_e = 2 * (gamma<double>(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
    const double max_e = std::max({std::abs(u), std::abs(v), std::abs(w)});
    const double delta_t = 3 * (gamma<double>(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) / std::abs(det);
    if (!(t > delta_t)) return 0;
    const Real tr = Real(t);
    return tr > t_min && tr < t_max && tr > Real(0) ? tr : Real(0);
}

}  // namespace detail

/// A triangle (v0, v1, v2). ng = normalize((v1 - v0) x (v2 - v0)) (right-hand winding); the test
/// is two-sided (no culling). Storage: 3 vertices + material (40 bytes in float).
/// PrimHit: t, b0 = barycentric weight of v1, b1 = barycentric weight of v2 (weight of v0 is
/// 1 - b0 - b1). uv = (b0, b1) of PrimHit, i.e. (weight of v1, weight of v2).
/// Watertight: along a shared edge (or through a shared vertex) of a mesh whose neighbouring
/// triangles use bit-identical vertex coordinates, a ray hits at least one of the triangles.
struct Triangle {
    Vec3r v0, v1, v2;
    std::uint32_t material = 0;

    /// nullptr if valid, else "non-finite coordinate" or "zero-area triangle" (collinear
    /// vertices, checked in double on the Real coordinates that will be traced).
    static const char* invalid(const Vec3r& v0, const Vec3r& v1, const Vec3r& v2) {
        if (!detail::finite(v0) || !detail::finite(v1) || !detail::finite(v2))
            return "non-finite coordinate";
        const Vec3d e1 = Vec3d(v1) - Vec3d(v0), e2 = Vec3d(v2) - Vec3d(v0);
        if (length_squared(cross(e1, e2)) == 0) return "zero-area triangle";
        return nullptr;
    }

    /// The vertices' box (exact: no arithmetic).
    Bbox3<Real> bounds() const {
        Bbox3<Real> b = Bbox3<Real>::from_point(v0);
        return b.extend(v1).extend(v2);
    }

    /// Per-ray constants of the watertight test (Woop et al. 2013 §3: axis permutation and
    /// shear), computed once per ray and shared by every triangle the ray is tested against.
    /// valid == false for a zero or NaN direction (every triangle then misses).
    struct RayShear {
        int kx = 0, ky = 1, kz = 2;
        Real sx = 0, sy = 0, sz = 0;
        bool valid = false;
        explicit RayShear(const Ray& r) {
            // Permute so that the largest direction component is z (max_dimension's choice,
            // ties included); swap x and y when dir.z < 0 to keep the winding. Written without
            // branches: for incoherent rays each of these choices is a coin toss, and GCC
            // makes the nested ?: of max_dimension and Vec3's operator[] branches (their
            // mispredictions are counted in tests/bench/README.md).
            const Real d[3] = {r.dir.x, r.dir.y, r.dir.z};
            const Real ax = std::abs(d[0]), ay = std::abs(d[1]), az = std::abs(d[2]);
            const int x_gt_y = ax > ay, x_gt_z = ax > az, y_gt_z = ay > az;
            kz = 2 - 2 * (x_gt_y & x_gt_z) - ((x_gt_y ^ 1) & y_gt_z);
            const Real dz = d[kz];
            if (!(std::abs(dz) > 0)) return;  // zero or NaN direction
            // (kz + 1, kz + 2) mod 3, swapped when dz < 0: one 2-bit field of a constant each.
            const int neg = std::signbit(dz);
            constexpr unsigned kNext = 0b00'10'01;  // 2 bits per k: (k + 1) mod 3
            const int nx = int((kNext >> (2 * kz)) & 3u), ny = int((kNext >> (2 * nx)) & 3u);
            const int swap = (nx ^ ny) & -neg;  // (GCC makes `neg ? ny : nx` a branch)
            kx = nx ^ swap;
            ky = ny ^ swap;
            // Shear constants: the ray becomes the +z axis through the origin.
            sx = d[kx] / dz;
            sy = d[ky] / dz;
            sz = Real(1) / dz;
            valid = true;
        }
    };

    bool intersect(const Ray& r, PrimHit& hit) const { return intersect(r, RayShear(r), hit); }

    /// The same test with the per-ray constants of r precomputed (bit-identical results).
    bool intersect(const Ray& r, const RayShear& rs, PrimHit& hit) const {
        // 1-2. Permutation and shear: see RayShear.
        if (!rs.valid) return false;
        const int kx = rs.kx, ky = rs.ky, kz = rs.kz;
        const Real sx = rs.sx, sy = rs.sy, sz = rs.sz;
        const Vec3r a = v0 - r.org, b = v1 - r.org, c = v2 - r.org;
        const Real ax = a[kx] - sx * a[kz], ay = a[ky] - sy * a[kz];
        const Real bx = b[kx] - sx * b[kz], by = b[ky] - sy * b[kz];
        const Real cx = c[kx] - sx * c[kz], cy = c[ky] - sy * c[kz];
        // 3. Scaled barycentrics (2-D edge functions). Shared edges give exactly negated values.
        Real u = cx * by - cy * bx;
        Real v = ax * cy - ay * cx;
        Real w = bx * ay - by * ax;
        if (u == 0 || v == 0 || w == 0) {  // on an edge or vertex: decide the sign exactly
            u = detail::det2_exact(cx, by, cy, bx);
            v = detail::det2_exact(ax, cy, ay, cx);
            w = detail::det2_exact(bx, ay, by, ax);
        }
        if ((u < 0 || v < 0 || w < 0) && (u > 0 || v > 0 || w > 0)) return false;
        const Real det = u + v + w;
        if (det == 0) return false;  // ray parallel to (or inside) the plane
        // 4. Hit distance (scaled by det).
        const Real az = sz * a[kz], bz = sz * b[kz], cz = sz * c[kz];
        const Real t_scaled = u * az + v * bz + w * cz;
        const Real inv_det = Real(1) / det;
        const Real t = t_scaled * inv_det;
        if (!(t > r.t_min && t < r.t_max)) return false;
        // 5. pbrt-v4 §6.8.7: reject t whose sign rounding could have flipped (hits at t ~ 0
        //    behind an offset origin).
        const Real max_zt = max_component(Vec3r{std::abs(az), std::abs(bz), std::abs(cz)});
        const Real max_xt = max_component(Vec3r{std::abs(ax), std::abs(bx), std::abs(cx)});
        const Real max_yt = max_component(Vec3r{std::abs(ay), std::abs(by), std::abs(cy)});
        const Real delta_z = gamma<Real>(3) * max_zt;
        const Real delta_x = gamma<Real>(5) * (max_xt + max_zt);
        const Real delta_y = gamma<Real>(5) * (max_yt + max_zt);
        const Real delta_e =
            Real(2) * (gamma<Real>(2) * max_xt * max_yt + delta_y * max_xt + delta_x * max_yt);
        const Real max_e = max_component(Vec3r{std::abs(u), std::abs(v), std::abs(w)});
        const Real delta_t = Real(3) *
                             (gamma<Real>(3) * max_e * max_zt + delta_e * max_zt + delta_z * max_e) *
                             std::abs(inv_det);
        Real t_hit = t;
        if (!(t > delta_t)) [[unlikely]] {
            // the bound is loose for grazing rays and far origins: decide again in double
            const Real o[3] = {r.org.x, r.org.y, r.org.z}, d[3] = {r.dir.x, r.dir.y, r.dir.z};
            const Real p[3][3] = {{v0.x, v0.y, v0.z}, {v1.x, v1.y, v1.z}, {v2.x, v2.y, v2.z}};
            t_hit = detail::refine_t(p, o, d, kx, ky, kz, r.t_min, r.t_max);
            if (!(t_hit > Real(0))) return false;
        }
        hit.t = t_hit;
        hit.b0 = v * inv_det;
        hit.b1 = w * inv_det;
        return true;
    }

    bool occluded(const Ray& r) const {
        PrimHit h;
        return intersect(r, h);
    }
    bool occluded(const Ray& r, const RayShear& rs) const {
        PrimHit h;
        return intersect(r, rs, h);
    }

    /// |(v1 - v0) x (v2 - v0)| / 2 in double.
    double area() const {
        return 0.5 * length(cross(Vec3d(v1) - Vec3d(v0), Vec3d(v2) - Vec3d(v0)));
    }

    /// Phase two. The point is v0 + b0 (v1 - v0) + b1 (v2 - v0) evaluated in double, which lies
    /// on the triangle's plane up to a few double ulps whatever the barycentrics' own error; its
    /// error bound is that plus the rounding to Real.
    /// vertex_normals: nullptr, or 3 per-vertex shading normals (any length) interpolated with
    /// the barycentrics; ns is then flipped into ng's hemisphere (two-sided surfaces) and falls
    /// back to ng if the interpolation vanishes. vertex_uv: nullptr (uv = the barycentrics of
    /// v1 and v2), or 3 per-vertex (u,v) (`!local`) interpolated likewise.
    SurfaceRecord surface(const Ray& /*r*/, const PrimHit& hit, const Vec3r* vertex_normals = nullptr,
                          const Vec2r* vertex_uv = nullptr) const {
        const double w1 = hit.b0, w2 = hit.b1, w0 = 1.0 - w1 - w2;
        const Vec3d p0(v0), e1 = Vec3d(v1) - p0, e2 = Vec3d(v2) - p0;
        SurfaceRecord s;
        detail::round_point(p0 + e1 * w1 + e2 * w2, abs(p0) + abs(e1) + abs(e2), 6, s.p, s.p_error);
        const Vec3d n = cross(e1, e2);
        s.ng = detail::unit_real(n);
        s.ns = s.ng;
        if (vertex_normals) {
            const Vec3d ni = Vec3d(vertex_normals[0]) * w0 + Vec3d(vertex_normals[1]) * w1 +
                             Vec3d(vertex_normals[2]) * w2;
            const double len2 = length_squared(ni);
            if (len2 > 0 && std::isfinite(len2))
                s.ns = detail::unit_real(dot(ni, n) < 0 ? -ni : ni);
        }
        if (vertex_uv) {
            const double u = double(vertex_uv[0].x) * w0 + double(vertex_uv[1].x) * w1 + double(vertex_uv[2].x) * w2;
            const double v = double(vertex_uv[0].y) * w0 + double(vertex_uv[1].y) * w1 + double(vertex_uv[2].y) * w2;
            s.uv = {Real(u), Real(v)};
            // dp/du, dp/dv from e1 = dp/du du1 + dp/dv dv1, e2 = dp/du du2 + dp/dv dv2 (pbrt-v4 §6.5)
            const double du1 = double(vertex_uv[1].x) - double(vertex_uv[0].x),
                         dv1 = double(vertex_uv[1].y) - double(vertex_uv[0].y),
                         du2 = double(vertex_uv[2].x) - double(vertex_uv[0].x),
                         dv2 = double(vertex_uv[2].y) - double(vertex_uv[0].y);
            const double det = du1 * dv2 - dv1 * du2;
            if (det != 0 && std::isfinite(det)) {
                s.dpdu = Vec3r((e1 * dv2 - e2 * dv1) * (1.0 / det));
                s.dpdv = Vec3r((e2 * du1 - e1 * du2) * (1.0 / det));
            }
        } else {
            s.uv = {detail::unit_interval(w1), detail::unit_interval(w2)};
            s.dpdu = Vec3r(e1);
            s.dpdv = Vec3r(e2);
        }
        s.material = material;
        return s;
    }
};

}  // namespace ararat
