#pragma once
/// \file
/// What each primitive type of the scene description does, in one place per type: the
/// builder (build_geometry.hpp), the statistics (io/scene_stats.hpp, src/scene_io/scene_stats.cpp)
/// and `ararat info` loop over PrimitiveDescs (scene_description.hpp) and call these traits, so
/// that none of them names a primitive type. Adding a primitive is its traced type (geometry/,
/// primitive_set.hpp), its description type and list (scene_description.hpp) and a
/// PrimitiveTraits specialisation here (docs/architecture.md, "Adding a primitive").
///
/// PrimitiveTraits<D> has (PrimitiveTraitsBase gives the defaults):
/// - `name`: the word of the builder's messages, "<name> <k> in group '<g>': <why>";
/// - `counts` and `count_kind(x)`: the kinds it is counted as by the statistics and `ararat info`
///   (JSON key, text label), and which one x is (a capped cylinder is counted apart);
/// - `infinite`: planes. Kept out of the hierarchies, the bounds and the areas; `convert` then
///   makes a world plane, once per rendered instance of its group;
/// - `traced`: the PrimitiveSet type it becomes;
/// - `bump_maps`: false when the traced primitive gives no dp/du, dp/dv, so that a bump-mapped
///   material on it is refused;
/// - `Data` and `prepare(x, d, sources)`: per-item data fetched once, before planning (a DEM's
///   raster, placement and box), through PrimitiveSources so that the builder and the statistics
///   each fetch it their own way;
/// - `content_box(box, x, d, data)`: extends box by a box of x in its group's content frame,
///   which only centres prototypes (conservative: radii as balls; kept as it was so that the
///   re-centring, and with it every traced coordinate, stays the same);
/// - `absorbs(t)`: whether a group transform t can be applied to x's parameters; if any
///   primitive of a group cannot absorb it, the group is kept as an instance;
/// - `convert(x, k, frame, data, out)`: x (the k-th of its list) mapped by frame.t, validated
///   (the messages say which primitive: `frame.check`), added to out;
/// - `measure(x, frame, data)`: x's exact world bounds and one-sided area under an affine
///   transform (the statistics; see io/scene_stats.hpp).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <initializer_list>
#include <limits>
#include <optional>
#include <stdexcept>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/core/type_list.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/elliptic.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/primitive_set.hpp"
#include "ararat/scene/dem.hpp"
#include "ararat/scene/scene_description.hpp"

