// CGAL adapter: the height-field check of `ararat dem-check` (tools/dem_check.hpp, whose file
// comment says what is compared and how). CGAL stays inside this file: the target links it
// PRIVATE, so its -frounding-math does not reach the library's other users.
#include <CGAL/AABB_traits.h>
#include <CGAL/AABB_tree.h>
#include <CGAL/Constrained_Delaunay_triangulation_2.h>
#include <CGAL/Exact_predicates_exact_constructions_kernel.h>
#include <CGAL/Exact_predicates_inexact_constructions_kernel.h>
#include <CGAL/Exact_rational.h>
#include <CGAL/Interval_nt.h>
#include <CGAL/Number_types/internal/Exact_type_selector.h>
#include <CGAL/Projection_traits_xy_3.h>
#include <CGAL/Simple_cartesian.h>
#include <CGAL/Triangulation_face_base_with_info_2.h>
#include <CGAL/Triangulation_vertex_base_with_info_2.h>
#include <CGAL/intersections.h>
#include <CGAL/squared_distance_3.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iomanip>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "ararat/geometry/height_field.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/tools/dem_check.hpp"

namespace ararat::tools {
namespace {

using K = CGAL::Exact_predicates_inexact_constructions_kernel;  // exact predicates on doubles
using EK = CGAL::Exact_predicates_exact_constructions_kernel;   // exact (lazy) constructions
using IK = CGAL::Simple_cartesian<CGAL::Interval_nt_advanced>;  // intervals (rounding-mode scope)
using XK = CGAL::Simple_cartesian<CGAL::Exact_rational>;        // exact rationals (fallback)
using Gt = CGAL::Projection_traits_xy_3<K>;

/// Where a face of the triangulation lies: in which cell, which of its triangles.
struct FaceInfo {
    std::size_t cell = 0;  ///< j (nx - 1) + i of the cell whose four corners hold the face
    int k = -1;            ///< 0: (a, b, c), 1: (a, c, d), -1: another triangle of the cell
    bool surface = false;  ///< in a non-hole cell (the infinite faces keep false)
};
using Vb = CGAL::Triangulation_vertex_base_with_info_2<std::size_t, Gt>;  // sample index j nx + i
using Fbb = CGAL::Triangulation_face_base_with_info_2<FaceInfo, Gt>;
using Fb = CGAL::Constrained_triangulation_face_base_2<Gt, Fbb>;
using Tds = CGAL::Triangulation_data_structure_2<Vb, Fb>;
// The a-c diagonals never cross each other nor pass through a sample: any intersection would
// be a bug here, and this tag makes CGAL throw on one.
using CDT = CGAL::Constrained_Delaunay_triangulation_2<Gt, Tds, CGAL::No_constraint_intersection_tag>;
using FaceHandle = CDT::Face_handle;
using VertexHandle = CDT::Vertex_handle;

/// AABB primitive: a face of the triangulation, its triangle read from the vertices on demand.
struct FacePrimitive {
    using Id = FaceHandle;
    using Point = K::Point_3;
    using Datum = K::Triangle_3;
    FacePrimitive() = default;
    explicit FacePrimitive(std::vector<FaceHandle>::const_iterator it) : f(*it) {}
    Datum datum() const { return Datum(f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point()); }
    Point reference_point() const { return f->vertex(0)->point(); }
    Id id() const { return f; }
    FaceHandle f;
};
using Tree = CGAL::AABB_tree<CGAL::AABB_traits<K, FacePrimitive>>;

constexpr double kU = 0x1p-53;  // unit roundoff of double

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

HeightField make_field(const DemGrid& g) {
    if (const char* why =
            HeightField::invalid({g.x0, g.y0}, g.dx, g.dy, g.nx, g.ny, g.heights, g.vertical_scale, g.z_offset))
        throw GeometryError(std::string("height field: ") + why);
    return HeightField({g.x0, g.y0}, g.dx, g.dy, g.nx, g.ny, g.heights, g.vertical_scale, 0, g.z_offset);
}

K::Point_3 kpoint(const Vec3r& v) { return {double(v.x), double(v.y), double(v.z)}; }
K::Point_3 kpoint(const Vec3d& v) { return {v.x, v.y, v.z}; }
K::Triangle_3 ktriangle(const Triangle& t) { return {kpoint(t.v0), kpoint(t.v1), kpoint(t.v2)}; }

/// x as a double within 1e-12 relative (the lazy number's interval; refined exactly only when
/// it is wider: the figures it feeds are compared with float tolerances, ~1e-7 relative).
double tight(const EK::FT& x) {
    std::pair<double, double> i = CGAL::to_interval(x);
    if (!(i.second - i.first <= 1e-12 * std::max(std::abs(i.first), std::abs(i.second)))) {
        CGAL::exact(x);
        i = CGAL::to_interval(x);
    }
    return 0.5 * (i.first + i.second);
}

/// A ray's crossing of a face's plane, t = N / D (see Reference::hits), normalised to D > 0:
/// intervals first, the exact values (CGAL's Mpzf, exact for +, -, x of doubles) on demand.
struct Crossing {
    using I = CGAL::Interval_nt<false>;
    using E = CGAL::internal::Exact_ring_selector<double>::Type;
    FaceHandle f;
    I n_i, d_i;          ///< N and D (D made positive)
    std::optional<std::pair<E, E>> ex;
    int d_sign = 0;      ///< the sign of D as computed (0: the ray is parallel to the plane)
    double seg_t = 0;    ///< for d_sign == 0: the t of the segment's near end
    Vec3d o, dir;

