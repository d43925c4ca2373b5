#pragma once
/// \file
/// A raster height field (a DEM) as one primitive: nx x ny height samples, each cell between
/// four neighbouring samples split into two triangles, intersected by a walk over a min-max
/// hierarchy of the heights (a "maximum mipmap": Tevs, Ihrke & Seidel 2008, "Maximum mipmaps
/// for fast, accurate, and scalable dynamic height field rendering"; the CPU height field of
/// Mitsuba 0.6 works the same way), with the watertight triangle test of triangle.hpp.
///
/// **Grid.** The constructor takes the raster as GDAL describes a north-up image: the corner
/// (x0, y0) is the *outer* corner of the first pixel (geotransform GT[0], GT[3]), dx = GT[1] and
/// dy = GT[5] are signed (dy < 0 for a north-up raster whose first row is the northern one),
/// rotation terms (GT[2], GT[4]) must be zero. Sample (i, j) (column i, row j, heights[j nx + i],
/// rows first row first) is the pixel *centre*
///     x_i = x0 + (i + 0.5) dx,   y_j = y0 + (j + 0.5) dy,   z_ij = z_offset + vertical_scale h_ij,
/// x and y evaluated in double and rounded to Real, z in double and rounded to float (the stored
/// height). vertex(i, j) returns exactly that point and is the only place vertex coordinates
/// come from (intersection, surface records, bounds, areas), so neighbouring cells share
/// bit-identical vertices. The triangulated surface spans the sample centres: it is half a
/// pixel smaller than the raster's extent on every side.
///
/// **Re-centring.** The coordinates given are relative to an origin the caller chooses, and
/// the caller subtracts that origin in double before calling (a UTM easting of 5e5 m or a
/// northing of 4.6e6 m has a float ulp of 0.03-0.5 m): pass x0 - ox, y0 - oy, and add the
/// origin back (in double) to the hit points. invalid() refuses spacings that the rounding to
/// Real would collapse. Two height fields (tiles) that share an edge are watertight along it
/// only if their edge samples round to the same Real coordinates (the same grid, re-centred on
/// the same origin); nothing here checks that.
///
/// **Cells and the diagonal.** Cell (i, j), 0 <= i < nx - 1, 0 <= j < ny - 1, has the corners
/// a = vertex(i, j), b = vertex(i+1, j), c = vertex(i+1, j+1), d = vertex(i, j+1). Its diagonal is
/// always a-c, from sample (i, j) to sample (i+1, j+1) (for a north-up raster: north-west to
/// south-east), and its triangles are k = 0: (a, b, c) and k = 1: (a, c, d) (triangle(i, j, k)).
/// A cell with a NaN (nodata) corner is a hole: both triangles are missing. Samples are never
/// interpolated across holes.
///
/// **Hits.** PrimHit: t; b0 = the cell's column i; b1 = its row j + 0.5 k (integers and halves,
/// exact in float for nx, ny <= 2^23; cell_of() decodes them). The barycentrics are not kept:
/// surface() knows the cell and triangle exactly and recomputes where in it the hit lies from
/// org + t dir, clamped into the triangle. (Finding the cell again from the hit point instead
/// would be ambiguous: a hit on a shared edge or vertex, or org + t dir of a grazing ray a
/// rounding away from its triangle, can land in a neighbouring triangle with another normal.)
/// surface() must be given the ray intersect() was given. The test is two-sided. As for the
/// other primitives, intersect() writes hit only when it finds one with t in (t_min, t_max) (the
/// caller passes t_max = its closest hit so far), and occluded() is true iff intersect() would be.
///
/// **Surface record.** ng: the hit triangle's unit normal, on its +z side (z up). ns: ng by
/// default: the DEM is its triangles, so energy closure and reciprocity hold exactly and a
/// mesh of the same triangles renders the same (a white rough DEM in a periodic scene under a
/// uniform sky gives HDRF 1; with interpolated shading normals it loses ~0.2 %, and a
/// white-noise DEM under a grazing sun gives another BRF than its triangles). With
/// set_smooth_normals(true), ns is the per-sample normals (central differences of the
/// heights, one-sided at the DEM's edges and next to nodata) interpolated over the triangle,
/// flipped into ng's hemisphere: a rendering aid, not physics. uv: the position
/// over the raster's extent, u = (x - x0) / (nx dx) along the columns (x), v = (y - y0) /
/// (ny dy) along the rows (the first row at v near 0): sample (i, j) is at
/// ((i + 0.5) / nx, (j + 0.5) / ny), the centre of texel (row j, column i) of a co-registered
/// nx x ny material map (docs/scene-format.md, matmap texels). dpdu, dpdv: the derivatives of
/// the hit triangle's point along u and v. p and p_error as for a triangle (triangle.hpp).
///
/// **Hierarchy.** A max mipmap: for each level k = 1 .. L (L: the first whose one block
/// covers the grid), the [min, max] of the heights of the non-hole cells of every block of
/// 2^k x 2^k cells, in floats ([+inf, -inf] for a block of holes only). The four blocks that
/// share a parent are stored together (32 bytes), so a block's children are one load; a cell's
/// own range comes from its four heights, not from storage.
///
/// **Memory.** 4 bytes per sample (the heights), nx + ny coordinates, and the hierarchy: 2 bytes
/// per cell at level 1, 1/2 at level 2, ..., 8/3 in all. About 6.7 bytes per cell
/// (memory_bytes()).
///
/// **Traversal.** From the smallest block that holds the cells under the ray's segment within
/// the DEM's height range (one cell wider on every side; the root for a horizontal ray): a
/// steep ray starts a few levels above its cell. A block is entered only if the ray's segment over its xy
/// footprint (a 2-D slab test) has a z range that overlaps the block's [min, max]; its children
/// that pass are visited in ray order (the nearest at once, the others from a stack), and a
/// block whose entry lies beyond the closest hit so far is skipped. A ray from above over a
/// rough surface enters one block per level and the cells near its hit: O(log N + cells near
/// the hit), whatever the grid's size. The footprints, height ranges and entry distances are
/// padded by 32 ulps of the ray's largest coordinate relative to the DEM's box (the watertight
/// test accepts hits within a few ulps of those coordinates of the exact triangle), so the
/// pruning never drops a triangle the test would accept: the result is that of testing every
/// triangle, bit for bit (tests/unit/test_heightfield.cpp).
#include <algorithm>
#include <array>
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <span>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/simd.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/precision.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/triangle.hpp"

