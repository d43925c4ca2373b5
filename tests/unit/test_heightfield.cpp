// The height-field primitive (geometry/height_field.hpp): its hierarchy walk gives the closest
// hit of testing every cell's triangles (built here with Triangle from vertex() and the
// documented diagonal), any-hit agrees, rays through vertices, edges and diagonals never leak,
// rays leaving a hit through offset_ray_origin never re-hit its triangle, degenerate rays and
// input are handled, flat and tilted DEMs have the documented normals, (u, v) and areas, the
// memory per cell and the nodes visited per nadir ray stay small, and a UTM-sized raster works
// once re-centred.
// Tagged [.bench] (not run by default): rays per second over 4096 x 4096 DEMs, and against a
// BVH over the same triangles.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <limits>
#include <vector>

#ifndef ARARAT_TRACE_DOUBLE  // accel/ (bvh_node.hpp) is written for Real = float
#include "ararat/accel/bvh.hpp"
#endif
#include "ararat/geometry/height_field.hpp"
#include "ararat/geometry/triangle.hpp"
#include "catch.hpp"
#include "geometry_fixtures.hpp"

using namespace ararat;
using namespace ararat::test;

namespace {

constexpr float kNaN = std::numeric_limits<float>::quiet_NaN();

/// Rough heights: a smooth relief plus white noise of amplitude `noise` (metres), and nodata
/// (NaN) samples with probability `hole_p` plus, if `block`, a NaN rectangle.
std::vector<float> rough_heights(std::size_t nx, std::size_t ny, double relief, double noise, double hole_p,
                                 bool block, std::uint64_t seed) {
    RngStream g(seed, 11, 0, 0);
    std::vector<float> h(nx * ny);
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) {
            const double s = relief * (std::sin(0.37 * double(i)) * std::cos(0.23 * double(j)) + 0.5 * std::sin(0.05 * double(i + 2 * j)));
            h[j * nx + i] = float(s + noise * (2 * g.next_double() - 1));
            if (g.next_double() < hole_p) h[j * nx + i] = kNaN;
        }
    if (block)
        for (std::size_t j = ny / 3; j < ny / 3 + std::max<std::size_t>(1, ny / 6); ++j)
            for (std::size_t i = nx / 2; i < nx / 2 + std::max<std::size_t>(1, nx / 5); ++i) h[j * nx + i] = kNaN;
    return h;
}

/// One triangle of the brute-force reference, built from vertex() by the documented rule.
struct RefTri {
    Triangle tri;
    std::size_t i, j;
    int k;
};

std::vector<RefTri> reference_triangles(const HeightField& hf) {
    std::vector<RefTri> out;
    for (std::size_t j = 0; j + 1 < hf.samples_y(); ++j)
        for (std::size_t i = 0; i + 1 < hf.samples_x(); ++i) {
            const Vec3r a = hf.vertex(i, j), b = hf.vertex(i + 1, j), c = hf.vertex(i + 1, j + 1),
                        d = hf.vertex(i, j + 1);
            if (!is_finite(a) || !is_finite(b) || !is_finite(c) || !is_finite(d)) continue;
            out.push_back({Triangle{a, b, c, 0}, i, j, 0});  // diagonal a-c: (i, j) to (i+1, j+1)
            out.push_back({Triangle{a, c, d, 0}, i, j, 1});
        }
    return out;
}

/// Closest hit over every triangle (the BVH leaf contract: t_max shrinks to the best hit).
int brute_closest(const std::vector<RefTri>& tris, const Ray& ray, PrimHit& best) {
    Ray r = ray;
    int found = -1;
    for (std::size_t n = 0; n < tris.size(); ++n) {
        PrimHit h;
        if (tris[n].tri.intersect(r, h)) {
            best = h;
            r.t_max = h.t;
            found = int(n);
        }
    }
    return found;
}

Vec3d up_normal(const Triangle& t) {
    Vec3d n = cross(Vec3d(t.v1) - Vec3d(t.v0), Vec3d(t.v2) - Vec3d(t.v0));
    if (n.z < 0) n = -n;
    return normalize(n);
}

/// Height of the triangulated surface at (x, y), from vertex() and the documented diagonal
/// (independent of the header's own surface code). NaN outside or over a hole.
double surface_height(const HeightField& hf, double x, double y) {
    const std::size_t nx = hf.samples_x(), ny = hf.samples_y();
    auto locate = [](double v, std::size_t n, auto coord, std::size_t& c, double& f) {
        const double lo = std::min(double(coord(0)), double(coord(n - 1))), hi = std::max(double(coord(0)), double(coord(n - 1)));
        if (!(v >= lo && v <= hi)) return false;
        for (c = 0; c + 2 < n; ++c) {  // linear search: the tests' grids are small
            const double a = coord(c), b = coord(c + 1);
            if ((v - a) * (v - b) <= 0) break;
        }
        f = (v - double(coord(c))) / (double(coord(c + 1)) - double(coord(c)));
        f = std::clamp(f, 0.0, 1.0);
        return true;
    };
    std::size_t i, j;
    double fx, fy;
    if (!locate(x, nx, [&](std::size_t k) { return hf.vertex(k, 0).x; }, i, fx)) return kNaN;
    if (!locate(y, ny, [&](std::size_t k) { return hf.vertex(0, k).y; }, j, fy)) return kNaN;
    const double za = hf.vertex(i, j).z, zb = hf.vertex(i + 1, j).z, zc = hf.vertex(i + 1, j + 1).z,
                 zd = hf.vertex(i, j + 1).z;
    if (fx >= fy) return za + fx * (zb - za) + fy * (zc - zb);  // (a, b, c)
    return za + fx * (zc - zd) + fy * (zd - za);                // (a, c, d)
}

struct CompareStats {
    long rays = 0, hits = 0, mismatch_hit = 0, mismatch_t = 0, ties = 0, bad_tie = 0, bad_normal = 0,
         bad_occluded = 0;
};