namespace ararat {

namespace detail {

/// Linear part M of t with M^T M = s^2 I (to 1e-9 relative): a rotation/reflection times a
/// uniform scale s, which maps a disc, sphere, cylinder or spheroid to one of the same kind.
inline bool is_similarity(const Transform& t, double& s) {
    const auto& m = t.m;
    if (m == Transform::identity().m) {  // the usual box: no linear part
        s = 1;
        return true;
    }
    double g[9];
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) g[3 * i + j] = m[i] * m[j] + m[3 + i] * m[3 + j] + m[6 + i] * m[6 + j];
    const double s2 = (g[0] + g[4] + g[8]) / 3;
    s = std::sqrt(s2);
    if (!(s2 > 0)) return false;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (std::abs(g[3 * i + j] - (i == j ? s2 : 0.0)) > 1e-9 * s2) return false;
    return true;
}
inline bool is_similarity(const Transform& t) {
    double s;
    return is_similarity(t, s);
}

/// Linear part diagonal (to 1e-12 relative): axis-aligned ellipsoids stay axis-aligned.
inline bool is_axis_scale(const Transform& t) {
    const auto& m = t.m;
    const double big = std::max({std::abs(m[0]), std::abs(m[4]), std::abs(m[8])});
    for (int k : {1, 2, 3, 5, 6, 7})
        if (std::abs(m[std::size_t(k)]) > 1e-12 * big) return false;
    return big > 0;
}

/// Inverse-transpose of the linear part applied to a normal direction (not normalised).
inline Vec3d transform_normal(const Transform& t, const Vec3d& n) { return t.apply_normal(n); }

/// Eigenvalues of a symmetric 3x3 matrix (cyclic Jacobi).
inline std::array<double, 3> sym_eigenvalues(std::array<double, 9> a) {
    for (int sweep = 0; sweep < 50; ++sweep) {
        const double off = a[1] * a[1] + a[2] * a[2] + a[5] * a[5];
        const double diag = a[0] * a[0] + a[4] * a[4] + a[8] * a[8];
        if (off <= 1e-32 * diag || off == 0) break;
        for (int p = 0; p < 2; ++p)
            for (int q = p + 1; q < 3; ++q) {
                const double apq = a[3 * p + q];
                if (apq == 0) continue;
                const double app = a[3 * p + p], aqq = a[3 * q + q];
                const double theta = (aqq - app) / (2 * apq);
                const double t = (theta >= 0 ? 1.0 : -1.0) / (std::abs(theta) + std::sqrt(theta * theta + 1));
                const double c = 1 / std::sqrt(t * t + 1), s = t * c;
                for (int k = 0; k < 3; ++k) {  // A <- J^T A J
                    const double akp = a[3 * k + p], akq = a[3 * k + q];
                    a[3 * k + p] = c * akp - s * akq;
                    a[3 * k + q] = s * akp + c * akq;
                }
                for (int k = 0; k < 3; ++k) {
                    const double apk = a[3 * p + k], aqk = a[3 * q + k];
                    a[3 * p + k] = c * apk - s * aqk;
                    a[3 * q + k] = s * apk + c * aqk;
                }
            }
    }
    return {a[0], a[4], a[8]};
}

/// Area of the ellipsoid {A s : |s| = 1} for a 3x3 (row-major) A: semi-axes are the singular
/// values of A (0 if one of them is).
inline double image_ellipsoid_area(const std::array<double, 9>& A) {
    std::array<double, 9> aat{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) aat[3 * i + j] += A[3 * i + k] * A[3 * j + k];
    const auto e = sym_eigenvalues(aat);
    const double a = std::sqrt(std::max(e[0], 0.0)), b = std::sqrt(std::max(e[1], 0.0)),
                 c = std::sqrt(std::max(e[2], 0.0));
    return a > 0 && b > 0 && c > 0 ? ellipsoid_area(a, b, c) : 0.0;
}

/// Orthonormal u, v perpendicular to the unit vector n.
inline void basis(Vec3d n, Vec3d& u, Vec3d& v) {
    const Vec3d a = std::abs(n.x) < 0.9 ? Vec3d{1, 0, 0} : Vec3d{0, 1, 0};
    u = normalize(cross(n, a));
    v = cross(n, u);
}

/// Columns (a, b, c) -> row-major matrix.
inline std::array<double, 9> from_columns(Vec3d a, Vec3d b, Vec3d c) {
    return {a.x, b.x, c.x, a.y, b.y, c.y, a.z, b.z, c.z};
}

/// Extent (half-widths per axis) of the ellipse/ellipsoid c + sum_k a_k cos.. (vectors a_k
/// already mapped): sqrt(sum_k a_k[i]^2).
inline Vec3d half_widths(std::initializer_list<Vec3d> axes) {
    Vec3d h{0, 0, 0};
    for (const Vec3d& a : axes) h += a * a;
    return {std::sqrt(h.x), std::sqrt(h.y), std::sqrt(h.z)};
}

/// A linear map as the statistics use it: whether it is a similarity (to 1e-12), and s^2.
struct LinearInfo {
    bool similarity = true;
    double scale2 = 1.0;  ///< s^2 when a similarity
};
inline LinearInfo linear_info(const Transform& t) {
    const Vec3d c0{t.m[0], t.m[3], t.m[6]}, c1{t.m[1], t.m[4], t.m[7]}, c2{t.m[2], t.m[5], t.m[8]};
    const double s0 = dot(c0, c0), s1 = dot(c1, c1), s2 = dot(c2, c2);
    const double s = (s0 + s1 + s2) / 3.0, tol = 1e-12 * s;
    LinearInfo li;
    li.scale2 = s;
    li.similarity = std::abs(s0 - s) <= tol && std::abs(s1 - s) <= tol && std::abs(s2 - s) <= tol &&
                    std::abs(dot(c0, c1)) <= tol && std::abs(dot(c0, c2)) <= tol && std::abs(dot(c1, c2)) <= tol;
    return li;
}

}  // namespace detail