    Crossing(FaceHandle face, const Vec3d& org, const Vec3d& d) : f(face), o(org), dir(d) {
        const K::Point_3 &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
        {
            CGAL::Protect_FPU_rounding<true> upward;  // only interval arithmetic in here
            const I e1x = I(b.x()) - a.x(), e1y = I(b.y()) - a.y(), e1z = I(b.z()) - a.z();
            const I e2x = I(c.x()) - a.x(), e2y = I(c.y()) - a.y(), e2z = I(c.z()) - a.z();
            const I nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
            n_i = nx * (I(a.x()) - o.x) + ny * (I(a.y()) - o.y) + nz * (I(a.z()) - o.z);
            d_i = nx * dir.x + ny * dir.y + nz * dir.z;
        }
        if (d_i.inf() > 0) {
            d_sign = 1;
        } else if (d_i.sup() < 0) {
            d_sign = -1;
        } else {
            exact();
            d_sign = CGAL::sign(ex->second);
        }
        if (d_sign < 0) {
            n_i = -n_i;
            d_i = -d_i;
            if (ex) ex->first = -ex->first, ex->second = -ex->second;
        }
    }
    const std::pair<E, E>& exact() {
        if (!ex) {
            const K::Point_3 &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
            const E ax(a.x()), ay(a.y()), az(a.z());
            const E e1x = E(b.x()) - ax, e1y = E(b.y()) - ay, e1z = E(b.z()) - az;
            const E e2x = E(c.x()) - ax, e2y = E(c.y()) - ay, e2z = E(c.z()) - az;
            const E nx = e1y * e2z - e1z * e2y, ny = e1z * e2x - e1x * e2z, nz = e1x * e2y - e1y * e2x;
            E n = nx * (ax - E(o.x)) + ny * (ay - E(o.y)) + nz * (az - E(o.z));
            E dd = nx * E(dir.x) + ny * E(dir.y) + nz * E(dir.z);
            if (d_sign < 0) n = -n, dd = -dd;  // (after the constructor's normalisation)
            ex.emplace(std::move(n), std::move(dd));
        }
        return *ex;
    }
    /// t > 0, i.e. N > 0.
    bool positive() {
        if (n_i.inf() > 0) return true;
        if (n_i.sup() <= 0) return false;
        return CGAL::sign(exact().first) > 0;
    }
    /// sign(t - u.t), exactly: sign(N D' - N' D) (D, D' > 0); with a segment, by the double t.
    int compare(Crossing& u) {
        if (d_sign == 0 || u.d_sign == 0) {
            const double a = t(), b = u.t();
            return a < b ? -1 : a > b ? 1 : 0;
        }
        CGAL::Interval_nt<false> diff;
        {
            CGAL::Protect_FPU_rounding<true> upward;
            diff = n_i * u.d_i - u.n_i * d_i;
        }
        if (diff.inf() > 0) return 1;
        if (diff.sup() < 0) return -1;
        const auto &x = exact(), &y = u.exact();
        return CGAL::sign(x.first * y.second - y.first * x.second);
    }
    bool less(Crossing& u) { return compare(u) < 0; }
    bool equal(Crossing& u) { return compare(u) == 0; }
    /// t as a double, within 1e-12 relative (the interval quotient, or the exact values').
    double t() {
        if (d_sign == 0) return seg_t;
        CGAL::Interval_nt<false> q;
        {
            CGAL::Protect_FPU_rounding<true> upward;
            q = n_i / d_i;
        }
        if (q.sup() - q.inf() <= 1e-12 * std::max(std::abs(q.inf()), std::abs(q.sup()))) return 0.5 * (q.inf() + q.sup());
        const auto& x = exact();
        return CGAL::to_double(x.first) / CGAL::to_double(x.second);
    }
};

/// The triangulation of the reference grid, its surface faces, and the AABB tree over them.
struct Reference {
    const HeightField& hf;
    CDT cdt;
    std::vector<VertexHandle> vertex;  ///< by sample index (null for nodata)
    std::vector<FaceHandle> faces;     ///< the surface faces
    std::optional<Tree> tree;

    explicit Reference(const HeightField& h) : hf(h) {}

    bool in_surface(FaceHandle f) const { return !cdt.is_infinite(f) && f->info().surface; }

    /// Inserts the samples (CGAL's range insertion: spatially sorted, O(N log N); inserted row by
    /// row, every row would see the whole collinear row before it) and the diagonals.
    void triangulate(bool constrain, DemCheckReport& rep) {
        const std::size_t nx = hf.samples_x(), ny = hf.samples_y(), cw = hf.cells_x(), ch = hf.cells_y();
        {
            std::vector<std::pair<K::Point_3, std::size_t>> pts;
            pts.reserve(nx * ny);
            for (std::size_t j = 0; j < ny; ++j)
                for (std::size_t i = 0; i < nx; ++i)
                    if (!std::isnan(hf.height(i, j))) pts.emplace_back(kpoint(hf.vertex(i, j)), j * nx + i);
            cdt.insert(pts.begin(), pts.end());
        }
        vertex.assign(nx * ny, VertexHandle());
        for (const VertexHandle v : cdt.finite_vertex_handles()) {
            vertex[v->info()] = v;
            ++rep.cgal_vertices;
        }
        if (constrain)
            for (std::size_t j = 0; j < ch; ++j)
                for (std::size_t i = 0; i < cw; ++i)
                    if (!hf.is_hole(i, j)) cdt.insert_constraint(vertex[j * nx + i], vertex[(j + 1) * nx + i + 1]);
        // which faces lie in a non-hole cell, and are they the cell's (a, b, c) and (a, c, d)
        std::vector<std::uint8_t> seen(cw * ch, 0);  // bit 0: k = 0 seen, bit 1: k = 1, bit 2: other
        for (const FaceHandle f : cdt.finite_face_handles()) {
            ++rep.cgal_faces;
            std::size_t is[3], js[3];
            for (int n = 0; n < 3; ++n) is[n] = f->vertex(n)->info() % nx, js[n] = f->vertex(n)->info() / nx;
            const std::size_t i0 = std::min({is[0], is[1], is[2]}), j0 = std::min({js[0], js[1], js[2]});
            if (std::max({is[0], is[1], is[2]}) - i0 > 1 || std::max({js[0], js[1], js[2]}) - j0 > 1) continue;
            if (hf.is_hole(i0, j0)) continue;
            unsigned corners = 0;  // bit 0: a (i0, j0), 1: b (i0+1, j0), 2: c (i0+1, j0+1), 3: d (i0, j0+1)
            for (int n = 0; n < 3; ++n) {
                const std::size_t di = is[n] - i0, dj = js[n] - j0;
                corners |= 1u << (dj == 0 ? di : 3 - di);
            }
            FaceInfo& fi = f->info();
            fi.surface = true;
            fi.cell = j0 * cw + i0;
            fi.k = corners == 0b0111u ? 0 : corners == 0b1101u ? 1 : -1;
            seen[fi.cell] |= std::uint8_t(fi.k == 0 ? 1 : fi.k == 1 ? 2 : 4);
            faces.push_back(f);
        }
        rep.cgal_surface_faces = faces.size();
        for (std::size_t j = 0; j < ch; ++j)
            for (std::size_t i = 0; i < cw; ++i)
                if (!hf.is_hole(i, j) && seen[j * cw + i] != 3) ++rep.triangulation_mismatches;
    }