/// Compares intersect and occluded with the brute force for one ray.
void compare_ray(const HeightField& hf, const std::vector<RefTri>& tris, const Ray& r, CompareStats& st) {
    ++st.rays;
    PrimHit bf, mine;
    const int n = brute_closest(tris, r, bf);
    const bool got = hf.intersect(r, mine);
    if (hf.occluded(r) != got) ++st.bad_occluded;
    if ((n >= 0) != got) {
        ++st.mismatch_hit;
        return;
    }
    if (!got) return;
    ++st.hits;
    // the walk tests a superset of the triangles that can hold the closest hit: t is the same
    // float; a different triangle only when two give exactly that t (a shared edge or vertex)
    if (!(mine.t == bf.t) || std::abs(double(mine.t) - double(bf.t)) > 1e-5 * std::abs(double(bf.t))) ++st.mismatch_t;
    const HeightField::CellHit c = HeightField::cell_of(mine);
    const RefTri& ref = tris[std::size_t(n)];
    if (c.i != ref.i || c.j != ref.j || c.k != ref.k) {
        ++st.ties;
        PrimHit h;
        const Triangle t = hf.triangle(c.i, c.j, c.k);
        if (!t.intersect(r, h) || !(h.t == bf.t)) ++st.bad_tie;
        return;
    }
    const SurfaceRecord s = hf.surface(r, mine);
    const Vec3d ng = up_normal(ref.tri);
    if (length(Vec3d(s.ng) - ng) > 1e-6 || !(s.ng.z > 0)) ++st.bad_normal;
}

}  // namespace

TEST_CASE("height field: closest hits equal the brute force over every triangle; any-hit agrees",
          "[geometry][heightfield]") {
    struct Dem {
        std::size_t nx, ny;
        double dx, dy, relief, noise, hole_p;
        bool block;
    };
    const Dem dems[] = {
        {2, 2, 1.0, -1.0, 0.3, 0.5, 0.0, false},     // one cell
        {33, 17, 1.0, -1.0, 2.0, 1.5, 0.0, false},   // rough, non-square
        {24, 31, 0.5, -0.75, 1.0, 2.0, 0.04, true},  // rough with holes
        {40, 3, -2.0, 1.5, 3.0, 1.0, 0.02, false},   // thin, flipped axes
        {29, 29, 30.0, -30.0, 40.0, 25.0, 0.0, true},  // metres-scale cells
    };
    const long rays_per_dem = 20000;
    CompareStats total;
    std::uint64_t seed = 1;
    for (const Dem& dm : dems) {
        const std::vector<float> h = rough_heights(dm.nx, dm.ny, dm.relief, dm.noise, dm.hole_p, dm.block, seed);
        const Vec2d corner{-0.5 * double(dm.nx) * dm.dx + 0.37, -0.5 * double(dm.ny) * dm.dy - 0.21};
        const HeightField hf(corner, dm.dx, dm.dy, dm.nx, dm.ny, h, 1.0, 7);
        const std::vector<RefTri> tris = reference_triangles(hf);
        const Bbox3<Real> b = hf.bounds();
        const Vec3d lo(b.lo), hi(b.hi), ext = hi - lo;
        const double size = std::max(ext.x, ext.y);
        RngStream g(seed, 12, 0, 0);
        auto in_box = [&](double margin) {
            return Vec3d{uniform(g, lo.x - margin * ext.x, hi.x + margin * ext.x),
                         uniform(g, lo.y - margin * ext.y, hi.y + margin * ext.y), uniform(g, lo.z, hi.z)};
        };
        CompareStats st;
        for (long n = 0; n < rays_per_dem; ++n) {
            const int kind = int(n % 8);
            Vec3d o, d;
            double t_min = 0, t_max = kInf<double>;
            switch (kind) {
                case 0: {  // from above, aimed into the box
                    o = in_box(0.3);
                    o.z = hi.z + uniform(g, 0.01, 2.0) * size;
                    d = (in_box(0.05) - o) * uniform(g, 0.3, 3.0);
                    break;
                }
                case 1: {  // grazing, from inside the height range
                    o = in_box(0.2);
                    const double phi = uniform(g, 0, kTwoPi);
                    d = {std::cos(phi), std::sin(phi), uniform(g, -0.03, 0.03)};
                    break;
                }
                case 2: {  // from below
                    o = in_box(0.3);
                    o.z = lo.z - uniform(g, 0.01, 2.0) * size;
                    d = in_box(0.05) - o;
                    break;
                }
                case 3: {  // horizontal
                    o = in_box(0.2);
                    const double phi = uniform(g, 0, kTwoPi);
                    d = {std::cos(phi), std::sin(phi), 0.0};
                    break;
                }
                case 4: {  // vertical, half of them exactly through a sample
                    o = in_box(0.02);
                    if (g.next_double() < 0.5) {
                        const Vec3r v = hf.vertex(std::size_t(g.next_double() * double(dm.nx)),
                                                  std::size_t(g.next_double() * double(dm.ny)));
                        if (is_finite(v)) o.x = v.x, o.y = v.y;
                    }
                    o.z = g.next_double() < 0.5 ? hi.z + 1 : lo.z - 1;
                    d = {0, 0, o.z > hi.z ? -1.0 : 1.0};
                    break;
                }
                case 5: {  // inside the box, any direction, a window [t_min, t_max]
                    o = in_box(0.0);
                    d = random_unit(g) * uniform(g, 0.5, 2.0);
                    t_min = uniform(g, 0, 0.2) * size;
                    t_max = t_min + uniform(g, 0, 1.0) * size;
                    break;
                }
                case 6: {  // from far away (10 DEM sizes), nearly vertical or oblique
                    o = in_box(0.0);
                    const Vec3d w = random_unit(g);
                    o = o + Vec3d{w.x, w.y, std::abs(w.z)} * (10 * size);
                    d = in_box(0.0) - o;
                    break;
                }
                default: {  // aimed at a vertex from a random direction
                    const Vec3d v(hf.vertex(std::size_t(g.next_double() * double(dm.nx)),
                                            std::size_t(g.next_double() * double(dm.ny))));
                    if (!is_finite(v)) {
                        o = in_box(0.1);
                        d = random_unit(g);
                        break;
                    }
                    d = random_unit(g);
                    o = v - d * uniform(g, 0.1, 1.0) * size;
                    break;
                }
            }
            compare_ray(hf, tris, make_ray(o, d, t_min, t_max), st);
        }
        INFO("DEM " << dm.nx << " x " << dm.ny << ": " << st.rays << " rays, " << st.hits << " hits, "
                    << st.mismatch_hit << " hit/miss mismatches, " << st.mismatch_t << " t mismatches, "
                    << st.ties << " ties (" << st.bad_tie << " bad), " << st.bad_normal << " normals, "
                    << st.bad_occluded << " occluded");
        CHECK(st.mismatch_hit == 0);
        CHECK(st.mismatch_t == 0);
        CHECK(st.bad_tie == 0);
        CHECK(st.ties * 20 <= st.hits);
        CHECK(st.bad_normal == 0);
        CHECK(st.bad_occluded == 0);
        CHECK(st.hits > st.rays / 5);
        total.rays += st.rays, total.hits += st.hits, total.ties += st.ties;
        total.mismatch_hit += st.mismatch_hit + st.mismatch_t + st.bad_tie + st.bad_normal + st.bad_occluded;
        ++seed;
    }
    std::printf("[heightfield] brute force: %ld rays, %ld hits, %ld exact ties, %ld disagreements\n", total.rays,
                total.hits, total.ties, total.mismatch_hit);
}