/// The GeometryError "file:line: message" at l (the scene's first file if l names none).
inline GeometryError geometry_error(const SceneDescription& d, const SourceLoc& l, const std::string& msg) {
    const std::string file = l.file < d.files.size() ? d.files[l.file]
                             : d.files.empty()        ? std::string("<scene>")
                                                      : d.files[0];
    return GeometryError(file, int(l.line), msg);
}

/// Data that primitives do not hold, fetched by whoever prepares them: the builder
/// (BuildSceneOptions) and the statistics (io::SceneStatsOptions) fill this their own way.
struct PrimitiveSources {
    /// The raster of a dem object as read, or nullopt if there is nothing to read it with
    /// (the statistics then fall back on the `dem` statement); throws if it cannot be read.
    std::function<std::optional<DemRaster>(const DemDesc&)> dem_raster;
};

/// One group's primitives as the builder converts them (step 3 of build_scene_geometry).
struct ConvertFrame {
    ConvertFrame(const SceneDescription& desc, const GroupDesc& g, const Transform& to_frame)
        : d(desc), group(g), t(to_frame) {
        detail::is_similarity(t, s);
    }
    const SceneDescription& d;
    const GroupDesc& group;
    Transform t;   ///< the group's content frame -> the prototype's centred frame (or the world)
    double s = 1;  ///< t's scale (what radii are multiplied by where t is a similarity)

    [[noreturn]] void fail(const SourceLoc& l, const std::string& msg) const { throw geometry_error(d, l, msg); }
    const Vec3d& vertex(std::uint32_t i) const {
        if (i >= d.vertices.size()) fail(group.loc, "vertex index out of range");
        return d.vertices[i];
    }
    /// Throws "<what> <k+1> in group '<g>': <msg>" (at the group's `!{`) if msg is not null.
    void check(const char* what, std::uint32_t k, const char* msg) const {
        if (msg)
            fail(group.loc, std::string(what) + " " + std::to_string(k + 1) +
                                (group.name.empty() ? std::string() : " in group '" + group.name + "'") + ": " + msg);
    }
    bool bump_mapped(const PrimTag& tag) const {
        return tag.material < d.materials.size() && d.materials[tag.material].kind == MaterialDesc::Kind::bump;
    }
};

/// One group instance as the statistics measure it: T maps the group's content to the world.
struct MeasureFrame {
    MeasureFrame(const SceneDescription& desc, const Transform& to_world)
        : d(desc), T(to_world), li(detail::linear_info(to_world)) {}
    const SceneDescription& d;
    const Transform& T;
    detail::LinearInfo li;
    Vec3d point(std::uint32_t v) const { return T.apply_point(d.vertices[v]); }
    Vec3d vector(Vec3d v) const { return T.apply_vector(v); }
};

/// What measure returns: world bounds (empty: none) and one-sided area.
struct Measure {
    Bbox3<double> box;
    double area = 0.0;
};

/// One kind of count: its JSON key and its label in `ararat info`'s table.
struct PrimitiveCount {
    const char* key;
    const char* label;
};

struct NoPrimitiveData {};

template <class D>
struct PrimitiveTraits;

struct PrimitiveTraitsBase {
    static constexpr bool infinite = false;
    static constexpr bool bump_maps = true;
    using Data = NoPrimitiveData;
    template <class D>
    static std::size_t count_kind(const D&) { return 0; }
    static bool absorbs(const Transform&) { return true; }
};