    /// The surface's area: each face's exact area (the root of CGAL's squared area) enclosed by intervals, summed (Neumaier).
    /// Returns the sum; `rel_uncertainty` bounds its relative error.
    double area(double& rel_uncertainty) const {
        std::vector<std::pair<double, double>> sq(faces.size());
        {
            CGAL::Protect_FPU_rounding<true> upward;  // Interval_nt_advanced needs it; nothing else here
            for (std::size_t n = 0; n < faces.size(); ++n) {
                IK::Point_3 p[3];
                for (int m = 0; m < 3; ++m) {
                    const K::Point_3& q = faces[n]->vertex(m)->point();
                    p[m] = IK::Point_3(q.x(), q.y(), q.z());
                }
                const IK::FT s = IK::Compute_squared_area_3()(p[0], p[1], p[2]);
                sq[n] = {s.inf(), s.sup()};
            }
        }
        double sum = 0, comp = 0, half_widths = 0;
        for (std::size_t n = 0; n < faces.size(); ++n) {
            std::pair<double, double> s = sq[n];
            if (!(s.first > 0) || s.second - s.first > 1e-12 * s.first) {  // wide: exactly
                XK::Point_3 p[3];
                for (int m = 0; m < 3; ++m) {
                    const K::Point_3& q = faces[n]->vertex(m)->point();
                    p[m] = XK::Point_3(q.x(), q.y(), q.z());
                }
                s = CGAL::to_interval(XK::Compute_squared_area_3()(p[0], p[1], p[2]));
            }
            // sqrt is correctly rounded: one step outwards encloses the exact root
            const double lo = std::nextafter(std::sqrt(std::max(s.first, 0.0)), 0.0);
            const double hi = std::nextafter(std::sqrt(s.second), kInf<double>);
            const double a = 0.5 * (lo + hi);
            half_widths += 0.5 * (hi - lo);
            const double t = sum + a;  // Neumaier's compensated sum
            comp += std::abs(sum) >= std::abs(a) ? (sum - t) + a : (a - t) + sum;
            sum = t;
        }
        sum += comp;
        // positive terms: the compensated sum is within 2u (1 + n u) of the exact sum of the a's
        rel_uncertainty = sum > 0 ? half_widths * 1.01 / sum + 2 * kU * (1 + double(faces.size()) * kU) : 0.0;
        return sum;
    }

    void build_tree() {
        tree.emplace(faces.cbegin(), faces.cend());
        tree->build();
    }

    /// One of CGAL's intersections of a ray: a point (t > 0) and every face that holds it.
    struct Hit {
        bool in_plane = false;  ///< a segment: the ray lies in a face's plane (t: its near end)
        bool marginal = false;  ///< the ray's origin is near one of the faces (near_plane)
        double t = 0;           ///< the exact t, rounded to double
        Vec3d p;                ///< o + t d in double (a few double ulps from the exact point)
        std::vector<FaceHandle> faces;
    };
    /// Every intersection of the ray with the surface (t > 0: open at the origin, as intersect()
    /// with t_min = 0), exactly: the faces the AABB tree finds (exact predicates), for each the
    /// t of the ray's crossing of its plane, t = N / D with N = n.(a - o), D = n.d and
    /// n = (b - a) x (c - a), polynomials in the (double) coordinates; their signs and the order
    /// of the t are decided on intervals, or exactly (CGAL's Mpzf) when the intervals overlap.
    /// Sorted by t, equal t merged. A face whose plane holds the ray (D = 0) gives the near end
    /// of its segment (CGAL::intersection with Epeck).
    std::vector<Hit> hits(const Ray& r, double tol, std::vector<FaceHandle>& candidates) const {
        std::vector<Hit> out;
        const Vec3d o(r.org), d(r.dir);
        candidates.clear();
        tree->all_intersected_primitives(K::Ray_3(kpoint(o), K::Vector_3(d.x, d.y, d.z)),
                                         std::back_inserter(candidates));
        if (candidates.empty()) return out;
        std::vector<Crossing> all, segments;
        all.reserve(candidates.size());
        for (const FaceHandle f : candidates) {
            Crossing c(f, o, d);
            if (c.d_sign == 0) {  // the ray in the face's plane: the segment's near end
                const EK::Point_3 eo(o.x, o.y, o.z);
                const EK::Vector_3 ed(d.x, d.y, d.z);
                EK::Point_3 v[3];
                for (int m = 0; m < 3; ++m) {
                    const K::Point_3& q = f->vertex(m)->point();
                    v[m] = EK::Point_3(q.x(), q.y(), q.z());
                }
                const auto res = CGAL::intersection(EK::Ray_3(eo, ed), EK::Triangle_3(v[0], v[1], v[2]));
                const EK::Segment_3* sg = res ? boost::get<EK::Segment_3>(&*res) : nullptr;
                if (!sg) continue;
                const EK::FT dd = ed * ed;
                const EK::FT t0 = ((sg->source() - eo) * ed) / dd, t1 = ((sg->target() - eo) * ed) / dd;
                c.seg_t = tight(t0 <= t1 ? t0 : t1);
                segments.push_back(std::move(c));
                continue;
            }
            if (c.positive()) all.push_back(std::move(c));
        }
        // the crossings in exact order; the segments (rare) merged in by their double t
        std::sort(all.begin(), all.end(), [](Crossing& a, Crossing& b) { return a.less(b); });
        if (!segments.empty()) {
            std::sort(segments.begin(), segments.end(), [](const Crossing& a, const Crossing& b) { return a.seg_t < b.seg_t; });
            std::vector<Crossing> merged;
            merged.reserve(all.size() + segments.size());
            std::size_t a = 0;
            for (Crossing& sgc : segments) {
                while (a < all.size() && all[a].t() < sgc.seg_t) merged.push_back(std::move(all[a++]));
                merged.push_back(std::move(sgc));
            }
            while (a < all.size()) merged.push_back(std::move(all[a++]));
            all = std::move(merged);
        }
        const K::Point_3 ko = kpoint(o);
        for (std::size_t n = 0; n < all.size(); ++n) {
            if (n == 0 || !all[n].equal(all[n - 1])) {
                Hit h;
                h.t = all[n].t();
                h.p = o + d * h.t;
                out.push_back(std::move(h));
            }
            Hit& h = out.back();
            const FaceHandle f = all[n].f;
            h.faces.push_back(f);
            h.in_plane = h.in_plane || all[n].d_sign == 0;
            h.marginal = h.marginal || near_plane(ko, f, tol);
        }
        return out;
    }