namespace {

struct LeakCount {
    long rays = 0, leaks = 0, late = 0, skipped = 0;
};

/// Rays aimed exactly at every vertex, at points along every cell edge and diagonal, from
/// direction d (down or up). Oblique rays are kept where they cross the surface at the target:
/// the segment from 3 cells before to a quarter cell past it stays over the DEM, starts on the
/// ray's side of the surface, is still there a quarter cell before the target and on the other
/// side a quarter cell after it (a ray that only touches a crease at the target may miss it).
/// Every ray kept must hit, no later than a quarter cell past the target.
LeakCount leaks(const HeightField& hf, const Vec3d& d_in, std::uint64_t seed) {
    LeakCount lc;
    RngStream g(seed, 13, 0, 0);
    const Vec3d d = normalize(d_in);
    const bool vertical = d.x == 0 && d.y == 0;
    const std::size_t nx = hf.samples_x(), ny = hf.samples_y();
    const Vec3d cell = abs(Vec3d(hf.vertex(1, 1)) - Vec3d(hf.vertex(0, 0)));
    const double csize = std::max(cell.x, cell.y);
    const Bbox3<Real> b = hf.bounds();
    auto shoot = [&](const Vec3d& target, bool border) {
        if (border && !vertical) return;  // an oblique ray may pass an ulp outside the edge
        const double s = vertical ? (double(b.hi.z) - double(b.lo.z)) + 1.0 : 3.0 * csize;
        const double q = 0.25 * csize;
        const Vec3d o = target - d * s;
        if (!vertical) {
            // side of the surface (+1 above, -1 below, 0 outside) at o + d t, with a margin
            auto side = [&](double t) {
                const Vec3d p = o + d * t;
                const double zs = surface_height(hf, p.x, p.y);
                if (std::isnan(zs)) return 0;
                return p.z > zs + 1e-3 * q ? 1 : (p.z < zs - 1e-3 * q ? -1 : 0);
            };
            const int before = d.z < 0 ? 1 : -1;
            if (side(0) != before || side(s - q) != before || side(s + q) != -before) {
                ++lc.skipped;
                return;
            }
        }
        const Ray r = make_ray(o, d);
        ++lc.rays;
        PrimHit h;
        if (!hf.intersect(r, h)) {
            ++lc.leaks;
            return;
        }
        if (double(h.t) > s + q) ++lc.late;
    };
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) {
            const Vec3d p(hf.vertex(i, j));
            const bool bi = i == 0 || i + 1 == nx, bj = j == 0 || j + 1 == ny;
            shoot(p, bi || bj);  // vertex
            for (const double f : {0.5, g.next_double()}) {
                if (i + 1 < nx) shoot(p + (Vec3d(hf.vertex(i + 1, j)) - p) * f, bj);  // along a row
                if (j + 1 < ny) shoot(p + (Vec3d(hf.vertex(i, j + 1)) - p) * f, bi);  // along a column
                if (i + 1 < nx && j + 1 < ny)
                    shoot(p + (Vec3d(hf.vertex(i + 1, j + 1)) - p) * f, false);  // the diagonal
            }
        }
    return lc;
}

}  // namespace

TEST_CASE("height field: rays at vertices, along edges and diagonals never leak", "[geometry][heightfield][robust]") {
    struct Case {
        Vec2d corner;
        double dx, dy, relief, noise;
    };
    const Case cases[] = {
        {{0, 0}, 1.0, -1.0, 1.0, 0.8},
        {{-3.3, 2.1}, 0.1, -0.13, 0.2, 0.05},
        {{1000.3, -2000.7}, 0.25, 0.25, 0.0, 0.0},       // flat, positive dy, 1 km off the origin
        {{-1500.0, 1500.0}, 30.0, -30.0, 60.0, 20.0},    // a re-centred 30 m UTM tile
        {{12.5, -7.25}, -0.5, -0.5, 1.5, 1.0},           // negative dx
    };
    const Vec3d dirs[] = {{0, 0, -1}, {0, 0, 1}, {0.3, -0.2, -1}, {1, 0.3, -0.5}, {-0.7, 0.7, -0.2},
                          {0.6, -0.8, -0.08}, {-0.2, 0.4, 1}, {0.9, 0.1, 0.3}};
    LeakCount total;
    std::uint64_t seed = 5;
    for (const Case& c : cases) {
        const std::size_t nx = 41, ny = 33;
        const std::vector<float> h = rough_heights(nx, ny, c.relief, c.noise, 0.0, false, seed++);
        const HeightField hf(c.corner, c.dx, c.dy, nx, ny, h);
        for (const Vec3d& d : dirs) {
            const LeakCount lc = leaks(hf, d, seed);
            INFO("grid at (" << c.corner.x << ", " << c.corner.y << ") spacing " << c.dx << ", dir (" << d.x << ", "
                             << d.y << ", " << d.z << "): " << lc.leaks << " leaks, " << lc.late << " late of "
                             << lc.rays << " (" << lc.skipped << " skipped)");
            CHECK(lc.leaks == 0);
            CHECK(lc.late == 0);
            CHECK(lc.rays > 1000);
            total.rays += lc.rays, total.leaks += lc.leaks, total.late += lc.late;
        }
    }
    std::printf("[heightfield] watertight: %ld leaks, %ld late hits in %ld rays\n", total.leaks, total.late,
                total.rays);
}

