#pragma once
/// \file
/// From a parsed scene (SceneDescription) to the traced SceneGeometry.
///
/// Groups and clones (docs/scene-format.md; semantics as documented in io/scene_reader.hpp):
/// - A group's transform maps its contents into its parent's coordinates; a clone maps its
///   target group (with the target's own transform, without its ancestors') into the
///   coordinates of the group the clone statement is in.
/// - A prototype is the content frame of one group: the primitives of that group and of its
///   non-`#define` descendants, flattened with their relative transforms (the user's boxes are
///   not trusted as a hierarchy: a flat file of a million leaves and a well-grouped one give
///   the same tree), plus instances for clones found there. Only groups reached from the root
///   through clones become prototypes: a `#define` group nobody clones is never built.
/// - A non-`#define` group that is also cloned is rendered in place as an instance of its own
///   prototype, so it is stored once. A group whose relative transform the primitives cannot
///   absorb (a non-similarity for discs, spheres, cylinders, spheroids; anything but an
///   axis-aligned scale for ellipsoids) is also kept as an instance: instances take any
///   invertible affine map.
/// - Every prototype is re-centred: its primitives are stored relative to the centre of its
///   bounds rounded to `recentre_grid_m` (the root's centre is the scene offset), computed in
///   double before the conversion to Real, so UTM-sized coordinates keep millimetre leaves.
/// - Infinite planes are kept out of the hierarchies; a plane inside a cloned group gives one
///   world plane per rendered instance.
/// - A `dem` object becomes one height-field primitive (scene/dem.hpp, geometry/height_field.hpp)
///   whose raster BuildSceneOptions::load_dem reads. A group transform that is not an
///   axis-aligned scale (with a positive vertical one) plus a translation keeps it as an
///   instance.
/// Errors: ararat::GeometryError "file:line: message" (the line of the primitive's `!{` group
/// box, or of the clone, or of the `dem` statement) for degenerate primitives after conversion,
/// clone recursion, nesting deeper than kMaxInstanceDepth, and rasters that cannot be read or
/// held (the reader's message after the `dem` line).
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "ararat/accel/executor.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/scene/dem.hpp"
#include "ararat/scene/scene_description.hpp"
#include "ararat/scene/traceable.hpp"