namespace ararat {

class HeightField {
public:
    /// Largest number of samples along a side (cell indices and halves stay exact in float).
    static constexpr std::size_t kMaxSide = std::size_t(1) << 23;

    /// Which cell and triangle a PrimHit of this height field names.
    struct CellHit {
        std::size_t i = 0, j = 0;  ///< column and row of the cell
        int k = 0;                 ///< 0: (a, b, c), 1: (a, c, d)
    };

    /// Work done by one query (the counting overloads of intersect and occluded add to it).
    struct TraversalCounts {
        std::uint64_t rays = 0;       ///< queries
        std::uint64_t nodes = 0;      ///< slab tests of blocks and cells (the root's included)
        std::uint64_t entered = 0;    ///< blocks that passed theirs and whose children were tested
        std::uint64_t cells = 0;      ///< cells whose triangles were tested
        std::uint64_t triangles = 0;  ///< triangle tests
    };

    /// nullptr if the grid is valid, else why not: fewer than 2 samples along a side, more than
    /// kMaxSide, heights.size() != nx ny, a non-finite corner, spacing, scale or offset, a zero
    /// spacing or scale, an infinite height or one whose scaled value overflows float, only
    /// nodata (NaN) or no cell without nodata, or a spacing that rounding to Real collapses.
    static const char* invalid(Vec2d corner, double dx, double dy, std::size_t nx, std::size_t ny,
                               std::span<const float> heights, double vertical_scale = 1.0,
                               double z_offset = 0.0) {
        if (nx < 2 || ny < 2) return "a height field needs at least 2 x 2 samples";
        if (nx > kMaxSide || ny > kMaxSide) return "more than 2^23 samples along a side";
        if (heights.size() / nx != ny || heights.size() % nx != 0)
            return "the number of heights is not nx * ny";
        if (!std::isfinite(corner.x) || !std::isfinite(corner.y)) return "non-finite corner";
        if (!std::isfinite(dx) || !std::isfinite(dy)) return "non-finite spacing";
        if (dx == 0 || dy == 0) return "zero spacing";
        if (!std::isfinite(vertical_scale) || !std::isfinite(z_offset))
            return "non-finite vertical scale or offset";
        if (vertical_scale == 0) return "zero vertical scale";
        bool any = false;
        for (const float h : heights) {
            if (std::isnan(h)) continue;
            if (!std::isfinite(h)) return "infinite height";
            if (!(std::abs(z_offset + vertical_scale * double(h)) <= double(std::numeric_limits<float>::max())))
                return "scaled height out of float range";
            any = true;
        }
        if (!any) return "every height is nodata (NaN)";
        bool cell = false;
        for (std::size_t j = 0; j + 1 < ny && !cell; ++j)
            for (std::size_t i = 0; i + 1 < nx && !cell; ++i)
                cell = !std::isnan(heights[j * nx + i]) && !std::isnan(heights[j * nx + i + 1]) &&
                       !std::isnan(heights[(j + 1) * nx + i]) && !std::isnan(heights[(j + 1) * nx + i + 1]);
        if (!cell) return "every cell touches a nodata sample";
        for (int axis = 0; axis < 2; ++axis) {
            const std::size_t n = axis == 0 ? nx : ny;
            const double o = axis == 0 ? corner.x : corner.y, s = axis == 0 ? dx : dy;
            for (std::size_t i = 0; i < n; ++i) {
                const double c = sample_coordinate(o, s, i);
                if (!std::isfinite(Real(c)))
                    return "a sample coordinate overflows Real";
                if (i > 0 && !(Real(c) != Real(sample_coordinate(o, s, i - 1))))
                    return "the spacing is below the precision of the coordinates (re-centre the origin)";
            }
        }
        return nullptr;
    }

    HeightField() = default;