TEST_CASE("height field: rays leaving a hit through offset_ray_origin never re-hit its triangle",
          "[geometry][heightfield][robust]") {
    struct Case {
        Vec2d corner;
        double dx, dy, relief, noise;
    };
    const Case cases[] = {{{-20, 15}, 1.0, -1.0, 3.0, 2.0}, {{1000.5, -3000.25}, 0.1, 0.1, 0.05, 0.05},
                          {{-3000, 3000}, 30.0, -30.0, 100.0, 40.0}};
    long rays = 0, rehits = 0;
    std::uint64_t seed = 40;
    for (const Case& c : cases) {
        const std::size_t nx = 40, ny = 30;
        const HeightField hf(c.corner, c.dx, c.dy, nx, ny, rough_heights(nx, ny, c.relief, c.noise, 0.02, false, seed));
        RngStream g(seed++, 20, 0, 0);
        const Bbox3<Real> b = hf.bounds();
        for (int n = 0; n < 4000; ++n) {
            const Vec3d o{uniform(g, b.lo.x, b.hi.x), uniform(g, b.lo.y, b.hi.y), double(b.hi.z) + 10 * c.dx};
            const Ray r = make_ray(o, Vec3d{uniform(g, -0.5, 0.5), uniform(g, -0.5, 0.5), -1});
            PrimHit hit;
            if (!hf.intersect(r, hit)) continue;
            const HeightField::CellHit from = HeightField::cell_of(hit);
            const SurfaceRecord s = hf.surface(r, hit);
            for (int k = 0; k < 8; ++k) {
                const Vec3d w = random_dir_side(g, Vec3d(s.ng), k < 4 ? 1.0 : -1.0);  // both sides
                const Ray r2{offset_ray_origin(s.p, s.p_error, s.ng, Vec3r(w)), Vec3r(w)};
                PrimHit h2;
                ++rays;
                if (!hf.intersect(r2, h2)) continue;
                const HeightField::CellHit to = HeightField::cell_of(h2);
                rehits += to.i == from.i && to.j == from.j && to.k == from.k;
            }
        }
    }
    std::printf("[heightfield] secondary rays: %ld re-hits of the triangle left in %ld rays\n", rehits, rays);
    CHECK(rays > 50000);
    CHECK(rehits == 0);
}

TEST_CASE("height field: degenerate rays miss", "[geometry][heightfield]") {
    const HeightField hf({0, 0}, 1.0, -1.0, 4, 4, std::vector<float>(16, 0.5f));
    const Real nan = std::numeric_limits<Real>::quiet_NaN();
    const Ray rays[] = {
        {{1.5f, -1.5f, 3}, {0, 0, 0}},             // zero direction
        {{1.5f, -1.5f, 3}, {0, nan, -1}},          // NaN direction
        {{nan, -1.5f, 3}, {0, 0, -1}},             // NaN origin
        {{1.5f, -1.5f, 3}, {0, 0, -1}, 3, 2},      // empty window
        {{1.5f, -1.5f, 3}, {0, 0, -1}, 0, 2},      // ends above the surface
        {{1.5f, -1.5f, 3}, {0, 0, 1}},             // away from it
        {{1.5f, -1.5f, 0.5f}, {1, 0, 0}},          // in the plane of a flat DEM
        {{10.5f, -1.5f, 3}, {0, 0, -1}},           // beside it
    };
    for (const Ray& r : rays) {
        PrimHit h;
        h.t = 42;
        CHECK_FALSE(hf.intersect(r, h));
        CHECK(h.t == 42);
        CHECK_FALSE(hf.occluded(r));
    }
    PrimHit h;
    CHECK(hf.intersect(Ray{{1.5f, -1.5f, 3}, {0, 0, -1}, 0, 2.6f}, h));
    CHECK(h.t == Approx(2.5));
}

TEST_CASE("height field: a flat DEM's hits have ng = +z and the documented (u, v); holes let rays through",
          "[geometry][heightfield]") {
    for (const double dy : {-0.25, 0.25}) {
        const std::size_t nx = 9, ny = 7;
        const double dx = 0.5, x0 = 10.0, y0 = -3.0;
        std::vector<float> h(nx * ny, 2.5f);
        h[3 * nx + 4] = kNaN;  // sample (4, 3): cells (3..4, 2..3) are holes
        const HeightField hf({x0, y0}, dx, dy, nx, ny, h, 2.0, 3, 1.0);  // z = 1 + 2 * 2.5 = 6
        CHECK(hf.vertex(0, 0) == Vec3r(Vec3d{x0 + 0.25, y0 + 0.5 * dy, 6.0}));
        CHECK(hf.vertex(8, 6) == Vec3r(Vec3d{x0 + 8.5 * dx, y0 + 6.5 * dy, 6.0}));
        // every sample centre that only touches full cells: uv = ((i + 0.5) / nx, (j + 0.5) / ny)
        for (std::size_t j = 0; j < ny; ++j)
            for (std::size_t i = 0; i < nx; ++i) {
                if (i >= 3 && i <= 5 && j >= 2 && j <= 4) continue;
                const Vec3d v(hf.vertex(i, j));
                const Ray r = make_ray(v + Vec3d{0, 0, 5}, {0, 0, -1});
                PrimHit hit;
                REQUIRE(hf.intersect(r, hit));
                const SurfaceRecord s = hf.surface(r, hit);
                CHECK(s.ng == Vec3r(0, 0, 1));
                CHECK(s.ns == Vec3r(0, 0, 1));
                CHECK(s.uv.x == Approx((double(i) + 0.5) / double(nx)).margin(1e-6));
                CHECK(s.uv.y == Approx((double(j) + 0.5) / double(ny)).margin(1e-6));
                CHECK(s.material == 3u);
                CHECK(double(hit.t) == Approx(5.0).epsilon(1e-6));
            }
        RngStream g(9, 14, 0, 0);
        long holes = 0;
        for (int n = 0; n < 2000; ++n) {
            const double fx = uniform(g, 0, double(nx - 1)), fy = uniform(g, 0, double(ny - 1));
            const double x = x0 + (fx + 0.5) * dx, y = y0 + (fy + 0.5) * dy;
            const Ray r = make_ray({x, y, 7.0}, {0.01, -0.02, -1});
            PrimHit hit;
            const double hx = x + 0.01, hy = y - 0.02;  // where it meets z = 6
            const double gx = (hx - x0) / dx - 0.5, gy = (hy - y0) / dy - 0.5;  // sample coordinates
            const bool in = gx > 1e-4 && gx < double(nx - 1) - 1e-4 && gy > 1e-4 && gy < double(ny - 1) - 1e-4;
            const bool hole = gx > 3 - 1e-4 && gx < 5 + 1e-4 && gy > 2 - 1e-4 && gy < 4 + 1e-4;
            const bool got = hf.intersect(r, hit);
            if (!in) continue;
            if (hole) {
                if (gx > 3 + 1e-4 && gx < 5 - 1e-4 && gy > 2 + 1e-4 && gy < 4 - 1e-4) {
                    CHECK_FALSE(got);
                    CHECK_FALSE(hf.occluded(r));
                    ++holes;
                }
                continue;
            }
            REQUIRE(got);
            const SurfaceRecord s = hf.surface(r, hit);
            CHECK(s.ng == Vec3r(0, 0, 1));
            CHECK(std::abs(double(s.p.z) - 6.0) <= double(s.p_error.z));
            CHECK(std::abs(double(s.p.x) - hx) < 1e-5);
            CHECK(std::abs(double(s.p.y) - hy) < 1e-5);
            CHECK(s.uv.x == Approx((hx - x0) / (double(nx) * dx)).margin(1e-6));
            CHECK(s.uv.y == Approx((hy - y0) / (double(ny) * dy)).margin(1e-6));
            CHECK(s.uv.x >= 0.5 / double(nx) - 1e-6);
            CHECK(s.uv.x <= 1 - 0.5 / double(nx) + 1e-6);
            CHECK(Vec3d(s.dpdu).x == Approx(double(nx) * dx));
            CHECK(s.dpdu.y == 0);
            CHECK(s.dpdu.z == 0);
            CHECK(Vec3d(s.dpdv).y == Approx(double(ny) * dy));
            CHECK(s.dpdv.x == 0);
            CHECK(s.dpdv.z == 0);
            const HeightField::CellHit c = HeightField::cell_of(hit);
            CHECK(c.i == std::size_t(gx));
            CHECK(c.j == std::size_t(gy));
            const double cfx = gx - double(c.i), cfy = gy - double(c.j);
            if (std::abs(cfx - cfy) > 1e-4) CHECK(c.k == (cfx > cfy ? 0 : 1));  // the a-c diagonal
        }
        CHECK(holes > 50);
    }
}