    /// Whether p is within tol of face f's plane: which side of the plane p is on is then decided
    /// by rounding, and with it whether a ray from p crosses the plane (for a grazing ray,
    /// anywhere far along it; the watertight test's rounding bound on t grows the same way).
    static bool near_plane(const K::Point_3& p, FaceHandle f, double tol) {
        const K::Point_3 &a = f->vertex(0)->point(), &b = f->vertex(1)->point(), &c = f->vertex(2)->point();
        const K::Vector_3 n = CGAL::cross_product(b - a, c - a);
        const double n2 = n.squared_length();
        return n2 > 0 && CGAL::square(n * (p - a)) <= tol * tol * n2;
    }

    /// Which side of the surface q is on: +1 above, -1 below (exact orientation against the
    /// plane of the surface face over q's xy), 0 over no surface face (or on one).
    int side(const Vec3d& q, FaceHandle hint) const {
        CDT::Locate_type lt;
        int li = 0;
        const FaceHandle f = cdt.locate(kpoint(q), lt, li, hint);
        if (lt == CDT::OUTSIDE_CONVEX_HULL || lt == CDT::OUTSIDE_AFFINE_HULL || !in_surface(f)) return 0;
        // the faces are counter-clockwise in xy: positive orientation = above
        const CGAL::Orientation s =
            CGAL::orientation(f->vertex(0)->point(), f->vertex(1)->point(), f->vertex(2)->point(), kpoint(q));
        return s == CGAL::POSITIVE ? 1 : s == CGAL::NEGATIVE ? -1 : 0;
    }

    /// Whether hits n..m of `hs` (of the ray r; consecutive ones within tol of each other) are a
    /// touch: the ray is on the same side of the surface just before and just after them, so it
    /// does not cross the surface there (a peak vertex or a ridge edge grazed, or a dip into the
    /// surface shorter than tol). "Just": half-way to the neighbouring hit, and at most an
    /// eighth of a cell away.
    bool touch(const Ray& r, const std::vector<Hit>& hs, std::size_t n, std::size_t m) const {
        const Vec3d o(r.org), d(r.dir);
        const Vec2d sp = hf.spacing();
        const double reach = 0.125 * std::min(std::abs(sp.x), std::abs(sp.y)) / length(d);
        const double t_prev = n > 0 ? hs[n - 1].t : 0.0;
        const double before = hs[n].t - std::min(0.5 * (hs[n].t - t_prev), reach);
        const double after = hs[m].t + (m + 1 < hs.size() ? std::min(0.5 * (hs[m + 1].t - hs[m].t), reach) : reach);
        const int a = side(o + d * before, hs[n].faces[0]);
        return a != 0 && a == side(o + d * after, hs[m].faces[0]);
    }

    /// Squared distance from p to the surface's rim (its boundary edges) near the given faces:
    /// the rim edges of every surface face around their vertices. inf if there is none.
    double rim_distance2(const K::Point_3& p, const std::vector<FaceHandle>& near) const {
        double best = kInf<double>;
        for (const FaceHandle f : near)
            for (int m = 0; m < 3; ++m) {
                CDT::Face_circulator c = cdt.incident_faces(f->vertex(m)), end = c;
                do {
                    if (in_surface(c))
                        for (int e = 0; e < 3; ++e)
                            if (!in_surface(c->neighbor(e))) {
                                const K::Segment_3 s(c->vertex(cdt.cw(e))->point(), c->vertex(cdt.ccw(e))->point());
                                best = std::min(best, CGAL::to_double(CGAL::squared_distance(p, s)));
                            }
                } while (++c != end);
            }
        return best;
    }

    /// Squared distance from p to the surface faces around the corners of cell (i, j) (of the
    /// reference grid; inf outside it or if none).
    double surface_distance2(const K::Point_3& p, std::size_t i, std::size_t j) const {
        const std::size_t nx = hf.samples_x(), ny = hf.samples_y();
        double best = kInf<double>;
        if (i + 1 >= nx || j + 1 >= ny) return best;
        for (std::size_t dj = 0; dj < 2; ++dj)
            for (std::size_t di = 0; di < 2; ++di) {
                const VertexHandle v = vertex[(j + dj) * nx + i + di];
                if (v == VertexHandle()) continue;
                CDT::Face_circulator c = cdt.incident_faces(v), end = c;
                do {
                    if (in_surface(c)) {
                        const K::Triangle_3 t(c->vertex(0)->point(), c->vertex(1)->point(), c->vertex(2)->point());
                        best = std::min(best, CGAL::to_double(CGAL::squared_distance(p, t)));
                    }
                } while (++c != end);
            }
        return best;
    }
};

// ---- ray generation ----------------------------------------------------------------------------

/// v = m 2^e with m odd: 2^e (the last bit of v), 0 for v == 0.
double last_bit(double v) {
    if (v == 0) return 0;
    int e = 0;
    const double f = std::frexp(std::abs(v), &e);  // v = f 2^e, f in [0.5, 1)
    const auto m = std::uint64_t(std::ldexp(f, 53));
    return std::ldexp(1.0, e - 53 + std::countr_zero(m));
}

/// a + b exactly (in double, for a and b in Real)?
bool sum_exact(double a, double b, double s) {
    const double t = a + b;
    if (t != s) return false;
    const double bb = t - a;  // TwoSum error term must be 0
    return (a - (t - bb)) + (b - bb) == 0;
}

/// Real origin o and direction d with o + d == v exactly in every coordinate (v: a vertex, in
/// Real), d close to w (a zero component stays zero). Halves w, at most `halvings` times, until
/// the coordinates allow it: o_i and v_i - o_i must both be Reals, so |d_i| is at most about
/// |v_i| when v_i has all its bits.
bool ray_through(const Vec3d& v, Vec3d w, Ray& out, int halvings) {
    for (int attempt = 0; attempt <= halvings; ++attempt, w = w * 0.5) {
        Vec3r o, d;
        bool ok = true;
        for (int a = 0; a < 3 && ok; ++a) {
            if (w[a] == 0) {
                d[a] = 0;
                o[a] = Real(v[a]);
                continue;
            }
            // nearest Real first (keeps exact grid steps exact), then a multiple of v's last bit
            const double u = last_bit(v[a]);
            bool done = false;
            for (int pass = 0; pass < 2 && !done; ++pass) {
                const double da = pass == 0 ? double(Real(w[a])) : double(Real(u > 0 ? std::round(w[a] / u) * u : w[a]));
                if (da == 0) continue;
                const double oa = double(Real(v[a] - da));
                if (sum_exact(oa, da, v[a])) {
                    d[a] = Real(da);
                    o[a] = Real(oa);
                    done = true;
                }
            }
            ok = done;
        }
        if (ok) {
            out = Ray{o, d, Real(0), kInf<Real>};
            return true;
        }
    }
    return false;
}

struct RayGen {
    const HeightField& hf;
    Vec3d lo, hi, ext;
    double cell = 1, margin = 1;
    std::vector<std::size_t> samples;  ///< non-nodata sample indices
    std::vector<std::size_t> cells;    ///< non-hole cell indices