namespace detail {
inline Vec3d vertex_or_origin(const SceneDescription& d, std::uint32_t i) {
    return i < d.vertices.size() ? d.vertices[i] : Vec3d{};
}
inline void extend_ball(Bbox3<double>& b, Vec3d c, double r) {
    b.extend(c - Vec3d(std::abs(r)));
    b.extend(c + Vec3d(std::abs(r)));
}
inline void extend_centred(Bbox3<double>& b, Vec3d c, Vec3d h) {
    b.extend(c - h);
    b.extend(c + h);
}
}  // namespace detail

// ---------------------------------------------------------------------------------------------

/// `f a b c`: a facet, with optional per-vertex normals (`!n`) and (u,v) (`!local`).
template <>
struct PrimitiveTraits<TriangleDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "triangle";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"triangles", "triangles"}}};
    static constexpr PrimType traced = PrimType::triangle;

    static void content_box(Bbox3<double>& b, const TriangleDesc& x, const SceneDescription& d, const Data&) {
        for (auto k : x.v) b.extend(detail::vertex_or_origin(d, k));
    }
    static void convert(const TriangleDesc& tr, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const SceneDescription& d = f.d;
        Vec3r v[3];
        for (int k = 0; k < 3; ++k) v[k] = Vec3r(f.t.apply_point(f.vertex(tr.v[k])));
        f.check(name, i, Triangle::invalid(v[0], v[1], v[2]));
        const Triangle tri{v[0], v[1], v[2], tr.tag.material};
        bool normals = false;
        std::array<Vec3r, 3> n{};
        if (!d.vertex_normals.empty()) {
            normals = true;
            for (int k = 0; k < 3; ++k) {
                const Vec3d nk = tr.v[k] < d.vertex_normals.size() ? d.vertex_normals[tr.v[k]] : Vec3d(NAN);
                if (!is_finite(nk) || length_squared(nk) == 0) {
                    normals = false;
                    break;
                }
                n[std::size_t(k)] = Vec3r(normalize(detail::transform_normal(f.t, nk)));
            }
        }
        int n_uv = 0;
        std::array<Vec2r, 3> uv{};
        for (int k = 0; !d.vertex_uv.empty() && k < 3; ++k) {  // `!local u v`: per-vertex (u,v)
            const Vec2d q = tr.v[k] < d.vertex_uv.size() ? d.vertex_uv[tr.v[k]] : Vec2d(NAN, NAN);
            if (std::isfinite(q.x) && std::isfinite(q.y)) {
                uv[std::size_t(k)] = Vec2r(Real(q.x), Real(q.y));
                ++n_uv;
            }
        }
        const bool has_uv = n_uv == 3;
        // a mapped facet with `!local` on some of its vertices only: its (u,v) are undefined
        if (n_uv > 0 && n_uv < 3 && tr.tag.material < d.materials.size() &&
            (d.materials[tr.tag.material].kind == MaterialDesc::Kind::matmap ||
             d.materials[tr.tag.material].kind == MaterialDesc::Kind::bump))
        {
            std::string msg = "uses the mapped material '";
            msg += d.materials[tr.tag.material].name;
            msg += "' but only some of its vertices have '!local u v' (give all three, or none for "
                   "barycentric (u,v))";
            f.check(name, i, msg.c_str());
        }
        ps.add(tri, normals ? &n : nullptr, has_uv ? &uv : nullptr);
    }
    static Measure measure(const TriangleDesc& t, const MeasureFrame& f, const Data&) {
        Measure m;
        const Vec3d a = f.point(t.v[0]), b = f.point(t.v[1]), c = f.point(t.v[2]);
        m.box.extend(a);
        m.box.extend(b);
        m.box.extend(c);
        m.area = 0.5 * length(cross(b - a, c - a));
        return m;
    }
};