TEST_CASE("height field: shading normals from central differences; a tilted plane's are its normal",
          "[geometry][heightfield]") {
    const std::size_t nx = 12, ny = 10;
    const double dx = 0.5, dy = -0.25, x0 = -3, y0 = 1.25, a = 0.25, bslope = -0.125;
    std::vector<float> h(nx * ny);
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i)
            h[j * nx + i] = float(a * (x0 + (double(i) + 0.5) * dx) + bslope * (y0 + (double(j) + 0.5) * dy));
    HeightField hf({x0, y0}, dx, dy, nx, ny, h);
    CHECK_FALSE(hf.smooth_normals());  // the default: ns = ng
    hf.set_smooth_normals(true);
    const Vec3d n = normalize(Vec3d{-a, -bslope, 1});
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i) CHECK(length(hf.sample_normal(i, j) - n) < 1e-12);
    RngStream g(4, 15, 0, 0);
    for (int k = 0; k < 500; ++k) {
        const Vec3d target{x0 + uniform(g, 0.6, double(nx) - 0.6) * dx, y0 + uniform(g, 0.6, double(ny) - 0.6) * dy, 0};
        const Vec3d d = random_dir_side(g, {0, 0, 1}, -1);
        const Ray r = make_ray(target - d * 20.0 + Vec3d{0, 0, a * target.x + bslope * target.y}, d);
        PrimHit hit;
        REQUIRE(hf.intersect(r, hit));
        const SurfaceRecord s = hf.surface(r, hit);
        CHECK(length(Vec3d(s.ng) - n) < 1e-6);
        CHECK(length(Vec3d(s.ns) - n) < 1e-6);
        CHECK(std::abs(dot(Vec3d(s.dpdu), n)) < 1e-5);
        CHECK(std::abs(dot(Vec3d(s.dpdv), n)) < 1e-5);
        // the point lies on the plane within its error bound
        const Vec3d p(s.p);
        CHECK(std::abs(p.z - (a * p.x + bslope * p.y)) <= 2 * double(s.p_error.z) + 1e-6);
    }
    // a ridge: the sample on it has an upward normal; next to nodata the difference is one-sided
    std::vector<float> r(5 * 3, 0.0f);
    r[1 * 5 + 2] = 1.0f;  // sample (2, 1)
    r[1 * 5 + 4] = kNaN;
    const HeightField ridge({0, 0}, 1.0, -1.0, 5, 3, r);
    CHECK(length(ridge.sample_normal(2, 1) - Vec3d{0, 0, 1}) < 1e-12);  // symmetric: flat
    CHECK(length(ridge.sample_normal(3, 1) - normalize(Vec3d{1, 0, 1})) < 1e-12);  // only (2, 1) to (3, 1)
    CHECK(length(ridge.sample_normal(1, 1) - normalize(Vec3d{-0.5, 0, 1})) < 1e-12);  // central
}

TEST_CASE("height field: the area of a tilted plane is the analytic one to 1e-9; holes are skipped",
          "[geometry][heightfield]") {
    // every coordinate and height exact in float: x_i = -8 + (i + 0.5) 0.5, y_j = 6 - (j + 0.5) 0.25
    const std::size_t nx = 301, ny = 213;
    const double dx = 0.5, dy = -0.25, x0 = -8, y0 = 6, a = 0.25, b = -0.125, vs = 2.0;
    std::vector<float> h(nx * ny);
    for (std::size_t j = 0; j < ny; ++j)
        for (std::size_t i = 0; i < nx; ++i)
            h[j * nx + i] = float((a * (x0 + (double(i) + 0.5) * dx) + b * (y0 + (double(j) + 0.5) * dy)) / vs);
    const double cell = dx * std::abs(dy) * std::sqrt(1 + a * a + b * b);
    const double expected = double((nx - 1) * (ny - 1)) * cell;
    const HeightField hf({x0, y0}, dx, dy, nx, ny, h, vs);
    INFO("area " << hf.area() << " expected " << expected);
    CHECK(std::abs(hf.area() - expected) <= 1e-9 * expected);
    h[50 * nx + 70] = kNaN;  // an interior sample: its 4 cells go
    h[0] = kNaN;             // a corner sample: 1 cell
    const HeightField holed({x0, y0}, dx, dy, nx, ny, h, vs);
    const double expected2 = double((nx - 1) * (ny - 1) - 5) * cell;
    CHECK(std::abs(holed.area() - expected2) <= 1e-9 * expected2);
}