    /// The grid described above; throws std::invalid_argument with invalid()'s message.
    HeightField(Vec2d corner, double dx, double dy, std::size_t nx, std::size_t ny,
                std::span<const float> heights, double vertical_scale = 1.0, std::uint32_t material = 0,
                double z_offset = 0.0)
        : material_(material) {
        if (const char* why = invalid(corner, dx, dy, nx, ny, heights, vertical_scale, z_offset))
            throw std::invalid_argument(std::string("height field: ") + why);
        nx_ = nx;
        ny_ = ny;
        cw_ = nx - 1;
        ch_ = ny - 1;
        x0_ = corner.x;
        y0_ = corner.y;
        dx_ = dx;
        dy_ = dy;
        xs_.resize(nx);
        ys_.resize(ny);
        for (std::size_t i = 0; i < nx; ++i) xs_[i] = Real(sample_coordinate(corner.x, dx, i));
        for (std::size_t j = 0; j < ny; ++j) ys_[j] = Real(sample_coordinate(corner.y, dy, j));
        z_.resize(heights.size());
        for (std::size_t k = 0; k < heights.size(); ++k)
            z_[k] = std::isnan(heights[k]) ? std::numeric_limits<float>::quiet_NaN()
                                           : float(z_offset + vertical_scale * double(heights[k]));
        build_hierarchy();
    }

    // ---- the grid --------------------------------------------------------------------------

    std::size_t samples_x() const { return nx_; }
    std::size_t samples_y() const { return ny_; }
    std::size_t cells_x() const { return cw_; }
    std::size_t cells_y() const { return ch_; }
    /// The root's level L: the hierarchy has levels 1 .. L, the root covers 2^L x 2^L cells.
    int levels() const { return levels_; }
    std::uint32_t material() const { return material_; }
    /// Shading normals interpolated from the samples (true) or the triangles' own (false, the
    /// default; see the file comment).
    void set_smooth_normals(bool on) { smooth_ = on; }
    bool smooth_normals() const { return smooth_; }
    /// The grid as given: the first pixel's outer corner and the signed spacing.
    Vec2d corner() const { return {x0_, y0_}; }
    Vec2d spacing() const { return {dx_, dy_}; }

    /// Sample (i, j): the one definition of every vertex (see the file comment).
    Vec3r vertex(std::size_t i, std::size_t j) const { return vertex_of(xs_.data(), ys_.data(), z_.data(), nx_, i, j); }
    /// The stored height z_ij (NaN for nodata).
    float height(std::size_t i, std::size_t j) const { return z_[j * nx_ + i]; }
    /// Whether cell (i, j) has a nodata corner.
    bool is_hole(std::size_t i, std::size_t j) const {
        const float* r0 = &z_[j * nx_ + i];
        const float* r1 = r0 + nx_;
        return std::isnan(r0[0]) || std::isnan(r0[1]) || std::isnan(r1[0]) || std::isnan(r1[1]);
    }
    /// Triangle k of cell (i, j): k = 0 (a, b, c), k = 1 (a, c, d), with this field's material.
    Triangle triangle(std::size_t i, std::size_t j, int k) const {
        return triangle_of(xs_.data(), ys_.data(), z_.data(), nx_, i, j, k, material_);
    }
    /// The cell and triangle a hit of this height field names.
    static CellHit cell_of(const PrimHit& h) {
        const double b1 = double(h.b1), j = std::floor(b1);
        return {std::size_t(h.b0), std::size_t(j), b1 != j ? 1 : 0};
    }

    // ---- the primitive interface -----------------------------------------------------------

    /// The box of the surface: x and y over every sample, z over the corners of the non-hole
    /// cells (exact: no arithmetic).
    Bbox3<Real> bounds() const { return bounds_; }

    bool intersect(const Ray& r, PrimHit& hit) const { return traverse<true, false>(r, &hit, nullptr); }
    bool occluded(const Ray& r) const { return traverse<false, false>(r, nullptr, nullptr); }
    /// The same queries, adding their work to counts (for tests and statistics).
    bool intersect(const Ray& r, PrimHit& hit, TraversalCounts& counts) const {
        return traverse<true, true>(r, &hit, &counts);
    }
    bool occluded(const Ray& r, TraversalCounts& counts) const { return traverse<false, true>(r, nullptr, &counts); }

    /// Sum of the triangles' areas (each |(v1 - v0) x (v2 - v0)| / 2 in double), holes skipped.
    double area() const {
        double sum = 0;
        for (std::size_t j = 0; j < ch_; ++j) {
            double row = 0;
            for (std::size_t i = 0; i < cw_; ++i)
                if (!is_hole(i, j)) row += triangle(i, j, 0).area() + triangle(i, j, 1).area();
            sum += row;
        }
        return sum;
    }

    /// Heap bytes held (heights, sample coordinates, hierarchy).
    std::size_t memory_bytes() const {
        return z_.capacity() * sizeof(float) + (xs_.capacity() + ys_.capacity()) * sizeof(Real) +
               mm_.capacity() * sizeof(float) + level_.capacity() * sizeof(Level);
    }