/// `disc c n r`: centre and normal-direction vertices, radius.
template <>
struct PrimitiveTraits<DiscDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "disc";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"discs", "discs"}}};
    static constexpr PrimType traced = PrimType::disc;

    static bool absorbs(const Transform& t) { return detail::is_similarity(t); }
    static void content_box(Bbox3<double>& b, const DiscDesc& x, const SceneDescription& d, const Data&) {
        detail::extend_ball(b, detail::vertex_or_origin(d, x.centre), x.radius);
    }
    static void convert(const DiscDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const Vec3r c(f.t.apply_point(f.vertex(x.centre)));
        const Vec3d nd = detail::transform_normal(f.t, f.vertex(x.normal));
        const Vec3r n(length_squared(nd) > 0 ? normalize(nd) : nd);
        const Real r = Real(x.radius * f.s);
        f.check(name, i, Disc::invalid(c, n, r));
        ps.add(Disc::make(c, n, r, x.tag.material));
    }
    static Measure measure(const DiscDesc& q, const MeasureFrame& f, const Data&) {
        Measure m;
        Vec3d u, v;
        detail::basis(normalize(f.d.vertices[q.normal]), u, v);
        const Vec3d mu = f.vector(u) * q.radius, mv = f.vector(v) * q.radius;
        detail::extend_centred(m.box, f.point(q.centre), detail::half_widths({mu, mv}));
        m.area = kPi * length(cross(mu, mv));
        return m;
    }
};

/// `sph c r`.
template <>
struct PrimitiveTraits<SphereDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "sphere";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"spheres", "spheres"}}};
    static constexpr PrimType traced = PrimType::sphere;
    static constexpr bool bump_maps = false;

    static bool absorbs(const Transform& t) { return detail::is_similarity(t); }
    static void content_box(Bbox3<double>& b, const SphereDesc& x, const SceneDescription& d, const Data&) {
        detail::extend_ball(b, detail::vertex_or_origin(d, x.centre), x.radius);
    }
    static void convert(const SphereDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const Vec3r c(f.t.apply_point(f.vertex(x.centre)));
        const Real r = Real(x.radius * f.s);
        f.check(name, i, Sphere::invalid(c, r));
        ps.add(Sphere{c, r, x.tag.material});
    }
    static Measure measure(const SphereDesc& q, const MeasureFrame& f, const Data&) {
        Measure m;
        const Vec3d a0 = f.vector({q.radius, 0, 0}), a1 = f.vector({0, q.radius, 0}), a2 = f.vector({0, 0, q.radius});
        detail::extend_centred(m.box, f.point(q.centre), detail::half_widths({a0, a1, a2}));
        m.area = f.li.similarity ? 4 * kPi * q.radius * q.radius * f.li.scale2
                                 : detail::image_ellipsoid_area(detail::from_columns(a0, a1, a2));
        return m;
    }
};

/// `cyl b t r` (open) and `ccyl b t r` (capped), counted apart.
template <>
struct PrimitiveTraits<CylinderDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "cylinder";
    static constexpr std::array<PrimitiveCount, 2> counts{{{"cylinders", "cylinders"}, {"closed_cylinders", "closed cylinders"}}};
    static constexpr PrimType traced = PrimType::cylinder;
    static constexpr bool bump_maps = false;

    static std::size_t count_kind(const CylinderDesc& x) { return x.capped ? 1 : 0; }
    static bool absorbs(const Transform& t) { return detail::is_similarity(t); }
    static void content_box(Bbox3<double>& b, const CylinderDesc& x, const SceneDescription& d, const Data&) {
        detail::extend_ball(b, detail::vertex_or_origin(d, x.base), x.radius);
        detail::extend_ball(b, detail::vertex_or_origin(d, x.top), x.radius);
    }
    static void convert(const CylinderDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const Vec3r b(f.t.apply_point(f.vertex(x.base))), tp(f.t.apply_point(f.vertex(x.top)));
        const Real r = Real(x.radius * f.s);
        f.check(name, i, Cylinder::invalid(b, tp, r));
        ps.add(Cylinder{b, tp, r, x.tag.material, x.capped});
    }
    static Measure measure(const CylinderDesc& q, const MeasureFrame& f, const Data&) {
        Measure m;
        const Vec3d axis = f.d.vertices[q.top] - f.d.vertices[q.base];
        Vec3d u, v;
        detail::basis(normalize(axis), u, v);
        const Vec3d mu = f.vector(u) * q.radius, mv = f.vector(v) * q.radius, ma = f.vector(axis);
        const Vec3d h = detail::half_widths({mu, mv});
        detail::extend_centred(m.box, f.point(q.base), h);
        detail::extend_centred(m.box, f.point(q.top), h);
        double wall;
        if (f.li.similarity) {
            wall = kTwoPi * q.radius * length(axis) * f.li.scale2;
        } else {  // periodic trapezoid rule: |dP/dtheta x dP/dh| over the wall
            const int n = 512;
            wall = 0;
            for (int i = 0; i < n; ++i) {
                const double th = kTwoPi * i / n;
                wall += length(cross(mv * std::cos(th) - mu * std::sin(th), ma));
            }
            wall *= kTwoPi / n;
        }
        const double caps = q.capped ? 2 * kPi * length(cross(mu, mv)) : 0.0;
        m.area = wall + caps;
        return m;
    }
};