TEST_CASE("height field: degenerate input is refused with a message", "[geometry][heightfield]") {
    auto has = [](const char* msg, const char* word) { return msg && std::strstr(msg, word); };
    const std::vector<float> h4(4, 1.0f), h6(6, 1.0f);
    CHECK(HeightField::invalid({0, 0}, 1, -1, 2, 2, h4) == nullptr);
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 1, 4, h4), "at least 2 x 2"));
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 4, 1, h4), "at least 2 x 2"));
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 3, h4), "nx * ny"));
    CHECK(has(HeightField::invalid({0, 0}, 0, -1, 2, 2, h4), "zero spacing"));
    CHECK(has(HeightField::invalid({0, 0}, 1, 0, 2, 2, h4), "zero spacing"));
    CHECK(has(HeightField::invalid({0, 0}, std::nan(""), -1, 2, 2, h4), "non-finite spacing"));
    CHECK(has(HeightField::invalid({0, 0}, 1, kInf<double>, 2, 2, h4), "non-finite spacing"));
    CHECK(has(HeightField::invalid({kInf<double>, 0}, 1, -1, 2, 2, h4), "non-finite corner"));
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 2, h4, 0.0), "zero vertical scale"));
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 2, h4, std::nan("")), "non-finite vertical"));
    const std::vector<float> nan4(4, kNaN);
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 2, nan4), "every height is nodata"));
    std::vector<float> checker = h6;  // 3 x 2: each of the two cells has a NaN corner
    checker[1] = kNaN;
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 3, 2, checker), "every cell touches"));
    std::vector<float> inf4 = h4;
    inf4[2] = kInf<float>;
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 2, inf4), "infinite height"));
    CHECK(has(HeightField::invalid({0, 0}, 1, -1, 2, 2, h4, 1e39), "out of float range"));
    if constexpr (sizeof(Real) == 4)  // 1 cm spacing 4.6e6 m from the origin: float ulp 0.5 m
        CHECK(has(HeightField::invalid({500000, 4.6e6}, 0.01, -0.01, 2, 2, h4), "re-centre"));
    CHECK_THROWS_AS(HeightField({0, 0}, 1, -1, 2, 3, h4), std::invalid_argument);
}

namespace {

/// Mean hierarchy nodes tested per nadir ray (and the other counts) over an n x n rough DEM.
struct NadirCost {
    double nodes = 0, entered = 0, cells = 0, triangles = 0, hit_fraction = 0;
    double bytes_per_cell = 0;
};
NadirCost nadir_cost(std::size_t n, int rays, std::uint64_t seed) {
    const std::vector<float> h = rough_heights(n, n, 20.0, 10.0, 0.0, false, seed);
    const HeightField hf({-0.5 * double(n), 0.5 * double(n)}, 1.0, -1.0, n, n, h);
    RngStream g(seed, 16, 0, 0);
    HeightField::TraversalCounts c;
    long hits = 0;
    for (int k = 0; k < rays; ++k) {
        const Vec3d o{uniform(g, -0.5, 0.5) * double(n - 1), uniform(g, -0.5, 0.5) * double(n - 1), 100.0};
        PrimHit hit;
        hits += hf.intersect(make_ray(o, {0, 0, -1}), hit, c);
    }
    NadirCost r;
    r.nodes = double(c.nodes) / rays;
    r.entered = double(c.entered) / rays;
    r.cells = double(c.cells) / rays;
    r.triangles = double(c.triangles) / rays;
    r.hit_fraction = double(hits) / rays;
    r.bytes_per_cell = double(hf.memory_bytes()) / double((n - 1) * (n - 1));
    return r;
}

}  // namespace

TEST_CASE("height field: at most 8 bytes per cell with the hierarchy (1024 x 1024)", "[geometry][heightfield]") {
    const std::size_t n = 1024;
    const std::vector<float> h = rough_heights(n, n, 20.0, 10.0, 0.001, true, 3);
    const HeightField hf({0, 0}, 1.0, -1.0, n, n, h);
    const double per_cell = double(hf.memory_bytes()) / double((n - 1) * (n - 1));
    std::printf("[heightfield] 1024 x 1024: %zu bytes, %.3f bytes per cell (root level %d)\n", hf.memory_bytes(),
                per_cell, hf.levels());
    CHECK(per_cell <= 8.0);
    CHECK(per_cell >= 4.0);
}

TEST_CASE("height field: nodes visited per nadir ray are few and grow slowly with the grid",
          "[geometry][heightfield]") {
    // entered: blocks whose children were tested (one per level on the way down); tested: the
    // slab tests of blocks and cells (up to 4 children per entered block, and the root)
    const std::size_t sizes[] = {256, 512, 1024, 2048};
    NadirCost cost[4];
    for (int s = 0; s < 4; ++s) {
        const NadirCost c = nadir_cost(sizes[s], 20000, 21);
        cost[s] = c;
        std::printf("[heightfield] %4zu^2 rough DEM, nadir: %.1f blocks entered, %.1f slab tests, %.2f cells, "
                    "%.2f triangles per ray (%.3f hit)\n",
                    sizes[s], c.entered, c.nodes, c.cells, c.triangles, c.hit_fraction);
        CHECK(c.hit_fraction == 1.0);
        CHECK(c.cells < 1.2);
    }
    CHECK(cost[2].nodes < 60);  // 1024^2
    CHECK(cost[3].nodes / cost[0].nodes < 2.0);
    CHECK(cost[3].entered / cost[0].entered < 2.0);
}