    explicit RayGen(const HeightField& h) : hf(h) {
        const Bbox3<Real> b = hf.bounds();
        lo = Vec3d(b.lo);
        hi = Vec3d(b.hi);
        ext = hi - lo;
        const Vec2d s = hf.spacing();
        cell = std::min(std::abs(s.x), std::abs(s.y));
        margin = std::max(ext.z, std::max(std::abs(s.x), std::abs(s.y)));
        for (std::size_t j = 0; j < hf.samples_y(); ++j)
            for (std::size_t i = 0; i < hf.samples_x(); ++i)
                if (!std::isnan(hf.height(i, j))) samples.push_back(j * hf.samples_x() + i);
        for (std::size_t j = 0; j < hf.cells_y(); ++j)
            for (std::size_t i = 0; i < hf.cells_x(); ++i)
                if (!hf.is_hole(i, j)) cells.push_back(j * hf.cells_x() + i);
    }

    static double uni(RngStream& g, double a, double b) { return a + (b - a) * g.next_double(); }
    static std::size_t pick(RngStream& g, std::size_t n) { return std::min(n - 1, std::size_t(g.next_double() * double(n))); }
    Vec3d vertex(std::size_t s) const { return Vec3d(hf.vertex(s % hf.samples_x(), s / hf.samples_x())); }
    static Ray from(const Vec3d& o, const Vec3d& d) { return Ray{Vec3r(o), Vec3r(d), Real(0), kInf<Real>}; }
    Vec2d footprint(RngStream& g) const {
        return {uni(g, lo.x - 0.05 * ext.x, hi.x + 0.05 * ext.x), uni(g, lo.y - 0.05 * ext.y, hi.y + 0.05 * ext.y)};
    }
    Vec3d down(RngStream& g, double zenith_max_deg) const {  // zenith uniform in angle
        const double th = radians(uni(g, 0, zenith_max_deg)), ph = uni(g, 0, kTwoPi);
        return {std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), -std::cos(th)};
    }

    /// Ray n of class c; `exact_vertex`, `exact_diagonal`: it passes exactly through its vertex,
    /// its xy line holds the cell's diagonal exactly.
    Ray make(RayClass c, std::uint64_t seed, std::size_t n, bool& exact_vertex, bool& exact_diagonal) const {
        RngStream g(seed, n, std::uint64_t(c), 0);
        exact_vertex = exact_diagonal = false;
        switch (c) {
            case RayClass::nadir: {
                const Vec2d p = footprint(g);
                return from({p.x, p.y, hi.z + margin}, {0, 0, -1});
            }
            case RayClass::oblique: {
                const Vec2d p = footprint(g);
                const Vec3d target{p.x, p.y, uni(g, lo.z, hi.z)}, w = down(g, 85);
                const double s = (hi.z + margin * uni(g, 0.5, 2.0) - target.z) / -w.z;
                return from(target - w * s, w);
            }
            case RayClass::vertex:
            case RayClass::edge: {
                // a random vertex and direction; other vertices while the ray would have to be
                // shortened more than 8 times to pass exactly through it, then the last one
                const double len = cell * uni(g, 2, 50);
                for (int attempt = 0;; ++attempt) {
                    const Vec3d v = vertex(samples[pick(g, samples.size())]);
                    Vec3d w;
                    if (c == RayClass::vertex) {
                        w = down(g, 85) * len;
                    } else {  // in the vertical plane of the vertex's row (d.y = 0) or column (d.x = 0)
                        const double e = radians(uni(g, 1, 60)), sgn = g.next_double() < 0.5 ? -1 : 1;
                        w = g.next_double() < 0.5 ? Vec3d{sgn * std::cos(e), 0, -std::sin(e)} * len
                                                  : Vec3d{0, sgn * std::cos(e), -std::sin(e)} * len;
                    }
                    Ray r;
                    if ((exact_vertex = ray_through(v, w, r, attempt < 16 ? 3 : 80))) return r;
                    if (attempt >= 16) return from(v - w, w);
                }
            }
            case RayClass::diagonal: {
                // the diagonal a-c of a cell through a, or its anti-diagonal d-b through d
                for (int attempt = 0;; ++attempt) {
                    const std::size_t cellid = cells[pick(g, cells.size())];
                    const std::size_t i = cellid % hf.cells_x(), j = cellid / hf.cells_x();
                    const bool anti = g.next_double() < 0.5;
                    const Vec3d a(hf.vertex(i, j)), b(hf.vertex(i + 1, j)), cc(hf.vertex(i + 1, j + 1)),
                        d(hf.vertex(i, j + 1));
                    const Vec3d start = anti ? d : a, end = anti ? b : cc;
                    const double m = std::floor(uni(g, 2, 9)) * (g.next_double() < 0.5 ? -1 : 1);
                    const Vec3d step = end - start;  // exact in double (Real differences)
                    const double horiz = std::hypot(step.x, step.y) * std::abs(m);
                    const Vec3d w{m * step.x, m * step.y, -horiz * std::tan(radians(uni(g, 1, 60)))};
                    Ray r;
                    exact_vertex = ray_through(start, w, r, attempt < 16 ? 3 : 80);
                    if (!exact_vertex && attempt < 16) continue;
                    if (!exact_vertex) r = from(start - w, w);
                    // does the xy line through the origin and the vertex hold `end` exactly?
                    const K::Point_2 o2(double(r.org.x), double(r.org.y)), s2(start.x, start.y), e2(end.x, end.y);
                    exact_diagonal = exact_vertex && CGAL::orientation(o2, s2, e2) == CGAL::COLLINEAR;
                    return r;
                }
            }
            case RayClass::grazing: {
                const std::size_t cellid = cells[pick(g, cells.size())];
                const std::size_t i = cellid % hf.cells_x(), j = cellid / hf.cells_x();
                const Triangle t = hf.triangle(i, j, g.next_double() < 0.5 ? 0 : 1);
                double u1 = g.next_double(), u2 = g.next_double();
                if (u1 + u2 > 1) u1 = 1 - u1, u2 = 1 - u2;
                const Vec3d target = Vec3d(t.v0) + (Vec3d(t.v1) - Vec3d(t.v0)) * u1 + (Vec3d(t.v2) - Vec3d(t.v0)) * u2;
                const double e = g.next_double() < 0.125 ? 0.0 : radians(uni(g, -1, 1)), ph = uni(g, 0, kTwoPi);
                const Vec3d w{std::cos(e) * std::cos(ph), std::cos(e) * std::sin(ph), -std::sin(e)};
                return from(target - w * (cell * uni(g, 1, 30)), w);
            }
            case RayClass::inside:
            case RayClass::relaunch: {  // (relaunched rays are made from hits, not here)
                const Vec2d p = footprint(g);
                const Vec3d o{p.x, p.y, uni(g, lo.z - 0.5 * margin, hi.z)};
                const double u1 = g.next_double(), u2 = g.next_double();
                return from(o, sample_uniform_sphere(u1, u2));
            }
        }
        return {};
    }
};

// ---- the comparison ------------------------------------------------------------------------------

enum class Outcome { agree_miss, agree_hit, miss, false_hit, marginal_false_hit, wrong, wrong_behind, in_plane };

struct Ours {
    bool hit = false;
    HeightField::CellHit cell;
    PrimHit h;
    SurfaceRecord s;
    double tol = 0;
};

struct Checker {
    const HeightField& tested;
    const Reference& ref;
    std::vector<DemCheckExample>& examples;
    std::size_t max_examples;
    std::vector<FaceHandle> candidates;  // scratch