    /// Phase two (see the file comment). r is the ray given to intersect.
    SurfaceRecord surface(const Ray& r, const PrimHit& hit) const {
        const CellHit c = cell_of(hit);
        const std::size_t i = c.i, j = c.j;
        const Vec3d a(vertex(i, j)), b(vertex(i + 1, j)), cc(vertex(i + 1, j + 1)), d(vertex(i, j + 1));
        // where in the cell: fractions along the cell's columns and rows, clamped into the triangle
        const Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * double(hit.t);
        double fx = clamp((q.x - a.x) / (b.x - a.x), 0.0, 1.0);
        double fy = clamp((q.y - a.y) / (d.y - a.y), 0.0, 1.0);
        if (c.k == 0 ? fy > fx : fx > fy) fx = fy = 0.5 * (fx + fy);
        // the triangle (v0, v1, v2), barycentrics (w0, w1, w2), and dp/dfx, dp/dfy on it
        Vec3d v1, v2, dpdfx, dpdfy;
        double w1, w2;
        std::size_t i1, j1, i2, j2;
        if (c.k == 0) {  // (a, b, c): fx >= fy, p = a + fx (b - a) + fy (c - b)
            v1 = b, v2 = cc, w1 = fx - fy, w2 = fy, i1 = i + 1, j1 = j, i2 = i + 1, j2 = j + 1;
            dpdfx = b - a, dpdfy = cc - b;
        } else {  // (a, c, d): fy >= fx, p = a + fx (c - d) + fy (d - a)
            v1 = cc, v2 = d, w1 = fx, w2 = fy - fx, i1 = i + 1, j1 = j + 1, i2 = i, j2 = j + 1;
            dpdfx = cc - d, dpdfy = d - a;
        }
        const double w0 = 1.0 - w1 - w2;
        const Vec3d e1 = v1 - a, e2 = v2 - a;
        SurfaceRecord s;
        detail::round_point(a + e1 * w1 + e2 * w2, abs(a) + abs(e1) + abs(e2), 6, s.p, s.p_error);
        Vec3d n = cross(e1, e2);
        if (n.z < 0) n = -n;  // up (n.z != 0: cells have non-zero width and height)
        s.ng = detail::unit_real(n);
        s.ns = s.ng;
        if (smooth_) {
            const Vec3d ni = sample_normal(i, j) * w0 + sample_normal(i1, j1) * w1 + sample_normal(i2, j2) * w2;
            const double len2 = length_squared(ni);
            if (len2 > 0 && std::isfinite(len2)) s.ns = detail::unit_real(dot(ni, n) < 0 ? -ni : ni);
        }
        s.uv = {detail::unit_interval((double(i) + fx + 0.5) / double(nx_)),
                detail::unit_interval((double(j) + fy + 0.5) / double(ny_))};
        s.dpdu = Vec3r(dpdfx * double(nx_));
        s.dpdv = Vec3r(dpdfy * double(ny_));
        s.material = material_;
        return s;
    }

    /// Unit normal at sample (i, j) from central differences of the heights (one-sided at the
    /// edges and next to nodata; a side without a neighbour counts as flat), pointing up.
    Vec3d sample_normal(std::size_t i, std::size_t j) const {
        auto slope = [&](std::size_t n, std::size_t k, auto coord, auto z) {
            const bool lo = k > 0 && !std::isnan(z(k - 1)), hi = k + 1 < n && !std::isnan(z(k + 1));
            if (!lo && !hi) return 0.0;
            const std::size_t k0 = lo ? k - 1 : k, k1 = hi ? k + 1 : k;
            return (double(z(k1)) - double(z(k0))) / (double(coord(k1)) - double(coord(k0)));
        };
        const double gx = slope(nx_, i, [&](std::size_t k) { return xs_[k]; }, [&](std::size_t k) { return height(k, j); });
        const double gy = slope(ny_, j, [&](std::size_t k) { return ys_[k]; }, [&](std::size_t k) { return height(i, k); });
        return normalize(Vec3d{-gx, -gy, 1.0});
    }

private:
    struct Level {
        std::size_t w = 0, h = 0;  ///< blocks along x and y
        std::size_t qw = 0;        ///< sibling quads along x: ceil(w / 2)
        std::size_t offset = 0;    ///< first float of the level in mm_
    };

    static double sample_coordinate(double origin, double spacing, std::size_t i) {
        return origin + (double(i) + 0.5) * spacing;
    }
    /// The one definition of vertex (i, j) (vertex() and the traversal call it).
    static Vec3r vertex_of(const Real* xs, const Real* ys, const float* z, std::size_t nx, std::size_t i,
                           std::size_t j) {
        return {xs[i], ys[j], Real(z[j * nx + i])};
    }
    static Triangle triangle_of(const Real* xs, const Real* ys, const float* z, std::size_t nx, std::size_t i,
                                std::size_t j, int k, std::uint32_t material) {
        const Vec3r a = vertex_of(xs, ys, z, nx, i, j), c = vertex_of(xs, ys, z, nx, i + 1, j + 1);
        return k == 0 ? Triangle{a, vertex_of(xs, ys, z, nx, i + 1, j), c, material}
                      : Triangle{a, c, vertex_of(xs, ys, z, nx, i, j + 1), material};
    }