TEST_CASE("height field: a UTM-sized raster, re-centred in double by the caller", "[geometry][heightfield]") {
    // GDAL geotransform (500000, 30, 0, 4600000, 0, -30): 200 x 150 samples, heights ~1500 m
    const double gx0 = 500000.0, gy0 = 4.6e6, gdx = 30.0, gdy = -30.0;
    const std::size_t nx = 200, ny = 150;
    std::vector<float> h = rough_heights(nx, ny, 80.0, 15.0, 0.0, false, 31);
    for (float& v : h) v += 1500.0f;
    // the caller's origin: the raster's centre, subtracted in double before anything is Real
    const double ox = gx0 + 0.5 * double(nx) * gdx, oy = gy0 + 0.5 * double(ny) * gdy;
    const HeightField hf({gx0 - ox, gy0 - oy}, gdx, gdy, nx, ny, h);
    // vertex (i, j) + origin is the pixel centre to the float rounding of the local coordinate
    for (std::size_t j = 0; j < ny; j += 7)
        for (std::size_t i = 0; i < nx; i += 11) {
            const Vec3d v(hf.vertex(i, j));
            CHECK(std::abs(v.x + ox - (gx0 + (double(i) + 0.5) * gdx)) < 1e-3);
            CHECK(std::abs(v.y + oy - (gy0 + (double(j) + 0.5) * gdy)) < 1e-3);
        }
    // nadir rays at world points: the hit, moved back to world coordinates, is where it should be
    RngStream g(6, 17, 0, 0);
    double worst = 0;
    for (int k = 0; k < 2000; ++k) {
        const double wx = gx0 + uniform(g, 0.5, double(nx) - 0.5) * gdx, wy = gy0 + uniform(g, 0.5, double(ny) - 0.5) * gdy;
        const Ray r = make_ray({wx - ox, wy - oy, 3000.0}, {0, 0, -1});
        PrimHit hit;
        REQUIRE(hf.intersect(r, hit));
        const SurfaceRecord s = hf.surface(r, hit);
        const double ex = double(s.p.x) + ox - wx, ey = double(s.p.y) + oy - wy;
        const double ez = double(s.p.z) - surface_height(hf, double(r.org.x), double(r.org.y));
        worst = std::max({worst, std::abs(ex), std::abs(ey)});
        CHECK(std::abs(ez) < 1e-3);
        CHECK(s.ng.z > 0);
    }
    std::printf("[heightfield] UTM tile re-centred: largest horizontal hit error %.2g m\n", worst);
    CHECK(worst < 1e-3);
    if constexpr (sizeof(Real) == 4) {
        // without the re-centring the vertices happen to be exact (multiples of 15 m below 2^23),
        // but every ray origin and hit point is rounded to float's 0.5 m at a northing of 4.6e6
        const HeightField raw({gx0, gy0}, gdx, gdy, nx, ny, h);
        double raw_worst = 0;
        for (int k = 0; k < 2000; ++k) {
            const double wx = gx0 + uniform(g, 0.5, double(nx) - 0.5) * gdx, wy = gy0 + uniform(g, 0.5, double(ny) - 0.5) * gdy;
            const Ray r = make_ray({wx, wy, 3000.0}, {0, 0, -1});
            PrimHit hit;
            REQUIRE(raw.intersect(r, hit));
            const SurfaceRecord s = raw.surface(r, hit);
            raw_worst = std::max({raw_worst, std::abs(double(s.p.x) - wx), std::abs(double(s.p.y) - wy)});
        }
        std::printf("[heightfield] the same tile not re-centred: hit points off by up to %.2g m\n", raw_worst);
        CHECK(raw_worst > 0.1);
    }
}

namespace {

/// Fractal terrain (fBm of bilinear value noise): octaves of wavelength n / 2^o cells and
/// amplitude relief (2^-o)^0.8, plus white noise of amplitude `noise`; heights in metres.
std::vector<float> fbm_heights(std::size_t n, double relief, double noise, std::uint64_t seed) {
    RngStream g(seed, 19, 0, 0);
    std::vector<double> h(n * n, 0.0);
    for (int o = 1; (n >> o) >= 2; ++o) {
        const std::size_t cells = std::size_t(1) << o, m = cells + 1;  // lattice of m x m values
        std::vector<double> lat(m * m);
        for (double& v : lat) v = 2 * g.next_double() - 1;
        const double amp = relief * std::pow(0.5, 0.8 * o), scale = double(cells) / double(n);
        for (std::size_t j = 0; j < n; ++j) {
            const double fy = double(j) * scale;
            const std::size_t ly = std::min(std::size_t(fy), cells - 1);
            const double wy = fy - double(ly);
            for (std::size_t i = 0; i < n; ++i) {
                const double fx = double(i) * scale;
                const std::size_t lx = std::min(std::size_t(fx), cells - 1);
                const double wx = fx - double(lx);
                const double* l0 = &lat[ly * m + lx];
                const double* l1 = l0 + m;
                h[j * n + i] += amp * ((l0[0] * (1 - wx) + l0[1] * wx) * (1 - wy) + (l1[0] * (1 - wx) + l1[1] * wx) * wy);
            }
        }
    }
    std::vector<float> out(n * n);
    for (std::size_t k = 0; k < n * n; ++k) out[k] = float(h[k] + noise * (2 * g.next_double() - 1));
    return out;
}

struct BenchRays {
    std::vector<Ray> nadir, above, secondary;
};

/// Nadir rays at random points; "from above": from random points 100 m over the DEM towards
/// random points of its footprint at its lowest height; "from the surface": cosine-distributed
/// about ng from the nadir rays' hits (offset origins).
template <class Closest>
BenchRays bench_rays(const Bbox3<Real>& b, std::size_t m, Closest&& closest) {
    RngStream g(2, 18, 0, 0);
    BenchRays rs;
    rs.nadir.resize(m);
    rs.above.resize(m);
    for (Ray& r : rs.nadir)
        r = make_ray({uniform(g, b.lo.x, b.hi.x), uniform(g, b.lo.y, b.hi.y), double(b.hi.z) + 100}, {0, 0, -1});
    for (Ray& r : rs.above) {
        const Vec3d o{uniform(g, b.lo.x, b.hi.x), uniform(g, b.lo.y, b.hi.y), double(b.hi.z) + 100};
        const Vec3d target{uniform(g, b.lo.x, b.hi.x), uniform(g, b.lo.y, b.hi.y), double(b.lo.z)};
        r = make_ray(o, target - o);
    }
    for (const Ray& r : rs.nadir) {
        SurfaceRecord s;
        if (!closest(r, s)) continue;
        const Frame<Real> f = Frame<Real>::from_normal(s.ng);
        const Vec3r w = f.to_world(Vec3r(sample_cosine_hemisphere(g.next_double(), g.next_double())));
        rs.secondary.push_back(Ray{offset_ray_origin(s.p, s.p_error, s.ng, w), w});
    }
    return rs;
}

/// Mrays/s of query over the rays (best of `reps` passes) and the hit count of one pass.
template <class Query>
double rate(const std::vector<Ray>& rays, int reps, Query&& query, long& hits) {
    using clock = std::chrono::steady_clock;
    double best = 0;
    for (int rep = 0; rep < reps; ++rep) {
        long h = 0;
        const auto t0 = clock::now();
        for (const Ray& r : rays) h += query(r);
        const double s = std::chrono::duration<double>(clock::now() - t0).count();
        best = std::max(best, double(rays.size()) / s * 1e-6);
        hits = h;
    }
    return best;
}

}  // namespace