    void example(RayClass c, const char* what, const Ray& r, const Ours& ours, const Reference::Hit* e) {
        if (examples.size() >= max_examples) return;
        DemCheckExample x;
        x.ray_class = c;
        x.outcome = what;
        x.org = {float(r.org.x), float(r.org.y), float(r.org.z)};
        x.dir = {float(r.dir.x), float(r.dir.y), float(r.dir.z)};
        x.our_hit = ours.hit;
        if (ours.hit) {
            x.our_t = double(ours.h.t);
            x.our_p = {double(ours.s.p.x), double(ours.s.p.y), double(ours.s.p.z)};
            x.cell_i = ours.cell.i;
            x.cell_j = ours.cell.j;
            x.triangle = ours.cell.k;
        }
        x.cgal_hit = e != nullptr;
        if (e) {
            x.cgal_t = e->t;
            x.cgal_p = {e->p.x, e->p.y, e->p.z};
        }
        examples.push_back(std::move(x));
    }

    double tolerance(const Ray& r) const {
        const Bbox3<Real> b = tested.bounds();
        double reach = 0;
        for (int a = 0; a < 3; ++a)
            reach = std::max({reach, std::abs(double(b.lo[a]) - double(r.org[a])), std::abs(double(b.hi[a]) - double(r.org[a]))});
        return 32.0 * double(kMachineEps<Real>) * reach;
    }

