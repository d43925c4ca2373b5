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
///   through clones become prototypes: a `#define` group nobody clones is never built, its
///   primitives are not indexed and its DEMs' rasters are not read (rendered_groups).
/// - User boxes cost about nothing: a flattened group is one Member (its transform to the
///   prototype) and a range of the planner's per-type index lists, which are filled for all
///   groups at once (no allocation per group); boxed and flat leaves give the same prototype.
/// - A non-`#define` group that is also cloned (by a clone in a rendered group) is rendered in
///   place as an instance of its own prototype, so it is stored once. A group whose relative
///   transform the primitives cannot absorb (a non-similarity for discs, spheres, cylinders, spheroids; anything but an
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
/// Nothing here names a primitive type but step 0 (the DEMs' raster reader): the planner and the conversion loop over PrimitiveDescs
/// (scene_description.hpp) and call each type's PrimitiveTraits (primitive_traits.hpp): its
/// prepared data (step 0), content box, which transforms it absorbs, and its conversion.
/// Errors: ararat::GeometryError "file:line: message" (the line of the primitive's `!{` group
/// box, or of the clone, or of the `dem` statement) for degenerate primitives after conversion,
/// clone recursion, nesting deeper than kMaxInstanceDepth, and rasters that cannot be read or
/// held (the reader's message after the `dem` line).
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <memory>
#include <optional>
#include <span>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "ararat/accel/executor.hpp"
#include "ararat/core/error.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/core/type_list.hpp"
#include "ararat/scene/dem.hpp"
#include "ararat/scene/primitive_traits.hpp"
#include "ararat/scene/scene_description.hpp"
#include "ararat/scene/traceable.hpp"