    /// Where block (bi, bj) of level l >= 1 keeps its [min, max]: the four blocks that share a
    /// parent are stored together (8 floats, 32 bytes), (0,0) (1,0) (0,1) (1,1).
    [[gnu::always_inline]] static std::size_t mm_index(const Level& l, std::size_t bi, std::size_t bj) {
        return l.offset + (((bj >> 1) * l.qw + (bi >> 1)) << 3) + (((bj & 1) << 1 | (bi & 1)) << 1);
    }

    /// Levels 1..L: level k holds the [min, max] of the heights of the non-hole cells of each
    /// block of 2^k x 2^k cells ([+inf, -inf] if all are holes, and for the padding of a sibling
    /// quad at an odd edge); the root level L is one block.
    void build_hierarchy() {
        levels_ = 1;
        while ((std::size_t(1) << levels_) < std::max(cw_, ch_)) ++levels_;
        level_.assign(std::size_t(levels_) + 1, Level{});
        std::size_t total = 0;
        for (int k = 1; k <= levels_; ++k) {
            const std::size_t s = std::size_t(1) << k;
            Level& l = level_[std::size_t(k)];
            l.w = (cw_ + s - 1) >> k;
            l.h = (ch_ + s - 1) >> k;
            l.qw = (l.w + 1) >> 1;
            l.offset = total;
            total += 8 * l.qw * ((l.h + 1) >> 1);
        }
        level_[0] = {cw_, ch_, 0, 0};
        const float inf = std::numeric_limits<float>::infinity();
        mm_.assign(total, 0.0f);
        for (std::size_t k = 0; k < total; k += 2) mm_[k] = inf, mm_[k + 1] = -inf;
        const Level& l1 = level_[1];
        for (std::size_t bj = 0; bj < l1.h; ++bj) {
            for (std::size_t bi = 0; bi < l1.w; ++bi) {
                float lo = inf, hi = -inf;
                for (std::size_t j = 2 * bj; j < std::min(2 * bj + 2, ch_); ++j)
                    for (std::size_t i = 2 * bi; i < std::min(2 * bi + 2, cw_); ++i) {
                        const float* r0 = &z_[j * nx_ + i];
                        const float* r1 = r0 + nx_;
                        const float za = r0[0], zb = r0[1], zc = r1[1], zd = r1[0];
                        if (std::isnan(za) || std::isnan(zb) || std::isnan(zc) || std::isnan(zd)) continue;
                        lo = std::min({lo, za, zb, zc, zd});
                        hi = std::max({hi, za, zb, zc, zd});
                    }
                float* m = &mm_[mm_index(l1, bi, bj)];
                m[0] = lo;
                m[1] = hi;
            }
        }
        for (int k = 2; k <= levels_; ++k) {
            const Level &lc = level_[std::size_t(k) - 1], &lk = level_[std::size_t(k)];
            for (std::size_t bj = 0; bj < lk.h; ++bj)
                for (std::size_t bi = 0; bi < lk.w; ++bi) {
                    const float* q = &mm_[mm_index(lc, 2 * bi, 2 * bj)];  // the children's quad
                    float* m = &mm_[mm_index(lk, bi, bj)];
                    m[0] = std::min({q[0], q[2], q[4], q[6]});
                    m[1] = std::max({q[1], q[3], q[5], q[7]});
                }
        }
        const float* root = &mm_[level_[std::size_t(levels_)].offset];
        bounds_ = Bbox3<Real>({std::min(xs_.front(), xs_.back()), std::min(ys_.front(), ys_.back()), Real(root[0])},
                              {std::max(xs_.front(), xs_.back()), std::max(ys_.front(), ys_.back()), Real(root[1])});
    }

    /// One axis of the ray, for the slab tests (double).
    struct RayAxis {
        double o = 0, inv = 0;  ///< origin, 1 / direction (unused when parallel)
        double pad_t = 0;       ///< the spatial padding in t: pad |inv|
        int mode = 0;           ///< +1: t grows with the sample index, -1: it falls, 0: parallel
        bool up = true;         ///< the sample coordinates grow with the index
    };