    Outcome compare(RayClass cls, const Ray& r, Ours& ours, DemCheckCounts& k) {
        ++k.rays;
        ours = Ours{};
        ours.tol = tolerance(r);
        const double tol = ours.tol, tol2 = tol * tol;
        ours.hit = tested.intersect(r, ours.h);
        if (ours.hit) {
            ours.cell = HeightField::cell_of(ours.h);
            ours.s = tested.surface(r, ours.h);
            ++k.our_hits;
        }
        // Features of the exact answer smaller than tol are decided by rounding, so CGAL's first
        // hits are skipped while they are (a) on a face whose plane the origin is within tol of:
        // whether the ray starts above or below it is a matter of rounding, and the watertight
        // test refuses t within its rounding of 0 (far along a grazing ray); or, for a cluster of hits each within tol of the next,
        // (b) a touch: the ray leaves the cluster on the side it came from; or (c) on the rim:
        // within tol of the surface's boundary, where a ray may pass just inside or just outside.
        // The first other cluster holds the hit to compare with; a hit of ours at any skipped
        // one, or anywhere in that cluster, agrees.
        const std::vector<Reference::Hit> ex = ref.hits(r, tol, candidates);
        std::size_t first = 0, last = 0;  // the cluster compared with: ex[first..last]
        bool origin_near_plane = false, touched = false, rim = false;
        while (first < ex.size()) {
            if (ex[first].in_plane) break;  // (its origin is in the plane too: reported as in plane)
            if (ex[first].marginal) {
                origin_near_plane = true;
                ++first;
                continue;
            }
            last = first;
            bool plane = ex[first].in_plane;
            while (last + 1 < ex.size() && length(ex[last + 1].p - ex[last].p) <= tol) {
                ++last;
                plane = plane || ex[last].in_plane;
            }
            if (plane) break;
            if (ref.touch(r, ex, first, last)) {
                touched = true;
            } else {
                bool at_rim = false;
                for (std::size_t n = first; n <= last && !at_rim; ++n)
                    at_rim = ref.rim_distance2(kpoint(ex[n].p), ex[n].faces) <= tol2;
                if (!at_rim) break;
                rim = true;
            }
            first = last + 1;
        }
        k.origin_near_plane += origin_near_plane;
        k.touches += touched;
        k.rim += rim;
        const Reference::Hit* e = first < ex.size() ? &ex[first] : nullptr;
        if (e && e->in_plane) {
            ++k.in_plane;
            return Outcome::in_plane;
        }
        if (e) ++k.cgal_hits;
        if (!e && !ours.hit) {
            ++k.agree;
            return Outcome::agree_miss;
        }
        if (!ours.hit) {
            ++k.misses;
            example(cls, "miss", r, ours, e);
            return Outcome::miss;
        }
        // we hit: at CGAL's first hit, or at one of the skipped ones before it?
        const K::Triangle_3 tri = ktriangle(tested.triangle(ours.cell.i, ours.cell.j, ours.cell.k));
        const Reference::Hit* match = nullptr;
        double match_d2 = kInf<double>;
        for (std::size_t n = 0; n < ex.size() && (n <= last || !e); ++n) {
            const double d2 = CGAL::to_double(CGAL::squared_distance(kpoint(ex[n].p), tri));
            if (d2 <= tol2 && d2 < match_d2) match = &ex[n], match_d2 = d2;
        }
        auto errors = [&](const Reference::Hit& h) {
            const Vec3d p(ours.s.p);
            k.max_height_error = std::max(k.max_height_error, std::abs(p.z - h.p.z));
            k.max_point_error = std::max(k.max_point_error, length(p - h.p));
            k.max_t_rel_error = std::max(k.max_t_rel_error, std::abs(double(ours.h.t) - h.t) / h.t);
        };
        if (match) {
            errors(*match);
            ++k.agree;
            ++k.hits_agree;
            if (tol > 0) k.max_tol_fraction = std::max(k.max_tol_fraction, std::sqrt(match_d2) / tol);
            return Outcome::agree_hit;
        }
        // a hit where CGAL has none (or only farther along): marginal if the ray passes within
        // tol of CGAL's surface there (a graze that the exact ray just misses)
        const Vec3d q = Vec3d(r.org) + Vec3d(r.dir) * double(ours.h.t);
        const bool near_surface = ref.surface_distance2(kpoint(q), ours.cell.i, ours.cell.j) <= tol2;
        if (near_surface && (!e || double(ours.h.t) < e->t)) {
            ++k.marginal_false_hits;
            return Outcome::marginal_false_hit;
        }
        if (!e) {
            ++k.false_hits;
            example(cls, "false hit", r, ours, e);
            return Outcome::false_hit;
        }
        errors(*e);
        ++k.wrong_hits;
        example(cls, "wrong hit", r, ours, e);
        if (double(ours.h.t) > e->t) {
            ++k.wrong_hits_behind;
            return Outcome::wrong_behind;
        }
        return Outcome::wrong;
    }
};

void add(DemCheckCounts& to, const DemCheckCounts& c) {
    to.rays += c.rays;
    to.cgal_hits += c.cgal_hits;
    to.our_hits += c.our_hits;
    to.agree += c.agree;
    to.hits_agree += c.hits_agree;
    to.misses += c.misses;
    to.rim += c.rim;
    to.false_hits += c.false_hits;
    to.marginal_false_hits += c.marginal_false_hits;
    to.wrong_hits += c.wrong_hits;
    to.wrong_hits_behind += c.wrong_hits_behind;
    to.double_hits += c.double_hits;
    to.in_plane += c.in_plane;
    to.origin_near_plane += c.origin_near_plane;
    to.touches += c.touches;
    to.max_height_error = std::max(to.max_height_error, c.max_height_error);
    to.max_point_error = std::max(to.max_point_error, c.max_point_error);
    to.max_t_rel_error = std::max(to.max_t_rel_error, c.max_t_rel_error);
    to.max_tol_fraction = std::max(to.max_tol_fraction, c.max_tol_fraction);
}

std::string plural(std::size_t n, const char* what) {
    return std::to_string(n) + " " + what;
}

}  // namespace

const char* ray_class_name(RayClass c) {
    switch (c) {
        case RayClass::nadir: return "nadir";
        case RayClass::oblique: return "oblique";
        case RayClass::vertex: return "vertex";
        case RayClass::edge: return "edge";
        case RayClass::diagonal: return "diagonal";
        case RayClass::grazing: return "grazing";
        case RayClass::inside: return "inside";
        case RayClass::relaunch: return "relaunch";
    }
    return "?";
}

bool cgal_available() { return true; }

DemCheckReport check_dem(const DemGrid& grid, const DemCheckOptions& options) {
    return check_dem(grid, grid, options);
}

DemCheckReport check_dem(const DemGrid& reference, const DemGrid& tested, const DemCheckOptions& options) {
    using clock = std::chrono::steady_clock;
    DemCheckReport rep;
    auto t0 = clock::now();
    const HeightField ref_hf = make_field(reference);
    const HeightField hf = &reference == &tested ? ref_hf : make_field(tested);
    rep.samples_x = hf.samples_x();
    rep.samples_y = hf.samples_y();
    rep.cells = hf.cells_x() * hf.cells_y();
    for (std::size_t j = 0; j < hf.cells_y(); ++j)
        for (std::size_t i = 0; i < hf.cells_x(); ++i) rep.hole_cells += hf.is_hole(i, j) ? 1 : 0;
    const double build_s = seconds_since(t0);

    t0 = clock::now();
    Reference ref(ref_hf);
    rep.constrained = options.constrain_diagonals;
    ref.triangulate(options.constrain_diagonals, rep);
    rep.seconds_triangulation = seconds_since(t0);

    t0 = clock::now();
    rep.our_area = hf.area();
    rep.cgal_area = ref.area(rep.cgal_area_uncertainty);
    rep.area_rel_error = rep.cgal_area > 0 ? (rep.our_area - rep.cgal_area) / rep.cgal_area : 0.0;
    {
        const Vec2d s = hf.spacing();
        const double aspect = std::max(std::abs(s.x) / std::abs(s.y), std::abs(s.y) / std::abs(s.x));
        const double chain = double(2 * hf.cells_x() + hf.cells_y());
        rep.area_tolerance = (16 * (1 + aspect) + chain) * kU * 1.01 + rep.cgal_area_uncertainty;
    }
    rep.seconds_area = seconds_since(t0);

    t0 = clock::now();
    ref.build_tree();
    rep.seconds_tree = build_s + seconds_since(t0);

    t0 = clock::now();
    RayGen gen(ref_hf);
    Checker chk{hf, ref, rep.examples, options.max_examples, {}};
    constexpr std::size_t kPrimaryClasses = kRayClassCount - 1;
    auto& relaunch = rep.classes[std::size_t(RayClass::relaunch)];
    for (std::size_t n = 0; n < options.rays; ++n) {
        const auto c = RayClass(n % kPrimaryClasses);
        bool exact_vertex = false, exact_diagonal = false;
        const Ray r = gen.make(c, options.seed, n, exact_vertex, exact_diagonal);
        rep.exact_vertex_rays += exact_vertex;
        rep.exact_diagonal_rays += exact_diagonal;
        Ours first;
        chk.compare(c, r, first, rep.classes[std::size_t(c)]);
        if (!first.hit) continue;
        // continue the ray through its hit, as a renderer would
        const Ray r2{offset_ray_origin(first.s.p, first.s.p_error, first.s.ng, r.dir), r.dir, Real(0), kInf<Real>};
        Ours second;
        const Outcome o2 = chk.compare(RayClass::relaunch, r2, second, relaunch);
        ++rep.relaunched;
        // a re-hit that CGAL confirms (the re-launched ray's exact first hit is there) is no double
        if (!second.hit || o2 == Outcome::agree_hit) continue;
        const bool same_triangle = second.cell.i == first.cell.i && second.cell.j == first.cell.j && second.cell.k == first.cell.k;
        const bool same_point = length(Vec3d(second.s.p) - Vec3d(first.s.p)) <= second.tol;
        if (same_triangle || same_point) {
            ++relaunch.double_hits;
            chk.example(RayClass::relaunch, "double hit", r2, second, nullptr);
        }
    }
    rep.rays = options.rays;
    rep.seconds_rays = seconds_since(t0);
    for (const DemCheckCounts& c : rep.classes) add(rep.total, c);

    // the verdict: the first criterion that fails
    const DemCheckCounts& t = rep.total;
    std::ostringstream why;
    why << std::setprecision(3);
    if (rep.triangulation_mismatches > 0)
        why << plural(rep.triangulation_mismatches, "cells") << " triangulated by CGAL along another diagonal";
    else if (!(std::abs(rep.area_rel_error) <= rep.area_tolerance))
        why << "area relative error " << rep.area_rel_error << " exceeds its bound " << rep.area_tolerance;
    else if (t.misses > 0)
        why << plural(t.misses, "misses") << " (CGAL hits, the height field does not: leaks)";
    else if (t.wrong_hits > 0)
        why << plural(t.wrong_hits, "wrong hits") << " (" << t.wrong_hits_behind << " beyond CGAL's first hit)";
    else if (t.false_hits > 0)
        why << plural(t.false_hits, "false hits") << " (the height field hits, CGAL does not)";
    else if (t.double_hits > 0)
        why << plural(t.double_hits, "double hits") << " (re-launched rays hit their first hit again)";
    rep.failure = why.str();
    rep.passed = rep.failure.empty();
    return rep;
}