TEST_CASE("height field: rays per second over 4096 x 4096 DEMs (benchmark)", "[.bench][heightfield]") {
    using clock = std::chrono::steady_clock;
    const std::size_t n = 4096, m = 250000;
    const char* names[] = {"flat", "fractal terrain", "white-noise rough"};
    for (int kind = 0; kind < 3; ++kind) {
        // 10 m cells over 41 km; fractal: ~1 km of relief, 1 m of noise per sample; white-noise:
        // +-300 m of 17-cell waves and +-30 m of noise per 10 m cell (the worst case)
        const std::vector<float> h = kind == 0 ? std::vector<float>(n * n, 0.0f)
                                   : kind == 1 ? fbm_heights(n, 1500.0, 1.0, 8)
                                               : rough_heights(n, n, 200.0, 30.0, 0.0, false, 8);
        const auto t0 = clock::now();
        const HeightField hf({-0.5 * double(n) * 10, 0.5 * double(n) * 10}, 10.0, -10.0, n, n, h);
        const double build = std::chrono::duration<double>(clock::now() - t0).count();
        const BenchRays rs = bench_rays(hf.bounds(), m, [&](const Ray& r, SurfaceRecord& s) {
            PrimHit hit;
            if (!hf.intersect(r, hit)) return false;
            s = hf.surface(r, hit);
            return true;
        });
        std::printf("[heightfield] %s 4096^2: build %.0f ms, %.2f bytes/cell, z in [%.0f, %.0f] m\n", names[kind],
                    build * 1e3, double(hf.memory_bytes()) / double((n - 1) * (n - 1)), double(hf.bounds().lo.z),
                    double(hf.bounds().hi.z));
        for (const auto* set : {&rs.nadir, &rs.above, &rs.secondary}) {
            HeightField::TraversalCounts c;
            for (std::size_t k = 0; k < std::min<std::size_t>(20000, set->size()); ++k) {
                PrimHit hit;
                hf.intersect((*set)[k], hit, c);
            }
            long hits = 0, occ = 0;
            const double closest = rate(*set, 2, [&](const Ray& r) { PrimHit hit; return hf.intersect(r, hit); }, hits);
            const double any = rate(*set, 2, [&](const Ray& r) { return hf.occluded(r); }, occ);
            std::printf("[heightfield]   %-12s %.2f Mrays/s closest, %.2f Mrays/s any-hit; %.1f nodes tested, "
                        "%.1f entered, %.2f cells per ray; %.0f%% hit\n",
                        set == &rs.nadir ? "nadir" : set == &rs.above ? "from above" : "from surface", closest, any,
                        double(c.nodes) / double(c.rays), double(c.entered) / double(c.rays),
                        double(c.cells) / double(c.rays), 100.0 * double(hits) / double(set->size()));
            CHECK(occ == hits);
        }
    }
}

#ifndef ARARAT_TRACE_DOUBLE
TEST_CASE("height field: rays per second against a BVH over the same triangles (benchmark)",
          "[.bench][heightfield]") {
    using clock = std::chrono::steady_clock;
    const std::size_t n = 1024, m = 200000;
    const std::vector<float> h = fbm_heights(n, 400.0, 1.0, 9);
    const HeightField hf({-0.5 * double(n) * 10, 0.5 * double(n) * 10}, 10.0, -10.0, n, n, h);
    std::vector<Triangle> tris;
    std::vector<Bbox3<Real>> boxes;
    for (std::size_t j = 0; j + 1 < n; ++j)
        for (std::size_t i = 0; i + 1 < n; ++i)
            for (int k = 0; k < 2; ++k) {
                tris.push_back(hf.triangle(i, j, k));
                boxes.push_back(tris.back().bounds());
            }
    const auto t0 = clock::now();
    accel::BvhBuildOptions opt;
    opt.max_leaf_size = 1;
    const accel::Bvh bvh = accel::Bvh::build(boxes, opt);
    const double build = std::chrono::duration<double>(clock::now() - t0).count();
    auto bvh_closest = [&](const Ray& ray, PrimHit& hit) {
        Ray r = ray;
        const Triangle::RayShear sh(r);
        return bvh.intersect(r, [&](std::uint32_t p, Ray& rr) {
            PrimHit hh;
            if (!tris[p].intersect(rr, sh, hh)) return false;
            rr.t_max = hh.t;
            hit = hh;
            return true;
        });
    };
    const BenchRays rs = bench_rays(hf.bounds(), m, [&](const Ray& r, SurfaceRecord& s) {
        PrimHit hit;
        if (!hf.intersect(r, hit)) return false;
        s = hf.surface(r, hit);
        return true;
    });
    std::printf("[heightfield] fractal 1024^2 (%zu triangles): height field %.2f bytes/cell; BVH (scalar leaves "
                "of one triangle) built in %.0f ms, %.1f bytes/cell with the triangles\n",
                tris.size(), double(hf.memory_bytes()) / double((n - 1) * (n - 1)), build * 1e3,
                double(bvh.memory_bytes() + tris.size() * sizeof(Triangle)) / double((n - 1) * (n - 1)));
    for (const auto* set : {&rs.nadir, &rs.above, &rs.secondary}) {
        long h1 = 0, h2 = 0, same = 0;
        const double a = rate(*set, 3, [&](const Ray& r) { PrimHit hit; return hf.intersect(r, hit); }, h1);
        const double b = rate(*set, 3, [&](const Ray& r) { PrimHit hit; return bvh_closest(r, hit); }, h2);
        for (const Ray& r : *set) {
            PrimHit x, y;
            const bool gx = hf.intersect(r, x), gy = bvh_closest(r, y);
            same += gx == gy && (!gx || x.t == y.t);
        }
        std::printf("[heightfield]   %-12s height field %.2f Mrays/s, BVH %.2f Mrays/s (ratio %.2f); same hit and t: "
                    "%ld of %zu\n",
                    set == &rs.nadir ? "nadir" : set == &rs.above ? "from above" : "from surface", a, b, a / b, same,
                    set->size());
        CHECK(same == long(set->size()));
        CHECK(h1 == h2);
    }
}
#endif