namespace ararat {

struct BuildSceneOptions {
    accel::BvhBuildOptions bvh;
    /// Prototype centres (and the scene offset) are rounded to this grid, metres; 0 turns
    /// re-centring off (traced coordinates = file coordinates).
    double recentre_grid_m = 1.0;
    /// Reads the raster of a `dem` object (io::read_dem_raster; throws ararat::Error naming the
    /// file). Scenes with `dem` objects need it, except for DEMs given in memory
    /// (DemDesc::raster), which are used as they are.
    std::function<DemRaster(const DemDesc&)> load_dem;
    /// Optional check of a raster against what else the scene says of it (e.g. that a class
    /// raster is on the DEM's grid); throws ararat::Error or std::exception with a message.
    std::function<void(const DemDesc&, const DemRaster&)> check_dem;
};

namespace detail {


class GeometryPlanner {
public:
    /// data: the primitives' prepared data (a DEM's box in its group's frame); rendered: one
    /// flag per group (rendered_groups). Only rendered groups are indexed and boxed: what
    /// `#define` groups nobody clones hold costs one pass over the primitive lists.
    GeometryPlanner(const SceneDescription& d, const PrimitiveData& data, std::vector<char> rendered)
        : d_(d), data_(data), rendered_(std::move(rendered)) {
        const std::size_t ng = d.groups.size();
        for_each_type<PrimitiveDescs>([&]<class P>() {
            prims_[type_index_v<P, PrimitiveDescs>] = GroupIndex(ng, primitives_of<P>(d), [&](const P& x) {
                const std::uint32_t g = x.tag.group;
                if (g >= ng) throw GeometryError(file0(), 0, "primitive in a group that does not exist");
                return rendered_[g] ? g : kNone;
            });
        });
        for (const auto& c : d.clones)
            if (c.group >= ng || c.target >= ng) throw GeometryError(where(c.loc), 0, "clone of an unknown group");
        cloned_.assign(ng, 0);
        for (const auto& c : d.clones)
            if (rendered_[c.group]) cloned_[c.target] = 1;
        clones_ = GroupIndex(ng, d.clones, [&](const CloneDesc& c) { return rendered_[c.group] ? c.group : kNone; });
        local_box_.resize(ng);
        for (std::uint32_t g = 0; g < ng; ++g)
            if (rendered_[g]) local_box_[g] = point_box(g);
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
        bool has_planes = false;  // infinite primitives (planes), here or below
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
    const PrimitiveData& data_;
    /// Items of one list (primitives of one type, or clones) by group, in list order: the
    /// items of group g are at(g); items whose group() is kNone are left out. One allocation
    /// for all groups, none for an empty list.
    struct GroupIndex {
        std::vector<std::uint32_t> start;  // per group, and one past the last (empty: no items)
        std::vector<std::uint32_t> items;
        GroupIndex() = default;
        template <class T, class F>
        GroupIndex(std::size_t ng, const std::vector<T>& list, F&& group) {
            if (list.empty()) return;
            start.assign(ng + 1, 0);
            std::vector<std::uint32_t> of(list.size());
            for (std::size_t i = 0; i < list.size(); ++i)
                if ((of[i] = group(list[i])) != kNone) ++start[of[i] + 1];
            for (std::size_t g = 0; g < ng; ++g) start[g + 1] += start[g];
            items.resize(start[ng]);
            std::vector<std::uint32_t> next(start.begin(), start.end() - 1);
            for (std::uint32_t i = 0; i < list.size(); ++i)
                if (of[i] != kNone) items[next[of[i]]++] = i;
        }
        std::span<const std::uint32_t> at(std::uint32_t g) const {
            return start.empty() ? std::span<const std::uint32_t>{}
                                 : std::span<const std::uint32_t>(items.data() + start[g], start[g + 1] - start[g]);
        }
    };
    std::vector<char> rendered_;  // per group (rendered_groups)
    std::vector<char> cloned_;    // per group: a clone in a rendered group names it
    GroupIndex clones_;
    std::array<GroupIndex, PrimitiveDescs::size> prims_;
    std::vector<Bbox3<double>> local_box_;  // per rendered group: point_box

    /// Group g's own primitives of type P: indices into primitives_of<P>, in its order.
    template <class P>
    std::span<const std::uint32_t> of(std::uint32_t g) const { return prims_[type_index_v<P, PrimitiveDescs>].at(g); }
    bool has_infinite(std::uint32_t g) const {
        bool any = false;
        for_each_type<PrimitiveDescs>([&]<class P>() {
            if constexpr (PrimitiveTraits<P>::infinite) any = any || !of<P>(g).empty();
        });
        return any;
    }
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
        for_each_type<PrimitiveDescs>([&]<class P>() {
            for (auto i : of<P>(g))
                PrimitiveTraits<P>::content_box(b, primitives_of<P>(d_)[i], d_, data_.of<P>(i));
        });
        return b;
    }

    /// Whether every primitive of group g can absorb t (else g becomes an instance).
    bool representable(std::uint32_t g, const Transform& t) const {
        bool ok = true;
        for_each_type<PrimitiveDescs>([&]<class P>() {
            if (ok && !of<P>(g).empty()) ok = PrimitiveTraits<P>::absorbs(t);
        });
        return ok;
    }