    /// Per-ray constants of the traversal.
    struct RayCtx {
        RayAxis x, y;
        double oz = 0, dz = 0;
        double pad = 0;             ///< spatial padding of footprints and height ranges
        double tpad = 0;            ///< padding of entry distances for the rounding of t
        double t_lo = 0, t_hi = 0;  ///< the segment inside the DEM's (padded) box
        bool valid = false;
        RayCtx(const Ray& r, const Bbox3<Real>& box, bool x_up, bool y_up) {
            const Vec3d o(r.org), d(r.dir);
            if (!is_finite(o) || !is_finite(d)) return;
            double reach = 0;  // largest |box corner - origin| on any axis
            for (int a = 0; a < 3; ++a)
                reach = std::max({reach, std::abs(double(box.lo[a]) - o[a]), std::abs(double(box.hi[a]) - o[a])});
            const double dmax = max_component(abs(d));
            if (!(dmax > 0)) return;
            pad = 32.0 * double(kMachineEps<Real>) * reach;
            tpad = pad / dmax;
            auto axis = [&](double oa, double da, bool up) {
                RayAxis ax;
                ax.o = oa;
                ax.up = up;
                if (da != 0) {
                    ax.inv = 1.0 / da;  // finite: da comes from Real
                    ax.pad_t = pad * std::abs(ax.inv);
                    ax.mode = (da > 0) == up ? 1 : -1;
                }
                return ax;
            };
            x = axis(o.x, d.x, x_up);
            y = axis(o.y, d.y, y_up);
            oz = o.z;
            dz = d.z;
            t_lo = std::max(double(r.t_min), 0.0) - tpad;
            t_hi = double(r.t_max) + tpad;
            // the z slab of the box (x and y are every node's own slab test)
            const double zlo = double(box.lo.z) - pad, zhi = double(box.hi.z) + pad;
            if (d.z == 0) {
                if (!(o.z >= zlo && o.z <= zhi)) return;
            } else {
                double ta = (zlo - o.z) / d.z, tb = (zhi - o.z) / d.z;
                if (ta > tb) std::swap(ta, tb);
                t_lo = std::max(t_lo, ta);
                t_hi = std::min(t_hi, tb);
            }
            valid = t_lo <= t_hi;
        }
    };

    using D4 = Simd<double, 4>;

    /// kInOrder[k0][x_first][mask]: the children's pass mask (bit k: child k = 2 b + a) in ray
    /// order, bit s for the s-th child k0 ^ f_s, f = (0, 1, 2, 3) if x_first else (0, 2, 1, 3).
    static constexpr auto kInOrder = [] {
        std::array<std::array<std::array<std::uint8_t, 16>, 2>, 4> t{};
        for (unsigned k0 = 0; k0 < 4; ++k0)
            for (unsigned xf = 0; xf < 2; ++xf)
                for (unsigned m = 0; m < 16; ++m) {
                    unsigned r = 0;
                    for (unsigned s = 0; s < 4; ++s) {
                        const unsigned f = ((xf ? 0x3210u : 0x3120u) >> (4 * s)) & 3u;
                        r |= ((m >> (k0 ^ f)) & 1u) << s;
                    }
                    t[k0][xf][m] = std::uint8_t(r);
                }
        return t;
    }();

    /// A node's two halves along one axis, for the four children (lane k = 2 b + a is child
    /// (a, b)): the padded t interval of half a (or b) in every lane, empty ([inf, -inf]) for a
    /// half the ray cannot be in or that does not exist; the half entered first and the t at
    /// which the middle plane is crossed (inf if never). The node spans the sample coordinates
    /// p0 .. p1 (index order), split at pm when `two` (else pm == p1).
    struct Split {
        double lo0, hi0, lo1, hi1;
        int first;
        double t_mid;
    };
    [[gnu::always_inline]] static Split split(const RayAxis& ax, double p0, double pm, double p1, bool two, double pad) {
        constexpr double inf = kInf<double>;
        Split r;
        if (ax.mode == 0) {  // parallel: the halves that hold the origin
            auto holds = [&](double a, double b) {
                const double lo = ax.up ? a : b, hi = ax.up ? b : a;
                return ax.o >= lo - pad && ax.o <= hi + pad;
            };
            const bool h0 = holds(p0, pm), h1 = two && holds(pm, p1);
            r.lo0 = h0 ? -inf : inf, r.hi0 = h0 ? inf : -inf;
            r.lo1 = h1 ? -inf : inf, r.hi1 = h1 ? inf : -inf;
            r.first = 0;
            r.t_mid = inf;
            return r;
        }
        const double t0 = (p0 - ax.o) * ax.inv, tm = (pm - ax.o) * ax.inv, t1 = (p1 - ax.o) * ax.inv;
        if (ax.mode > 0) {  // t0 <= tm <= t1
            r.lo0 = t0 - ax.pad_t, r.hi0 = tm + ax.pad_t;
            r.lo1 = tm - ax.pad_t, r.hi1 = t1 + ax.pad_t;
            r.first = 0;
        } else {  // t1 <= tm <= t0
            r.lo0 = tm - ax.pad_t, r.hi0 = t0 + ax.pad_t;
            r.lo1 = t1 - ax.pad_t, r.hi1 = tm + ax.pad_t;
            r.first = two ? 1 : 0;
        }
        r.t_mid = two ? tm : inf;
        if (!two) r.lo1 = inf, r.hi1 = -inf;
        return r;
    }

