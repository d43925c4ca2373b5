#pragma once
/// \file
/// Walking a parsed scene (SceneDescription) the way it is rendered: every group occurrence
/// with the transform from its content frame to the world, clones expanded instance by
/// instance. The semantics are those of io/scene_reader.hpp (and of io::compute_scene_stats and
/// build_scene_geometry): the root group's transform applies to everything; a non-`#define`
/// sub-group is rendered in place through its own transform; a `#define` group (and everything
/// below it) is rendered only through clones; a clone renders its target group with the
/// target's own transform, placed by the clone transform in the coordinates of the group the
/// clone statement is in. std types only, header-only (tools of `ararat lai` and the VTK
/// adapter; a binding can use it too).
///
/// Cost: O(rendered group occurrences), with an explicit stack (no recursion however deep
/// clones nest). The reader refuses clone recursion, so the walk ends.
#include <cstddef>
#include <cstdint>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/io/scene_description.hpp"

namespace ararat::tools {

/// Per group, the indices of its own primitives (CSR lists, built once per walk).
struct GroupIndex {
    enum Kind { kTriangle, kDisc, kSphere, kCylinder, kEllipsoid, kSpheroid, kPlane, kDem, kClone, kKinds };
    std::vector<std::uint32_t> offset[kKinds], items[kKinds];

    explicit GroupIndex(const io::SceneDescription& d) {
        const std::size_t G = d.groups.size();
        auto build = [&](Kind k, std::size_t n, auto group_of) {
            offset[k].assign(G + 1, 0);
            for (std::size_t i = 0; i < n; ++i) {
                const std::uint32_t g = group_of(i);
                if (g >= G) throw Error(d.files.empty() ? std::string() : d.files[0], 0,
                                        "a primitive or clone refers to a group that does not exist");
                ++offset[k][g + 1];
            }
            for (std::size_t g = 0; g < G; ++g) offset[k][g + 1] += offset[k][g];
            items[k].resize(n);
            std::vector<std::uint32_t> fill(offset[k].begin(), offset[k].end() - 1);
            for (std::size_t i = 0; i < n; ++i) items[k][fill[group_of(i)]++] = std::uint32_t(i);
        };
        build(kTriangle, d.triangles.size(), [&](std::size_t i) { return d.triangles[i].tag.group; });
        build(kDisc, d.discs.size(), [&](std::size_t i) { return d.discs[i].tag.group; });
        build(kSphere, d.spheres.size(), [&](std::size_t i) { return d.spheres[i].tag.group; });
        build(kCylinder, d.cylinders.size(), [&](std::size_t i) { return d.cylinders[i].tag.group; });
        build(kEllipsoid, d.ellipsoids.size(), [&](std::size_t i) { return d.ellipsoids[i].tag.group; });
        build(kSpheroid, d.spheroids.size(), [&](std::size_t i) { return d.spheroids[i].tag.group; });
        build(kPlane, d.planes.size(), [&](std::size_t i) { return d.planes[i].tag.group; });
        build(kDem, d.dems.size(), [&](std::size_t i) { return d.dems[i].tag.group; });
        build(kClone, d.clones.size(), [&](std::size_t i) { return d.clones[i].group; });
    }
    /// The indices (into the SceneDescription's vector of that kind) of group g's own items.
    template <class F>
    void for_each(Kind k, std::uint32_t g, F&& f) const {
        for (std::uint32_t j = offset[k][g]; j < offset[k][g + 1]; ++j) f(items[k][j]);
    }
    std::uint32_t count(Kind k, std::uint32_t g) const { return offset[k][g + 1] - offset[k][g]; }
};

/// Visits `group` and its non-`#define` descendants: on_group(g, to_frame) for each, where
/// to_frame maps g's content frame into the frame that `root_frame` maps `group`'s content
/// frame into (`group`'s own transform is *not* applied: pass it in root_frame if wanted); and
/// on_clone(clone_index, to_frame) for every clone statement met in these groups (to_frame: the
/// frame of the group the clone is in). Clones are not followed. Group order: depth first, in
/// file order.
template <class OnGroup, class OnClone>
void walk_group_tree(const io::SceneDescription& d, const GroupIndex& ix, std::uint32_t group,
                     const Transform& root_frame, OnGroup&& on_group, OnClone&& on_clone) {
    struct Item {
        std::uint32_t g;
        Transform T;  // g's content frame -> output frame
    };
    if (group >= d.groups.size()) return;
    std::vector<Item> st{{group, root_frame}};
    while (!st.empty()) {
        const Item it = st.back();
        st.pop_back();
        on_group(it.g, it.T);
        const auto& ch = d.groups[it.g].children;
        for (auto c = ch.rbegin(); c != ch.rend(); ++c)  // popped in file order
            if (*c < d.groups.size() && !d.groups[*c].is_definition)
                st.push_back({*c, it.T * d.groups[*c].transform});
        ix.for_each(GroupIndex::kClone, it.g, [&](std::uint32_t k) { on_clone(k, it.T); });
    }
}

/// One rendered occurrence of a group.
struct GroupVisit {
    std::uint32_t group = 0;
    Transform to_world;               ///< the group's content frame -> world
    std::uint64_t instance = 0;       ///< 0: not inside any clone; else its clone instance (1, 2, ...)
    std::uint32_t prototype = kNone;  ///< the clone target group of that instance (kNone: none)
    Transform to_prototype;           ///< the group's content frame -> the prototype's content frame
                                      ///< (the world when prototype == kNone)
    Transform instance_to_world;      ///< the prototype's content frame -> world (identity for none)
};

/// Calls f(const GroupVisit&) for every rendered group occurrence, clones expanded: each clone
/// occurrence (nested clones included) is its own instance, numbered in the order met; its
/// prototype is the clone's target group, in that group's content frame, so that
/// to_world = instance_to_world * to_prototype, with instance_to_world = (the clone's group
/// frame -> world) * clone transform * target transform, as build_scene_geometry places it.
/// Nothing is rendered when the root group is a `#define` group.
template <class F>
void for_each_rendered_group(const io::SceneDescription& d, const GroupIndex& ix, F&& f) {
    if (d.groups.empty() || d.groups[0].is_definition) return;
    struct Pending {
        std::uint32_t target;
        Transform to_world;  // the target's content frame -> world
        std::uint64_t instance;
    };
    std::vector<Pending> pending;
    std::uint64_t instances = 0;
    auto run = [&](std::uint32_t root, const Transform& inst, std::uint64_t instance) {
        GroupVisit v;
        v.instance = instance;
        v.prototype = instance == 0 ? kNone : root;
        v.instance_to_world = inst;
        walk_group_tree(
            d, ix, root, instance == 0 ? d.groups[0].transform : Transform::identity(),
            [&](std::uint32_t g, const Transform& L) {
                v.group = g;
                v.to_prototype = L;
                v.to_world = instance == 0 ? L : inst * L;
                f(static_cast<const GroupVisit&>(v));
            },
            [&](std::uint32_t k, const Transform& L) {
                const CloneDesc& c = d.clones[k];
                if (c.target >= d.groups.size()) return;
                const Transform parent = instance == 0 ? L : inst * L;
                pending.push_back({c.target, parent * c.transform * d.groups[c.target].transform, ++instances});
            });
    };
    run(0, Transform::identity(), 0);
    while (!pending.empty()) {
        const Pending p = pending.back();
        pending.pop_back();
        run(p.target, p.to_world, p.instance);
    }
}

}  // namespace ararat::tools