namespace ararat {

struct BuildSceneOptions {
    accel::BvhBuildOptions bvh;
    /// Prototype centres (and the scene offset) are rounded to this grid, metres; 0 turns
    /// re-centring off (traced coordinates = file coordinates).
    double recentre_grid_m = 1.0;
    /// Reads the raster of a `dem` object (io::read_dem_raster; throws ararat::Error naming the
    /// file). Scenes with `dem` objects need it.
    std::function<DemRaster(const DemDesc&)> load_dem;
    /// Optional check of a raster against what else the scene says of it (e.g. that a class
    /// raster is on the DEM's grid); throws ararat::Error or std::exception with a message.
    std::function<void(const DemDesc&, const DemRaster&)> check_dem;
};

namespace detail {

/// Linear part M of t with M^T M = s^2 I (to 1e-9 relative): a rotation/reflection times a
/// uniform scale s, which maps a disc, sphere, cylinder or spheroid to one of the same kind.
inline bool is_similarity(const Transform& t, double& s) {
    const auto& m = t.m;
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

class GeometryPlanner {
public:
    /// dem_boxes: the box of each `dem` object in its group's frame (scene/dem.hpp), or empty
    /// if the scene has none.
    explicit GeometryPlanner(const SceneDescription& d, std::vector<Bbox3<double>> dem_boxes = {})
        : d_(d), dem_boxes_(std::move(dem_boxes)) {
        const std::size_t ng = d.groups.size();
        groups_.resize(ng);
        auto index = [&](const auto& v, auto member) {
            for (std::uint32_t i = 0; i < v.size(); ++i) {
                const std::uint32_t g = v[i].tag.group;
                if (g >= ng) throw GeometryError(file0(), 0, "primitive in a group that does not exist");
                (groups_[g].*member).push_back(i);
            }
        };
        index(d.triangles, &GroupPrims::triangles);
        index(d.discs, &GroupPrims::discs);
        index(d.spheres, &GroupPrims::spheres);
        index(d.cylinders, &GroupPrims::cylinders);
        index(d.ellipsoids, &GroupPrims::ellipsoids);
        index(d.spheroids, &GroupPrims::spheroids);
        index(d.planes, &GroupPrims::planes);
        index(d.dems, &GroupPrims::dems);
        for (std::uint32_t i = 0; i < d.clones.size(); ++i) {
            const auto& c = d.clones[i];
            if (c.group >= ng || c.target >= ng) throw GeometryError(where(c.loc), 0, "clone of an unknown group");
            groups_[c.group].clones.push_back(i);
            groups_[c.target].cloned = true;
        }
        for (auto& g : groups_) g.local_box = Bbox3<double>{};
        for (std::uint32_t g = 0; g < ng; ++g) groups_[g].local_box = point_box(g);
    }

    struct PlacedInstance {
        std::uint32_t plan;
        Transform local_to_parent;  // child content frame -> this plan's frame (before centring)
        SourceLoc loc;
    };
    struct Member {
        std::uint32_t group;
        Transform to_plan;  // group content frame -> plan frame (before centring)
    };
    struct Plan {
        std::uint32_t group = kNone;  // kNone: the world plan
        std::vector<Member> members;
        std::vector<PlacedInstance> instances;
        bool done = false;
        int height = 0;
        SourceLoc deepest;  // a clone on the deepest chain below
        Bbox3<double> box;      // approximate bounds (for centring), plan frame
        Vec3d centre{0, 0, 0};
        bool has_planes = false;  // here or below
        std::uint32_t order = 0;  // position children-first
    };

    /// Plans the world (index 0) and every prototype reachable from it; fills order_.
    void plan() {
        plans_.push_back(Plan{});
        const GroupDesc& root = d_.groups[0];
        place(0, 0, root.transform, root.loc);
        finish(0);
    }

    const SceneDescription& d_;
    std::vector<Bbox3<double>> dem_boxes_;
    struct GroupPrims {
        std::vector<std::uint32_t> triangles, discs, spheres, cylinders, ellipsoids, spheroids, planes, dems, clones;
        bool cloned = false;
        Bbox3<double> local_box;
        bool has_round() const {
            return !discs.empty() || !spheres.empty() || !cylinders.empty() || !spheroids.empty() ||
                   !ellipsoids.empty();
        }
    };
    std::vector<GroupPrims> groups_;
    std::vector<Plan> plans_;
    std::vector<std::uint32_t> plan_of_group_;
    std::vector<std::uint32_t> order_;  // plan indices, children first, world last

    std::string file0() const { return d_.files.empty() ? std::string("<scene>") : d_.files[0]; }
    std::string where(const SourceLoc& l) const {
        return l.file < d_.files.size() ? d_.files[l.file] : file0();
    }
    [[noreturn]] void fail(const SourceLoc& l, const std::string& msg) const {
        throw GeometryError(where(l), int(l.line), msg);
    }

private:
    /// Box of the positions a group's own primitives use (radii included), content frame.
    Bbox3<double> point_box(std::uint32_t g) const {
        Bbox3<double> b;
        const auto& gp = groups_[g];
        auto v = [&](std::uint32_t i) -> Vec3d { return i < d_.vertices.size() ? d_.vertices[i] : Vec3d{}; };
        auto ball = [&](Vec3d c, double r) { b.extend(c - Vec3d(std::abs(r))); b.extend(c + Vec3d(std::abs(r))); };
        for (auto i : gp.triangles) for (auto k : d_.triangles[i].v) b.extend(v(k));
        for (auto i : gp.discs) ball(v(d_.discs[i].centre), d_.discs[i].radius);
        for (auto i : gp.spheres) ball(v(d_.spheres[i].centre), d_.spheres[i].radius);
        for (auto i : gp.cylinders) { ball(v(d_.cylinders[i].base), d_.cylinders[i].radius); ball(v(d_.cylinders[i].top), d_.cylinders[i].radius); }
        for (auto i : gp.ellipsoids) {
            const auto& e = d_.ellipsoids[i];
            const Vec3d c = v(e.base) + Vec3d(0, 0, e.semi_axes.z);
            b.extend(c - abs(e.semi_axes));
            b.extend(c + abs(e.semi_axes));
        }
        for (auto i : gp.spheroids) { ball(v(d_.spheroids[i].base), d_.spheroids[i].radius); ball(v(d_.spheroids[i].tip), d_.spheroids[i].radius); }
        for (auto i : gp.dems)
            if (i < dem_boxes_.size()) b.extend(dem_boxes_[i]);
        return b;
    }

    bool representable(std::uint32_t g, const Transform& t) const {
        const auto& gp = groups_[g];
        if (!gp.dems.empty() && !dem_representable(t)) return false;
        if (!gp.has_round()) return true;
        double s;
        if (!is_similarity(t, s)) return false;
        return gp.ellipsoids.empty() || is_axis_scale(t);
    }

    /// Group c's contents go into plan p with transform t (c content -> p frame): flattened,
    /// or as an instance of c's own prototype when c is cloned elsewhere or t cannot be
    /// absorbed by c's primitives.
    void place(std::uint32_t p, std::uint32_t c, const Transform& t, const SourceLoc& loc) {
        if (groups_[c].cloned || !representable(c, t)) {
            const std::uint32_t child = prototype_of(c, loc);
            plans_[p].instances.push_back({child, t, loc});
        } else {
            visit(p, c, t);
        }
    }

    void visit(std::uint32_t p, std::uint32_t h, const Transform& t) {
        plans_[p].members.push_back({h, t});
        for (std::uint32_t c : d_.groups[h].children) {
            if (c >= d_.groups.size()) fail(d_.groups[h].loc, "group refers to an unknown sub-group");
            if (d_.groups[c].is_definition) continue;  // rendered only through clones
            place(p, c, t * d_.groups[c].transform, d_.groups[c].loc);
        }
        for (std::uint32_t k : groups_[h].clones) {
            const CloneDesc& cl = d_.clones[k];
            const std::uint32_t child = prototype_of(cl.target, cl.loc);
            plans_[p].instances.push_back({child, t * cl.transform * d_.groups[cl.target].transform, cl.loc});
        }
    }

    std::uint32_t prototype_of(std::uint32_t g, const SourceLoc& loc) {
        if (plan_of_group_.empty()) plan_of_group_.assign(d_.groups.size(), kNone);
        if (plan_of_group_[g] != kNone) {
            if (!plans_[plan_of_group_[g]].done)
                fail(loc, "clone of group '" + d_.groups[g].name + "' inside itself (recursion)");
            return plan_of_group_[g];
        }
        const auto p = std::uint32_t(plans_.size());
        plans_.push_back(Plan{});
        plans_[p].group = g;
        plan_of_group_[g] = p;
        visit(p, g, Transform::identity());
        finish(p);
        return p;
    }

    /// Children are finished: height, approximate box, planes flag, children-first order.
    void finish(std::uint32_t p) {
        Plan& pl = plans_[p];
        for (const Member& m : pl.members) {
            pl.box.extend(m.to_plan.apply_box(groups_[m.group].local_box));
            if (!groups_[m.group].planes.empty()) pl.has_planes = true;
        }
        for (const PlacedInstance& in : pl.instances) {
            const Plan& c = plans_[in.plan];
            if (c.height + 1 > pl.height) {
                pl.height = c.height + 1;
                pl.deepest = c.height > 0 ? c.deepest : in.loc;
            }
            pl.box.extend(in.local_to_parent.apply_box(c.box));
            pl.has_planes = pl.has_planes || c.has_planes;
        }
        if (pl.height > kMaxInstanceDepth)
            fail(pl.deepest, "clones nested deeper than " + std::to_string(kMaxInstanceDepth) + " levels");
        pl.done = true;
        pl.order = std::uint32_t(order_.size());
        order_.push_back(p);
    }
};

}  // namespace detail

/// Builds the traced geometry of a parsed scene (see the file comment). Hierarchies are built
/// in parallel through exec. Throws ararat::GeometryError.
template <class Exec = accel::SerialExecutor>
SceneGeometry build_scene_geometry(const SceneDescription& d, const BuildSceneOptions& o = {},
                                   const Exec& exec = {}) {
    if (d.groups.empty()) return {};
    // Step 0: the DEMs' rasters, placements and boxes (in their groups' frames).
    std::vector<DemRaster> rasters(d.dems.size());
    std::vector<DemPlacement> placements(d.dems.size());
    std::vector<Bbox3<double>> dem_boxes(d.dems.size());
    for (std::size_t i = 0; i < d.dems.size(); ++i) {
        const DemDesc& dem = d.dems[i];
        const std::string file = dem.loc.file < d.files.size() ? d.files[dem.loc.file] : "<scene>";
        if (!o.load_dem)
            throw GeometryError(file, int(dem.loc.line), "dem objects need a raster reader, and this program has none "
                                                         "(build with the GDAL adapter)");
        try {
            rasters[i] = o.load_dem(dem);
            if (o.check_dem) o.check_dem(dem, rasters[i]);
            if (!std::isnan(dem.fill))  // `-fill h`: nodata becomes height h instead of a hole
                for (float& h : rasters[i].heights)
                    if (std::isnan(h)) h = float(dem.fill);
        } catch (const std::exception& e) {
            throw GeometryError(file, int(dem.loc.line), std::string("dem: ") + e.what());
        }
        placements[i] = place_dem(dem, rasters[i]);
        dem_boxes[i] = dem_box(placements[i], rasters[i]);
    }
    // Step 1: plan prototypes (which groups, flattened or instanced, with what transforms).
    detail::GeometryPlanner pl(d, dem_boxes);
    pl.plan();
    auto& plans = pl.plans_;
    // Step 2: centres (children first; the world's centre is the scene offset).
    auto round_grid = [&](double v) { return o.recentre_grid_m > 0 ? std::round(v / o.recentre_grid_m) * o.recentre_grid_m : 0.0; };
    for (auto& p : plans) {
        if (!p.box.empty()) {
            const Vec3d c = p.box.center();
            p.centre = {round_grid(c.x), round_grid(c.y), round_grid(c.z)};
        }
    }
    const Vec3d offset = plans[0].centre;
    // Step 3: convert primitives into each prototype's centred frame, validating them.
    auto vertex = [&](std::uint32_t i, const SourceLoc& loc) -> const Vec3d& {
        if (i >= d.vertices.size()) pl.fail(loc, "vertex index out of range");
        return d.vertices[i];
    };
    std::vector<PrototypeParts> parts(plans.size());
    std::vector<Plane> planes;
    const bool have_normals = !d.vertex_normals.empty();
    const bool have_uv = !d.vertex_uv.empty();  // `!local u v`: per-vertex (u,v) of facets
    for (std::uint32_t idx : pl.order_) {
        const auto& plan = plans[idx];
        PrototypeParts& out = parts[plans[idx].order];
        const Transform to_centre = Transform::translate(-plan.centre);
        for (const auto& m : plan.members) {
            const auto& gp = pl.groups_[m.group];
            const GroupDesc& gd = d.groups[m.group];
            const Transform t = to_centre * m.to_plan;
            double s = 1;
            detail::is_similarity(t, s);
            auto check = [&](const char* what, std::uint32_t k, const char* msg) {
                if (msg)
                    pl.fail(gd.loc, std::string(what) + " " + std::to_string(k + 1) +
                                        (gd.name.empty() ? std::string() : " in group '" + gd.name + "'") +
                                        ": " + msg);
            };
            PrimitiveSet& ps = out.primitives;
            ps.reserve(PrimType::triangle, ps.count(PrimType::triangle) + gp.triangles.size());
            ps.reserve(PrimType::disc, ps.count(PrimType::disc) + gp.discs.size());
            for (auto i : gp.triangles) {
                const auto& tr = d.triangles[i];
                Vec3r v[3];
                for (int k = 0; k < 3; ++k) v[k] = Vec3r(t.apply_point(vertex(tr.v[k], gd.loc)));
                check("triangle", i, Triangle::invalid(v[0], v[1], v[2]));
                const Triangle tri{v[0], v[1], v[2], tr.tag.material};
                bool normals = false;
                std::array<Vec3r, 3> n{};
                if (have_normals) {
                    normals = true;
                    for (int k = 0; k < 3; ++k) {
                        const Vec3d nk = tr.v[k] < d.vertex_normals.size() ? d.vertex_normals[tr.v[k]] : Vec3d(NAN);
                        if (!is_finite(nk) || length_squared(nk) == 0) { normals = false; break; }
                        n[std::size_t(k)] = Vec3r(normalize(detail::transform_normal(t, nk)));
                    }
                }
                int n_uv = 0;
                std::array<Vec2r, 3> uv{};
                for (int k = 0; have_uv && k < 3; ++k) {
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
                    check("triangle", i, msg.c_str());
                }
                ps.add(tri, normals ? &n : nullptr, has_uv ? &uv : nullptr);
            }
            for (auto i : gp.discs) {
                const auto& x = d.discs[i];
                const Vec3r c(t.apply_point(vertex(x.centre, gd.loc)));
                const Vec3d nd = detail::transform_normal(t, vertex(x.normal, gd.loc));
                const Vec3r n(length_squared(nd) > 0 ? normalize(nd) : nd);
                const Real r = Real(x.radius * s);
                check("disc", i, Disc::invalid(c, n, r));
                ps.add(Disc::make(c, n, r, x.tag.material));
            }
            // bump maps need the surface derivatives, which facets, discs and planes provide
            auto no_bump = [&](const char* what, std::uint32_t k, const PrimTag& tag) {
                if (tag.material < d.materials.size() && d.materials[tag.material].kind == MaterialDesc::Kind::bump)
                    check(what, k, "has a bump-mapped material: bump maps apply to facets, discs and planes only");
            };
            for (auto i : gp.spheres) no_bump("sphere", i, d.spheres[i].tag);
            for (auto i : gp.cylinders) no_bump("cylinder", i, d.cylinders[i].tag);
            for (auto i : gp.ellipsoids) no_bump("ellipsoid", i, d.ellipsoids[i].tag);
            for (auto i : gp.spheroids) no_bump("spheroid", i, d.spheroids[i].tag);
            for (auto i : gp.spheres) {
                const auto& x = d.spheres[i];
                const Vec3r c(t.apply_point(vertex(x.centre, gd.loc)));
                const Real r = Real(x.radius * s);
                check("sphere", i, Sphere::invalid(c, r));
                ps.add(Sphere{c, r, x.tag.material});
            }
            for (auto i : gp.cylinders) {
                const auto& x = d.cylinders[i];
                const Vec3r b(t.apply_point(vertex(x.base, gd.loc))), tp(t.apply_point(vertex(x.top, gd.loc)));
                const Real r = Real(x.radius * s);
                check("cylinder", i, Cylinder::invalid(b, tp, r));
                ps.add(Cylinder{b, tp, r, x.tag.material, x.capped});
            }
            for (auto i : gp.ellipsoids) {
                const auto& x = d.ellipsoids[i];
                const Vec3d c = vertex(x.base, gd.loc) + Vec3d(0, 0, x.semi_axes.z);
                const Vec3r cr(t.apply_point(c));
                const Vec3r ax(Real(std::abs(t.m[0] * x.semi_axes.x)), Real(std::abs(t.m[4] * x.semi_axes.y)),
                               Real(std::abs(t.m[8] * x.semi_axes.z)));
                check("ellipsoid", i, Ellipsoid::invalid(cr, ax));
                ps.add(Ellipsoid{cr, ax, x.tag.material});
            }
            for (auto i : gp.spheroids) {
                const auto& x = d.spheroids[i];
                const Vec3r b(t.apply_point(vertex(x.base, gd.loc))), tp(t.apply_point(vertex(x.tip, gd.loc)));
                const Real r = Real(x.radius * s);
                check("spheroid", i, Spheroid::invalid(b, tp, r));
                ps.add(Spheroid{b, tp, r, x.tag.material});
            }
            for (auto i : gp.dems) {
                const DemDesc& x = d.dems[i];
                try {
                    ps.add(make_height_field(rasters[i], placements[i], t, x.tag.material));
                } catch (const std::invalid_argument& e) {
                    pl.fail(x.loc, std::string("dem '") + x.filename + "': " + e.what());
                }
            }
        }
        for (const auto& in : plan.instances) {
            const auto& child = plans[in.plan];
            if (child.box.empty() && !child.has_planes) continue;  // nothing to render
            const Transform l2p = to_centre * in.local_to_parent * Transform::translate(child.centre);
            if (!(std::abs(l2p.determinant()) > 0) || !std::isfinite(l2p.determinant()))
                pl.fail(in.loc, "singular clone transform");
            out.instances.push_back({child.order, l2p});
        }
    }
    // Step 4: world planes: every plane of every rendered group, mapped to traced coordinates.
    struct Frame {
        std::uint32_t plan;
        Transform to_world;  // plan's centred frame -> traced world
        int depth;
    };
    std::vector<Frame> todo{{0, Transform::identity(), 0}};
    while (!todo.empty()) {
        const Frame f = todo.back();
        todo.pop_back();
        const auto& plan = plans[f.plan];
        if (!plan.has_planes) continue;
        const Transform to_centre = Transform::translate(-plan.centre);
        for (const auto& m : plan.members) {
            const GroupDesc& gd = d.groups[m.group];
            const Transform t = f.to_world * to_centre * m.to_plan;
            for (auto i : pl.groups_[m.group].planes) {
                const auto& x = d.planes[i];
                const Vec3r p(t.apply_point(vertex(x.point, gd.loc)));
                const Vec3r n(detail::transform_normal(t, vertex(x.normal, gd.loc)));
                if (const char* msg = Plane::invalid(p, n))
                    pl.fail(gd.loc, "plane " + std::to_string(i + 1) + ": " + msg);
                planes.push_back(Plane::make(p, n, x.tag.material));
            }
        }
        for (const auto& in : plan.instances)
            todo.push_back({in.plan, f.to_world * to_centre * in.local_to_parent * Transform::translate(plans[in.plan].centre),
                            f.depth + 1});
    }
    // Step 5: hierarchies.
    return SceneGeometry::assemble(std::move(parts), std::move(planes), offset, o.bvh, exec);
}

}  // namespace ararat