    /// The smallest block (level >= 1) holding every cell the ray can hit: the cells under its
    /// segment [t_lo, t_hi] (already clipped to the DEM's height range), widened by one cell on
    /// every side for the rounding of the sample coordinates. The root when that segment is
    /// unbounded (a horizontal ray) or not finite.
    void start_block(const RayCtx& c, const Real* xs, const Real* ys, std::uint32_t& bi, std::uint32_t& bj,
                     int& level) const {
        std::size_t lo[2], hi[2];
        for (int a = 0; a < 2; ++a) {
            const RayAxis& ax = a == 0 ? c.x : c.y;
            const double d = ax.mode == 0 ? 0.0 : 1.0 / ax.inv;
            const std::size_t cells = a == 0 ? cw_ : ch_;
            const double first = double(a == 0 ? xs[0] : ys[0]), last = double(a == 0 ? xs[cells] : ys[cells]);
            const double fa = (ax.o + c.t_lo * d - first) / (last - first) * double(cells);
            const double fb = (ax.o + c.t_hi * d - first) / (last - first) * double(cells);
            if (!std::isfinite(fa) || !std::isfinite(fb)) return;  // the root
            const double f0 = std::min(fa, fb) - 1.0, f1 = std::max(fa, fb) + 1.0;
            const double top = double(cells - 1);
            lo[a] = f0 <= 0 ? 0 : f0 >= top ? cells - 1 : std::size_t(f0);
            hi[a] = f1 <= 0 ? 0 : f1 >= top ? cells - 1 : std::size_t(f1);
        }
        int l = 1;
        while (l < levels_ && ((lo[0] >> l) != (hi[0] >> l) || (lo[1] >> l) != (hi[1] >> l))) ++l;
        level = l;
        bi = std::uint32_t(lo[0] >> l);
        bj = std::uint32_t(lo[1] >> l);
    }