/// `ell b ax ay az`: axis-aligned, resting on its base vertex.
template <>
struct PrimitiveTraits<EllipsoidDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "ellipsoid";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"ellipsoids", "ellipsoids"}}};
    static constexpr PrimType traced = PrimType::ellipsoid;
    static constexpr bool bump_maps = false;

    /// A similarity that is also an axis scale: the semi-axes stay along the axes.
    static bool absorbs(const Transform& t) { return detail::is_similarity(t) && detail::is_axis_scale(t); }
    static void content_box(Bbox3<double>& b, const EllipsoidDesc& e, const SceneDescription& d, const Data&) {
        const Vec3d c = detail::vertex_or_origin(d, e.base) + Vec3d(0, 0, e.semi_axes.z);
        b.extend(c - abs(e.semi_axes));
        b.extend(c + abs(e.semi_axes));
    }
    static void convert(const EllipsoidDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const Vec3d c = f.vertex(x.base) + Vec3d(0, 0, x.semi_axes.z);
        const Vec3r cr(f.t.apply_point(c));
        const Vec3r ax(Real(std::abs(f.t.m[0] * x.semi_axes.x)), Real(std::abs(f.t.m[4] * x.semi_axes.y)),
                       Real(std::abs(f.t.m[8] * x.semi_axes.z)));
        f.check(name, i, Ellipsoid::invalid(cr, ax));
        ps.add(Ellipsoid{cr, ax, x.tag.material});
    }
    static Measure measure(const EllipsoidDesc& q, const MeasureFrame& f, const Data&) {
        Measure m;
        const Vec3d a0 = f.vector({q.semi_axes.x, 0, 0}), a1 = f.vector({0, q.semi_axes.y, 0}),
                    a2 = f.vector({0, 0, q.semi_axes.z});
        detail::extend_centred(m.box, f.point(q.base) + f.vector({0, 0, q.semi_axes.z}), detail::half_widths({a0, a1, a2}));
        m.area = detail::image_ellipsoid_area(detail::from_columns(a0, a1, a2));
        return m;
    }
};