    /// Group c's contents go into plan p with transform t (c content -> p frame): flattened,
    /// or as an instance of c's own prototype when c is cloned elsewhere or t cannot be
    /// absorbed by c's primitives.
    void place(std::uint32_t p, std::uint32_t c, const Transform& t, const SourceLoc& loc) {
        if (cloned_[c] || !representable(c, t)) {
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
        for (std::uint32_t k : clones_.at(h)) {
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
            pl.box.extend(m.to_plan.apply_box(local_box_[m.group]));
            if (has_infinite(m.group)) pl.has_planes = true;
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
    // Step 0: what primitives need from outside, per item (a DEM's raster, placement and box in
    // its group's frame).
    PrimitiveSources src;
    src.dem_raster = [&](const DemDesc& dem) -> std::optional<DemRaster> {
        const std::string file = dem.loc.file < d.files.size() ? d.files[dem.loc.file] : "<scene>";
        if (!o.load_dem && !dem.raster)
            throw GeometryError(file, int(dem.loc.line), "dem objects need a raster reader, and this program has none "
                                                         "(build with the GDAL adapter)");
        try {
            DemRaster r = dem.raster ? *dem.raster : o.load_dem(dem);
            if (o.check_dem) o.check_dem(dem, r);
            return r;
        } catch (const std::exception& e) {
            throw GeometryError(file, int(dem.loc.line), std::string("dem: ") + e.what());
        }
    };
    PrimitiveData data;
    std::vector<char> rendered = rendered_groups(d);
    data.prepare(d, src, &rendered);
    // Step 1: plan prototypes (which groups, flattened or instanced, with what transforms).
    detail::GeometryPlanner pl(d, data, std::move(rendered));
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
    std::vector<PrototypeParts> parts(plans.size());
    std::vector<Plane> planes;
    for (std::uint32_t idx : pl.order_) {
        const auto& plan = plans[idx];
        PrototypeParts& out = parts[plans[idx].order];
        PrimitiveSet& ps = out.primitives;
        const Transform to_centre = Transform::translate(-plan.centre);
        for_each_type<PrimitiveDescs>([&]<class P>() {
            if constexpr (!PrimitiveTraits<P>::infinite) {
                std::size_t n = 0;
                for (const auto& m : plan.members) n += pl.template of<P>(m.group).size();
                if (n) ps.reserve(PrimitiveTraits<P>::traced, ps.count(PrimitiveTraits<P>::traced) + n);
            }
        });
        for (const auto& m : plan.members) {
            const ConvertFrame f(d, d.groups[m.group], to_centre * m.to_plan);
            // bump maps need the surface derivatives, which facets, discs and planes provide; a
            // group's refusals are checked before its first primitive that refuses them is
            // converted
            bool refused = false;
            auto refuse_bump_maps = [&] {
                for_each_type<PrimitiveDescs>([&]<class Q>() {
                    if constexpr (!PrimitiveTraits<Q>::bump_maps)
                        for (auto i : pl.template of<Q>(m.group))
                            if (f.bump_mapped(primitives_of<Q>(d)[i].tag))
                                f.check(PrimitiveTraits<Q>::name, i,
                                        "has a bump-mapped material: bump maps apply to facets, discs and planes only");
                });
            };
            for_each_type<PrimitiveDescs>([&]<class P>() {
                using Traits = PrimitiveTraits<P>;
                if constexpr (!Traits::infinite) {
                    if constexpr (!Traits::bump_maps)
                        if (!std::exchange(refused, true)) refuse_bump_maps();
                    for (auto i : pl.template of<P>(m.group)) Traits::convert(primitives_of<P>(d)[i], i, f, data.of<P>(i), ps);
                }
            });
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
        const Frame fr = todo.back();
        todo.pop_back();
        const auto& plan = plans[fr.plan];
        if (!plan.has_planes) continue;
        const Transform to_centre = Transform::translate(-plan.centre);
        for (const auto& m : plan.members) {
            const ConvertFrame f(d, d.groups[m.group], fr.to_world * to_centre * m.to_plan);
            for_each_type<PrimitiveDescs>([&]<class P>() {
                if constexpr (PrimitiveTraits<P>::infinite)
                    for (auto i : pl.template of<P>(m.group))
                        PrimitiveTraits<P>::convert(primitives_of<P>(d)[i], i, f, data.of<P>(i), planes);
            });
        }
        for (const auto& in : plan.instances)
            todo.push_back({in.plan, fr.to_world * to_centre * in.local_to_parent * Transform::translate(plans[in.plan].centre),
                            fr.depth + 1});
    }
    // Step 5: hierarchies.
    return SceneGeometry::assemble(std::move(parts), std::move(planes), offset, o.bvh, exec);
}

}  // namespace ararat