    template <bool Closest, bool Count>
    bool traverse(const Ray& ray, PrimHit* hit, TraversalCounts* counts) const {
        if constexpr (Count) ++counts->rays;
        if (z_.empty()) return false;
        const Triangle::RayShear rs(ray);
        if (!rs.valid) return false;
        const RayCtx c(ray, bounds_, xs_.back() > xs_.front(), ys_.back() > ys_.front());
        if (!c.valid) return false;
        Ray r = ray;  // its t_max shrinks to the closest hit
        bool found = false;

        // A node to visit: its padded entry distance and (block column, row, level).
        struct Entry {
            double t;
            std::uint32_t bi, bj_level;  // bj | level << 27 (bj < 2^23, level <= 23)
        };
        // An entered node goes on with its nearest child and pushes at most 3 others; at most
        // 3 per level wait on the stack.
        Entry stack[3 * 24 + 4];
        int sp = 0;
        const D4 t_lo = D4{} + c.t_lo, t_hi = D4{} + c.t_hi, oz = D4{} + c.oz, dz = D4{} + c.dz, pad = D4{} + c.pad;

        // the arrays, read through locals (stores to *hit or *counts could alias the vectors')
        const Real *const xs = xs_.data(), *const ys = ys_.data();
        const float *const zs = z_.data(), *const mm = mm_.data();
        const Level* const lv = level_.data();
        const std::size_t nx = nx_, cw = cw_, ch = ch_;

        // The start node: the smallest block that holds the cells under the ray's segment in the
        // DEM's height range (a steep ray starts a few levels above its cell, not at the root),
        // tested as the single child of a virtual parent.
        std::uint32_t bi = 0, bj = 0;
        int level = levels_;
        start_block(c, xs, ys, bi, bj, level);
        {
            const std::size_t i0 = std::size_t(bi) << level, j0 = std::size_t(bj) << level;
            const std::size_t i1 = std::min(i0 + (std::size_t(1) << level), cw), j1 = std::min(j0 + (std::size_t(1) << level), ch);
            const float* range = &mm[mm_index(lv[std::size_t(level)], bi, bj)];
            const Split sx = split(c.x, xs[i0], xs[i1], xs[i1], false, c.pad);
            const Split sy = split(c.y, ys[j0], ys[j1], ys[j1], false, c.pad);
            if constexpr (Count) ++counts->nodes;
            const double t0 = std::max({sx.lo0, sy.lo0, c.t_lo}), t1 = std::min({sx.hi0, sy.hi0, c.t_hi});
            if (!(t0 <= t1)) return false;
            const double za = c.oz + t0 * c.dz, zb = c.oz + t1 * c.dz;
            if (!(std::max(za, zb) >= double(range[0]) - c.pad && std::min(za, zb) <= double(range[1]) + c.pad))
                return false;
        }
        for (;;) {
            // enter node (bi, bj) of `level`: test its children
            if constexpr (Count) ++counts->entered;
            const int cl = level - 1;
            const std::size_t half = std::size_t(1) << cl;
            const std::size_t i0 = std::size_t(bi) << level, j0 = std::size_t(bj) << level;
            const std::size_t im = std::min(i0 + half, cw), jm = std::min(j0 + half, ch);
            const std::size_t i1 = std::min(im + half, cw), j1 = std::min(jm + half, ch);
            const Split sx = split(c.x, xs[i0], xs[im], xs[i1], im < i1, c.pad);
            const Split sy = split(c.y, ys[j0], ys[jm], ys[j1], jm < j1, c.pad);
            D4 lo, hi;  // the children's height ranges
            if (cl > 0) {
                const float* q = &mm[mm_index(lv[std::size_t(cl)], 2 * std::size_t(bi), 2 * std::size_t(bj))];
                lo = D4{q[0], q[2], q[4], q[6]};
                hi = D4{q[1], q[3], q[5], q[7]};
            } else {
                // the cells' corners; a missing column or row repeats the last (never used)
                const float* r0 = &zs[j0 * nx + i0];
                const float* r1 = r0 + nx;
                const float* r2 = jm < j1 ? r1 + nx : r1;
                const std::size_t c2 = im < i1 ? 2 : 1;
                const float z[3][3] = {{r0[0], r0[1], r0[c2]}, {r1[0], r1[1], r1[c2]}, {r2[0], r2[1], r2[c2]}};
                for (int k = 0; k < 4; ++k) {
                    const int a = k & 1, b = k >> 1;
                    const float za = z[b][a], zb = z[b][a + 1], zc = z[b + 1][a + 1], zd = z[b + 1][a];
                    const bool hole = std::isnan(za) || std::isnan(zb) || std::isnan(zc) || std::isnan(zd);
                    lo[k] = hole ? kInf<double> : double(std::min(std::min(za, zb), std::min(zc, zd)));
                    hi[k] = hole ? -kInf<double> : double(std::max(std::max(za, zb), std::max(zc, zd)));
                }
            }
            const D4 xl = {sx.lo0, sx.lo1, sx.lo0, sx.lo1}, xh = {sx.hi0, sx.hi1, sx.hi0, sx.hi1};
            const D4 yl = {sy.lo0, sy.lo0, sy.lo1, sy.lo1}, yh = {sy.hi0, sy.hi0, sy.hi1, sy.hi1};
            D4 t0 = xl > yl ? xl : yl;
            t0 = t0 > t_lo ? t0 : t_lo;
            D4 t1 = xh < yh ? xh : yh;
            t1 = t1 < t_hi ? t1 : t_hi;
            const D4 za = oz + t0 * dz, zb = oz + t1 * dz;
            const D4 zmax = za > zb ? za : zb, zmin = za > zb ? zb : za;
            const unsigned mask = lane_mask((t0 <= t1) & (zmax >= lo - pad) & (zmin <= hi + pad));
            if constexpr (Count) counts->nodes += (im < i1 ? 2u : 1u) * (jm < j1 ? 2u : 1u);
            // the children in ray order: the first (k0), then across the nearer middle plane,
            // then the other, then the opposite one: ks(s) = k0 ^ f_s as in kInOrder, and bit s
            // of in_order says whether child ks(s) passed
            const unsigned k0 = unsigned(sx.first | sy.first << 1);
            const unsigned x_first = sx.t_mid < sy.t_mid;
            const unsigned in_order = kInOrder[k0][x_first][mask];
            auto ks = [&](int s) { return k0 ^ ((x_first ? 0x3210u : 0x3120u) >> (4 * s) & 3u); };
            if (cl == 0) {
                for (unsigned m = in_order; m != 0; m &= m - 1) {
                    const unsigned k = ks(std::countr_zero(m));
                    if (Closest && !(t0[k] - c.tpad < double(r.t_max))) continue;
                    if constexpr (Count) ++counts->cells;
                    const std::size_t i = i0 + (k & 1u), j = j0 + (k >> 1);
                    for (int tri = 0; tri < 2; ++tri) {
                        if constexpr (Count) ++counts->triangles;
                        PrimHit h;
                        if (!triangle_of(xs, ys, zs, nx, i, j, tri, 0).intersect(r, rs, h)) continue;
                        if constexpr (!Closest) return true;
                        r.t_max = h.t;
                        hit->t = h.t;
                        hit->b0 = Real(i);
                        hit->b1 = Real(j) + Real(0.5) * Real(tri);
                        found = true;
                    }
                }
            } else if (in_order != 0) {
                // go on with the first; push the others, the farthest first (without branches)
                const int first = std::countr_zero(in_order);
                if (const unsigned rest = in_order & (in_order - 1); rest != 0) {
                    for (int s = 3; s >= 1; --s) {
                        const unsigned k = ks(s);
                        stack[sp] = {t0[k] - c.tpad, 2 * bi + (k & 1u), (2 * bj + (k >> 1)) | std::uint32_t(cl) << 27};
                        sp += int((rest >> s) & 1u);
                    }
                }
                const unsigned k = ks(first);
                bi = 2 * bi + (k & 1u);
                bj = 2 * bj + (k >> 1);
                level = cl;
                continue;
            }
            // next: the nearest waiting node that can still hold a closer hit
            for (;;) {
                if (sp == 0) return found;
                const Entry& e = stack[--sp];
                if (Closest && !(e.t < double(r.t_max))) continue;
                bi = e.bi;
                bj = e.bj_level & ((1u << 27) - 1);
                level = int(e.bj_level >> 27);
                break;
            }
        }
    }

    std::size_t nx_ = 0, ny_ = 0;  ///< samples
    std::size_t cw_ = 0, ch_ = 0;  ///< cells (nx - 1, ny - 1)
    double x0_ = 0, y0_ = 0, dx_ = 1, dy_ = 1;
    int levels_ = 0;
    std::vector<float> z_;          ///< stored heights, row-major, first row first
    std::vector<Real> xs_, ys_;     ///< sample coordinates x_i, y_j
    std::vector<float> mm_;         ///< the hierarchy's [min, max] pairs, level by level
    std::vector<Level> level_;      ///< level_[k] for k = 0 (the cells) .. levels_
    Bbox3<Real> bounds_;
    std::uint32_t material_ = 0;
    bool smooth_ = false;
};

}  // namespace ararat