/// `spheroid b t r`: axis from base to tip, equatorial radius.
template <>
struct PrimitiveTraits<SpheroidDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "spheroid";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"spheroids", "spheroids"}}};
    static constexpr PrimType traced = PrimType::spheroid;
    static constexpr bool bump_maps = false;

    static bool absorbs(const Transform& t) { return detail::is_similarity(t); }
    static void content_box(Bbox3<double>& b, const SpheroidDesc& x, const SceneDescription& d, const Data&) {
        detail::extend_ball(b, detail::vertex_or_origin(d, x.base), x.radius);
        detail::extend_ball(b, detail::vertex_or_origin(d, x.tip), x.radius);
    }
    static void convert(const SpheroidDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, PrimitiveSet& ps) {
        const Vec3r b(f.t.apply_point(f.vertex(x.base))), tp(f.t.apply_point(f.vertex(x.tip)));
        const Real r = Real(x.radius * f.s);
        f.check(name, i, Spheroid::invalid(b, tp, r));
        ps.add(Spheroid{b, tp, r, x.tag.material});
    }
    static Measure measure(const SpheroidDesc& q, const MeasureFrame& f, const Data&) {
        Measure m;
        const Vec3d b = f.d.vertices[q.base], t = f.d.vertices[q.tip];
        const Vec3d half = (t - b) * 0.5;
        Vec3d u, v;
        detail::basis(normalize(half), u, v);
        const Vec3d a0 = f.vector(u) * q.radius, a1 = f.vector(v) * q.radius, a2 = f.vector(half);
        detail::extend_centred(m.box, f.T.apply_point((b + t) * 0.5), detail::half_widths({a0, a1, a2}));
        m.area = detail::image_ellipsoid_area(detail::from_columns(a0, a1, a2));
        return m;
    }
};

/// `plane n p`: infinite, so outside every hierarchy; one world plane per rendered instance of
/// its group (step 4 of build_scene_geometry), any affine map absorbed.
template <>
struct PrimitiveTraits<PlaneDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "plane";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"planes", "planes"}}};
    static constexpr bool infinite = true;

    static void content_box(Bbox3<double>&, const PlaneDesc&, const SceneDescription&, const Data&) {}
    /// frame.t maps to the traced world here.
    static void convert(const PlaneDesc& x, std::uint32_t i, const ConvertFrame& f, const Data&, std::vector<Plane>& out) {
        const Vec3r p(f.t.apply_point(f.vertex(x.point)));
        const Vec3r n(detail::transform_normal(f.t, f.vertex(x.normal)));
        if (const char* msg = Plane::invalid(p, n)) f.fail(f.group.loc, "plane " + std::to_string(i + 1) + ": " + msg);
        out.push_back(Plane::make(p, n, x.tag.material));
    }
    static Measure measure(const PlaneDesc&, const MeasureFrame&, const Data&) { return {}; }
};

/// `dem -filename F ...`: one height field over the raster, read through PrimitiveSources
/// (scene/dem.hpp places it).
template <>
struct PrimitiveTraits<DemDesc> : PrimitiveTraitsBase {
    static constexpr const char* name = "dem";
    static constexpr std::array<PrimitiveCount, 1> counts{{{"dems", "dems"}}};
    static constexpr PrimType traced = PrimType::height_field;
    /// The statistics' note when a rendered DEM's raster was not read.
    static constexpr const char* unmeasured_note =
        "DEM areas are not included (the raster is not read here); bounds use their origin and extent";