std::string format_dem_check(const DemCheckReport& r, const std::string& label) {
    std::ostringstream o;
    o << std::setprecision(6);
    o << "dem-check     " << label << ": " << r.samples_x << " x " << r.samples_y << " samples, " << r.cells << " cells ("
      << r.hole_cells << " holes)\n";
    o << "triangulation CGAL " << (r.constrained ? "constrained Delaunay, a-c diagonals constrained" : "Delaunay, unconstrained")
      << ": " << r.cgal_vertices << " vertices, " << r.cgal_faces << " faces, " << r.cgal_surface_faces
      << " in non-hole cells, " << r.triangulation_mismatches << " cells with another diagonal\n";
    o << std::setprecision(15) << "area          ours " << r.our_area << ", CGAL " << r.cgal_area << std::setprecision(3)
      << "; relative error " << r.area_rel_error << " (bound " << r.area_tolerance << ", CGAL's own "
      << r.cgal_area_uncertainty << ")\n";
    o << "rays          " << r.rays << " primary (" << r.exact_vertex_rays << " exactly through a vertex, "
      << r.exact_diagonal_rays << " exactly along a diagonal) + " << r.relaunched << " re-launched from our hits\n";
    o << "class            rays  cgal-hits  our-hits     agree  misses       rim  false  marginal  wrong  double  in-plane"
         "   max|dz|  max|dp|  max dt/t  max d/tol\n";
    auto row = [&](const char* name, const DemCheckCounts& c) {
        o << std::left << std::setw(12) << name << std::right << std::setw(9) << c.rays << std::setw(11) << c.cgal_hits
          << std::setw(10) << c.our_hits << std::setw(10) << c.agree << std::setw(8) << c.misses << std::setw(10)
          << c.rim << std::setw(7) << c.false_hits << std::setw(10) << c.marginal_false_hits << std::setw(7)
          << c.wrong_hits << std::setw(8) << c.double_hits << std::setw(10) << c.in_plane << std::setprecision(2)
          << std::setw(10) << c.max_height_error << std::setw(9) << c.max_point_error << std::setw(10)
          << c.max_t_rel_error << std::setw(11) << c.max_tol_fraction << "\n";
    };
    for (std::size_t c = 0; c < kRayClassCount; ++c) row(ray_class_name(RayClass(c)), r.classes[c]);
    row("total", r.total);
    o << "skipped       CGAL hits of " << r.total.origin_near_plane << " rays whose origin is within tol of the face's plane, "
      << r.total.touches << " at touches (no crossing), " << r.total.rim << " within tol of the rim\n";
    o << std::setprecision(3) << "max errors    height " << r.total.max_height_error << ", point " << r.total.max_point_error
      << ", t relative " << r.total.max_t_rel_error << " (where both hit); CGAL's point within "
      << r.total.max_tol_fraction << " tol of our triangle (agreeing hits)\n";
    o << std::setprecision(3) << "time          triangulation " << r.seconds_triangulation << " s, area " << r.seconds_area
      << " s, height field + AABB tree " << r.seconds_tree << " s, rays " << r.seconds_rays << " s\n";
    for (const DemCheckExample& x : r.examples) {
        o << std::setprecision(9) << "example       " << x.outcome << " (" << ray_class_name(x.ray_class) << "): org ("
          << x.org[0] << ", " << x.org[1] << ", " << x.org[2] << ") dir (" << x.dir[0] << ", " << x.dir[1] << ", "
          << x.dir[2] << "); ours ";
        if (x.our_hit)
            o << "t " << x.our_t << " cell (" << x.cell_i << ", " << x.cell_j << ") k " << x.triangle << " at ("
              << x.our_p[0] << ", " << x.our_p[1] << ", " << x.our_p[2] << ")";
        else
            o << "none";
        o << "; CGAL ";
        if (x.cgal_hit)
            o << "t " << x.cgal_t << " at (" << x.cgal_p[0] << ", " << x.cgal_p[1] << ", " << x.cgal_p[2] << ")\n";
        else
            o << "none\n";
    }
    o << "result        " << (r.passed ? "PASS" : "FAIL: " + r.failure) << "\n";
    return o.str();
}

}  // namespace ararat::tools