    struct Data {
        std::optional<DemRaster> raster;  ///< nodata already filled by `-fill h`
        DemPlacement placement;
        Bbox3<double> box;  ///< dem_box: in the group's content frame
    };
    static Data prepare(const DemDesc& x, const SceneDescription&, const PrimitiveSources& src) {
        Data out;
        if (src.dem_raster) out.raster = src.dem_raster(x);
        if (!out.raster) return out;
        if (!std::isnan(x.fill))  // `-fill h`: nodata becomes height h instead of a hole
            for (float& h : out.raster->heights)
                if (std::isnan(h)) h = float(x.fill);
        out.placement = place_dem(x, *out.raster);
        out.box = dem_box(out.placement, *out.raster);
        return out;
    }
    static bool measured(const Data& data) { return data.raster.has_value(); }
    static bool absorbs(const Transform& t) { return dem_representable(t); }
    static void content_box(Bbox3<double>& b, const DemDesc&, const SceneDescription&, const Data& data) {
        b.extend(data.box);
    }
    static void convert(const DemDesc& x, std::uint32_t, const ConvertFrame& f, const Data& data, PrimitiveSet& ps) {
        if (!data.raster) f.fail(x.loc, "dem '" + x.filename + "': its raster was not read");
        try {
            ps.add(make_height_field(*data.raster, data.placement, f.t, x.tag.material));
        } catch (const std::invalid_argument& e) {
            f.fail(x.loc, std::string("dem '") + x.filename + "': " + e.what());
        }
    }
    /// With the raster: its box (dem_box) transformed, and the sum of its triangles' areas
    /// (height_field.hpp's cells and diagonal, holes skipped) transformed, in double. Without:
    /// the (origin, extent) rectangle at the origin height, and no area.
    static Measure measure(const DemDesc& q, const MeasureFrame& f, const Data& data) {
        Measure m;
        if (!data.raster) {
            m.box.extend(f.T.apply_point(q.origin));
            m.box.extend(f.T.apply_point(q.origin + Vec3d{q.extent_x, q.extent_y, 0}));
            return m;
        }
        const DemRaster& r = *data.raster;
        const DemPlacement& p = data.placement;
        m.box = f.T.apply_box(data.box);
        if (r.cols < 2 || r.rows < 2) return m;
        const std::size_t nx = std::size_t(r.cols);
        std::vector<Vec3d> above(nx), below(nx);  // rows j and j + 1, mapped
        auto row = [&](int j, std::vector<Vec3d>& out) {
            for (int i = 0; i < r.cols; ++i) {
                const float h = r.at(i, j);
                out[std::size_t(i)] = std::isnan(h) ? Vec3d(std::numeric_limits<double>::quiet_NaN())
                                                    : f.T.apply_point({p.x0 + (i + 0.5) * p.dx, p.y0 + (j + 0.5) * p.dy,
                                                                       p.z_offset + p.vertical_scale * double(h)});
            }
        };
        row(0, above);
        for (int j = 0; j + 1 < r.rows; ++j) {
            row(j + 1, below);
            for (std::size_t i = 0; i + 1 < nx; ++i) {
                const Vec3d a = above[i], b = above[i + 1], c = below[i + 1], d = below[i];
                if (std::isnan(a.z) || std::isnan(b.z) || std::isnan(c.z) || std::isnan(d.z)) continue;  // a hole
                m.area += 0.5 * (length(cross(b - a, c - a)) + length(cross(c - a, d - a)));
            }
            std::swap(above, below);
        }
        return m;
    }
};

// ---------------------------------------------------------------------------------------------

/// Each primitive type's per-item data (PrimitiveTraits<D>::Data, from its prepare), one list
/// per type of PrimitiveDescs (empty for types without data).
template <class L>
struct PrimitiveDataLists;
template <class... D>
struct PrimitiveDataLists<TypeList<D...>> {
    std::tuple<std::vector<typename PrimitiveTraits<D>::Data>...> lists;

    /// Runs every type's prepare over its list, in the order of PrimitiveDescs. With `groups`
    /// (one flag per group, e.g. rendered_groups), only over the items of flagged groups: the
    /// others keep empty data (a DEM that is never rendered is never read).
    void prepare(const SceneDescription& d, const PrimitiveSources& src, const std::vector<char>* groups = nullptr) {
        for_each_type<TypeList<D...>>([&]<class P>() {
            if constexpr (requires { PrimitiveTraits<P>::prepare(std::declval<const P&>(), d, src); }) {
                auto& out = std::get<type_index_v<P, TypeList<D...>>>(lists);
                for (const P& x : primitives_of<P>(d)) {
                    const bool wanted = !groups || (x.tag.group < groups->size() && (*groups)[x.tag.group]);
                    out.push_back(wanted ? PrimitiveTraits<P>::prepare(x, d, src) : typename PrimitiveTraits<P>::Data{});
                }
            }
        });
    }
    template <class P>
    const typename PrimitiveTraits<P>::Data& of(std::uint32_t i) const {
        static const typename PrimitiveTraits<P>::Data none{};
        const auto& v = std::get<type_index_v<P, TypeList<D...>>>(lists);
        return i < v.size() ? v[i] : none;
    }
};
/// The per-item data of every primitive type of the description.
using PrimitiveData = PrimitiveDataLists<PrimitiveDescs>;

}  // namespace ararat
