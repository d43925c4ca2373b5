#pragma once
/// \file
/// The geometry the integrator traces: prototypes (a primitive set + a hierarchy over its
/// primitives and its instances of other prototypes, nested up to kMaxInstanceDepth levels),
/// the root prototype, the infinite planes (outside every hierarchy, tested per ray) and the
/// re-centring offset (file coordinates = traced coordinates + offset).
///
/// Implements the integrator's geometry interface (integrator/periodic.hpp): Hit, intersect,
/// occluded, surface, is_ground, finite_bounds. Queries never allocate or throw and are safe
/// to call concurrently.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "ararat/accel/bvh.hpp"
#include "ararat/accel/executor.hpp"
#include "ararat/accel/huge_pages.hpp"
#include "ararat/accel/instance.hpp"
#include "ararat/core/bbox.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/transform.hpp"
#include "ararat/geometry/plane.hpp"
#include "ararat/geometry/primitive_set.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/packet.hpp"

namespace ararat {

/// Deepest chain of instances (clone inside clone ...) between the root and a primitive.
inline constexpr int kMaxInstanceDepth = 8;
inline constexpr std::uint32_t kNoPrimitive = 0xFFFFFFFFu;
/// TraceHit::prototype of a hit on an infinite plane (prim = index into planes()).
inline constexpr std::uint32_t kPlanePrototype = 0xFFFFFFFEu;

/// Which surface a ray hit: the primitive (index into its prototype's PrimitiveSet), the
/// prototype, and the instance chain from the root: instance[k] indexes the instances of the
/// prototype reached after k steps (instance[0] is an instance of the root prototype).
/// prim_hit.t is the ray parameter of the hit (the same in every space: directions are never
/// renormalised).
struct TraceHit {
    PrimHit prim_hit;
    std::uint32_t prim = kNoPrimitive;
    std::uint32_t prototype = kNoPrimitive;
    std::uint32_t depth = 0;
    std::uint32_t instance[kMaxInstanceDepth] = {};
    bool is_plane() const { return prototype == kPlanePrototype; }
};

/// One prototype: primitives in its own (re-centred) frame, instances of other prototypes
/// placed in that frame, and one hierarchy whose item i < primitives.size() is primitive i and
/// item primitives.size() + j is instance j.
struct Prototype {
    PrimitiveSet primitives;
    std::vector<accel::Instance> instances;
    accel::Bvh bvh;
    Bbox3<Real> bounds;          ///< primitives and instances' world boxes
    int height = 0;              ///< instance levels below this prototype (0: none)
    std::size_t rendered_primitives = 0;  ///< primitives including those of all instances
    std::size_t rendered_instances = 0;   ///< instances at all levels below, expanded
    /// Homogeneous prototypes (only triangles or only discs, no instances) keep each leaf's
    /// primitives as one packet (geometry/packet.hpp); the leaves then name packets. Mixed
    /// ones (triangles or discs with other primitives or instances) keep leaves of one kind:
    /// triangle packets (leaf code 1..4 = lanes), disc packets (code 4 + lanes) and single
    /// items (code kSingleItemCode, payload = item), so that a stem or a clone among the
    /// leaves does not cost the leaves their packets.
    enum class Packing : std::uint8_t { none, triangles, discs, mixed };
    Packing packing = Packing::none;
    HugeVector<TriangleBlock> triangle_blocks;  ///< large ones on huge pages (accel/huge_pages.hpp)
    HugeVector<DiscBlock> disc_blocks;
    std::size_t packet_bytes() const {
        return triangle_blocks.capacity() * sizeof(TriangleBlock) + disc_blocks.capacity() * sizeof(DiscBlock);
    }
};

/// What SceneGeometry::assemble takes per prototype: primitives and placed instances.
struct PrototypeParts {
    struct Placed {
        std::uint32_t prototype;   ///< index of an earlier PrototypeParts
        Transform local_to_parent;  ///< child frame -> this prototype's frame (invertible)
    };
    PrimitiveSet primitives;
    std::vector<Placed> instances;
};

/// A world-space surface record from a prototype-space one (see accel::Instance). p_error is
/// the transformed local bound plus the rounding of the transform itself: gamma_3 for the
/// rounded affine evaluation (pbrt-v4 §6.8.4), raised to gamma_8 because world_to_local, which
/// rays are moved with, is rounded independently of local_to_world.
inline SurfaceRecord to_world(const accel::Instance& inst, const SurfaceRecord& s) {
    const Affine3<Real>& m = inst.local_to_world;
    SurfaceRecord w = s;
    w.p = m.point(s.p);
    for (int i = 0; i < 3; ++i) {
        const Real a0 = std::abs(m.m[4 * i]), a1 = std::abs(m.m[4 * i + 1]), a2 = std::abs(m.m[4 * i + 2]);
        const Real transformed = a0 * s.p_error.x + a1 * s.p_error.y + a2 * s.p_error.z;
        const Real magnitude = a0 * std::abs(s.p.x) + a1 * std::abs(s.p.y) + a2 * std::abs(s.p.z) +
                               std::abs(m.m[4 * i + 3]);
        Real e = (Real(1) + gamma<Real>(3)) * transformed + gamma<Real>(8) * magnitude;
        w.p_error[i] = next_float_up(e);
    }
    const Vec3r ng = inst.world_to_local.vector_transposed(s.ng);
    const Vec3r ns = inst.world_to_local.vector_transposed(s.ns);
    w.ng = ng / length(ng);
    w.ns = ns / length(ns);
    w.dpdu = m.vector(s.dpdu);
    w.dpdv = m.vector(s.dpdv);
    return w;
}

class SceneGeometry {
public:
    using Hit = TraceHit;

    SceneGeometry() = default;

    /// Builds the geometry from prototypes listed children-first (an instance names an earlier
    /// entry; the last entry is the root unless root is given), infinite planes (traced
    /// coordinates) and the re-centring offset. Builds every hierarchy, in parallel through exec.
    /// Throws std::invalid_argument if an instance names a later prototype or the nesting is
    /// deeper than kMaxInstanceDepth.
    template <class Exec = accel::SerialExecutor>
    static SceneGeometry assemble(std::vector<PrototypeParts> parts, std::vector<Plane> planes,
                                  Vec3d offset, const accel::BvhBuildOptions& options = {},
                                  const Exec& exec = {});

    /// Closest hit with ray.t_min < t < ray.t_max over planes and the root hierarchy; on a hit
    /// ray.t_max = t and hit says what was hit. hit is unspecified on a miss. A negative
    /// t_min is raised to 0 (in ray too): rays search forwards only.
    bool intersect(Ray& ray, TraceHit& hit) const {
        if (ray.t_min < Real(0)) ray.t_min = Real(0);  // the hierarchy searches t >= 0 only
        bool found = false;
        for (std::uint32_t i = 0; i < planes_.size(); ++i) {
            PrimHit h;
            if (planes_[i].intersect(ray, h)) {
                ray.t_max = h.t;
                hit.prim_hit = h;
                hit.prim = i;
                hit.prototype = kPlanePrototype;
                hit.depth = 0;
                found = true;
            }
        }
        if (protos_.empty()) return found;
        std::uint32_t chain[kMaxInstanceDepth];
        return intersect_in<0>(root_, ray, hit, chain) || found;
    }

    /// Whether anything lies on the segment (ray.t_min, ray.t_max).
    bool occluded(const Ray& ray) const {
        if (ray.t_min < Real(0)) [[unlikely]] {  // the hierarchy searches t >= 0 only
            Ray r = ray;
            r.t_min = Real(0);
            return occluded(r);
        }
        for (const Plane& p : planes_)
            if (p.occluded(ray)) return true;
        return !protos_.empty() && occluded_in<0>(root_, ray);
    }

    /// Phase two in traced (re-centred world) coordinates, for a hit that intersect(ray, hit)
    /// returned with the same ray origin and direction.
    [[gnu::always_inline]] SurfaceRecord surface(const Ray& ray, const TraceHit& hit) const {
        if (hit.is_plane()) return planes_[hit.prim].surface(ray, hit.prim_hit);
        // Move the ray down the chain exactly as intersect did (same operations, same floats).
        const accel::Instance* chain[kMaxInstanceDepth];
        Ray local = ray;
        std::uint32_t p = root_;
        for (std::uint32_t k = 0; k < hit.depth; ++k) {
            chain[k] = &protos_[p].instances[hit.instance[k]];
            local = accel::to_local(*chain[k], local);
            p = chain[k]->prototype;
        }
        const Prototype& pr = protos_[p];
        const PrimitiveSet& ps = pr.primitives;
        // Packed prototypes hold one type in leaf order: primitive i is element i of its array
        // (no look-up in the reference array, which would be one more cache miss per hit).
        const PrimRef ref = pr.packing == Prototype::Packing::triangles ? PrimRef::make(PrimType::triangle, hit.prim)
                            : pr.packing == Prototype::Packing::discs   ? PrimRef::make(PrimType::disc, hit.prim)
                                                                        : ps.ref(hit.prim);
        SurfaceRecord s = ps.surface(ref, local, hit.prim_hit);
        for (std::uint32_t k = hit.depth; k-- > 0;) s = to_world(*chain[k], s);
        return s;
    }

    /// Ground (the integrator's `is_ground`) = an infinite plane or a height field (a DEM).
    bool is_ground(const TraceHit& hit) const {
        if (hit.is_plane()) return true;
        if (!has_height_fields_) return false;
        const Prototype& pr = protos_[hit.prototype];
        return pr.packing != Prototype::Packing::triangles && pr.packing != Prototype::Packing::discs &&
               pr.primitives.ref(hit.prim).type() == PrimType::height_field;
    }
    /// Whether any prototype holds a height field.
    bool has_height_fields() const { return has_height_fields_; }

    /// Bounds of the finite geometry (everything but planes), traced coordinates.
    Bbox3<Real> bounds() const { return protos_.empty() ? Bbox3<Real>{} : protos_[root_].bounds; }
    Bbox3<Real> finite_bounds() const { return bounds(); }
    /// File coordinates = traced coordinates + offset (double).
    Vec3d offset() const { return offset_; }

    const std::vector<Prototype>& prototypes() const { return protos_; }
    std::uint32_t root() const { return root_; }
    const std::vector<Plane>& planes() const { return planes_; }

    /// Primitives stored (sum over prototypes) vs rendered (every instance expanded).
    std::size_t stored_primitive_count() const {
        std::size_t n = 0;
        for (const auto& p : protos_) n += p.primitives.size();
        return n;
    }
    std::size_t instanced_primitive_count() const {
        return protos_.empty() ? 0 : protos_[root_].rendered_primitives;
    }
    /// Instance records stored (sum over prototypes) vs rendered (nested instances expanded).
    std::size_t instance_count() const {
        std::size_t n = 0;
        for (const auto& p : protos_) n += p.instances.size();
        return n;
    }
    std::size_t rendered_instance_count() const {
        return protos_.empty() ? 0 : protos_[root_].rendered_instances;
    }
    std::size_t prototype_count() const { return protos_.size(); }
    /// Heap bytes of primitives, instances, hierarchies and planes.
    std::size_t memory_bytes() const {
        std::size_t n = protos_.capacity() * sizeof(Prototype) + planes_.capacity() * sizeof(Plane);
        for (const auto& p : protos_)
            n += p.primitives.memory_bytes() + p.instances.capacity() * sizeof(accel::Instance) +
                 p.bvh.memory_bytes() + p.packet_bytes();
        return n;
    }
    /// Bytes of the hierarchies alone (nodes, leaf indices and leaf packets).
    std::size_t hierarchy_bytes() const {
        std::size_t n = 0;
        for (const auto& p : protos_) n += p.bvh.memory_bytes() + p.packet_bytes();
        return n;
    }

private:
    template <int D>
    bool intersect_in(std::uint32_t p, Ray& ray, TraceHit& hit, std::uint32_t* chain) const {
        const Prototype& pr = protos_[p];
        auto record = [&](std::uint32_t item, const PrimHit& h, Ray& r) {
            r.t_max = h.t;
            hit.prim_hit = h;
            hit.prim = item;
            hit.prototype = p;
            hit.depth = D;
            for (int k = 0; k < D; ++k) hit.instance[k] = chain[k];
        };
        // Packed prototypes: one packet test per leaf (blocks: TriangleBlock or DiscBlock).
        auto block_hit = [&](const auto& b, std::uint32_t count, const auto& packet_ray, Ray& r)
                             __attribute__((always_inline)) -> bool {
            PrimHit h;
            const int l = intersect_block(b, int(count), r, packet_ray, h);
            if (l < 0) return false;
            record(b.item[l], h, r);
            return true;
        };
        auto packed = [&](const auto& blocks, const auto& packet_ray) {
            return pr.bvh.intersect_leaves(ray, [&](std::uint32_t block, std::uint32_t count, Ray& r)
                                                    __attribute__((always_inline)) -> bool {
                return block_hit(blocks[block], count, packet_ray, r);
            }, leaf_memory(blocks));
        };
        if (pr.packing == Prototype::Packing::triangles) return packed(pr.triangle_blocks, TrianglePacketRay(ray));
        if (pr.packing == Prototype::Packing::discs) return packed(pr.disc_blocks, DiscPacketRay(ray));
        const auto np = std::uint32_t(pr.primitives.size());
        const Triangle::RayShear rs = shear_for(pr, ray);
        auto item_hit = [&](std::uint32_t i, Ray& r) -> bool {
            if (i < np) {
                PrimHit h;
                const PrimRef ref = pr.primitives.ref(i);
                const bool found = ref.type() == PrimType::triangle
                                       ? pr.primitives.triangles()[ref.index()].intersect(r, rs, h)
                                       : pr.primitives.intersect(ref, r, h);
                if (!found) return false;
                record(i, h, r);
                return true;
            }
            if constexpr (D < kMaxInstanceDepth) {
                const accel::Instance& inst = pr.instances[i - np];
                Ray local = accel::to_local(inst, r);
                chain[D] = i - np;
                if (!intersect_in<D + 1>(inst.prototype, local, hit, chain)) return false;
                r.t_max = local.t_max;
                return true;
            } else {
                return false;  // assemble() rejects deeper nesting
            }
        };
        if (pr.packing == Prototype::Packing::mixed) {
            const TrianglePacketRay tri_ray(ray);
            const DiscPacketRay disc_ray(ray);
            return pr.bvh.intersect_leaves(ray, [&](std::uint32_t first, std::uint32_t code, Ray& r)
                                                    __attribute__((always_inline)) -> bool {
                if (code <= kPacketCodes) return block_hit(pr.triangle_blocks[first], code, tri_ray, r);
                if (code <= 2 * kPacketCodes) return block_hit(pr.disc_blocks[first], code - kPacketCodes, disc_ray, r);
                return item_hit(first, r);
            }, mixed_leaf_memory(pr));
        }
        return pr.bvh.intersect(ray, item_hit);
    }

    template <int D>
    bool occluded_in(std::uint32_t p, const Ray& ray) const {
        const Prototype& pr = protos_[p];
        auto packed = [&](const auto& blocks, const auto& packet_ray) {
            return pr.bvh.occluded_leaves(ray, [&](std::uint32_t block, std::uint32_t count, const Ray& r)
                                                   __attribute__((always_inline)) -> bool {
                return occluded_block(blocks[block], int(count), r, packet_ray);
            }, leaf_memory(blocks));
        };
        if (pr.packing == Prototype::Packing::triangles) return packed(pr.triangle_blocks, TrianglePacketRay(ray));
        if (pr.packing == Prototype::Packing::discs) return packed(pr.disc_blocks, DiscPacketRay(ray));
        const auto np = std::uint32_t(pr.primitives.size());
        const Triangle::RayShear rs = shear_for(pr, ray);
        auto item_occludes = [&](std::uint32_t i, const Ray& r) -> bool {
            if (i < np) {
                const PrimRef ref = pr.primitives.ref(i);
                return ref.type() == PrimType::triangle
                           ? pr.primitives.triangles()[ref.index()].occluded(r, rs)
                           : pr.primitives.occluded(ref, r);
            }
            if constexpr (D < kMaxInstanceDepth) {
                const accel::Instance& inst = pr.instances[i - np];
                return occluded_in<D + 1>(inst.prototype, accel::to_local(inst, r));
            } else {
                return false;
            }
        };
        if (pr.packing == Prototype::Packing::mixed) {
            const TrianglePacketRay tri_ray(ray);
            const DiscPacketRay disc_ray(ray);
            return pr.bvh.occluded_leaves(ray, [&](std::uint32_t first, std::uint32_t code, const Ray& r)
                                                   __attribute__((always_inline)) -> bool {
                if (code <= kPacketCodes) return occluded_block(pr.triangle_blocks[first], int(code), r, tri_ray);
                if (code <= 2 * kPacketCodes)
                    return occluded_block(pr.disc_blocks[first], int(code - kPacketCodes), r, disc_ray);
                return item_occludes(first, r);
            }, mixed_leaf_memory(pr));
        }
        return pr.bvh.occluded(ray, item_occludes);
    }

    /// Where a packed prototype's leaf packets are, for the traversal to prefetch them.
    template <class Blocks>
    static accel::LeafMemory leaf_memory(const Blocks& blocks) {
        return {blocks.data(), sizeof(blocks[0])};
    }
    /// Mixed prototypes: the triangle packets if any (the prefetch of a disc or single-item
    /// leaf then requests unrelated lines, harmless), else the disc packets.
    static accel::LeafMemory mixed_leaf_memory(const Prototype& pr) {
        return pr.triangle_blocks.empty() ? leaf_memory(pr.disc_blocks) : leaf_memory(pr.triangle_blocks);
    }

    /// Leaf codes of mixed prototypes (Prototype::Packing): 1..kPacketCodes triangle packets,
    /// kPacketCodes + 1..2 kPacketCodes disc packets, kSingleItemCode one item.
    static constexpr std::uint32_t kPacketCodes = std::uint32_t(kPacket);
    static constexpr std::uint32_t kSingleItemCode = 2 * kPacketCodes + 1;
    static_assert(kSingleItemCode <= accel::kMaxLeafSize, "leaf codes fit the count field");
    /// Build kinds of mixed prototypes (accel::Bvh::build's kinds).
    static constexpr std::uint8_t kTriangleKind = 0, kDiscKind = 1, kSingleKind = accel::detail::kSingleKind;

    /// The triangle test's per-ray constants, once per ray and prototype level (skipped, i.e.
    /// invalid, when the prototype holds no triangles outside packets).
    static Triangle::RayShear shear_for(const Prototype& pr, const Ray& ray) {
        // (mixed prototypes test every triangle in a packet, with TrianglePacketRay's own)
        return pr.primitives.count(PrimType::triangle) != 0 && pr.packing != Prototype::Packing::mixed
                   ? Triangle::RayShear(ray)
                   : Triangle::RayShear(Ray{Vec3r(0), Vec3r(0)});
    }

    /// Which packing a prototype's primitives allow (see Prototype::packing).
    static Prototype::Packing packing_of(const Prototype& pr) {
        const std::size_t n = pr.primitives.size();
        const std::size_t tris = pr.primitives.count(PrimType::triangle), discs = pr.primitives.count(PrimType::disc);
        if (tris + discs == 0) return Prototype::Packing::none;
        if (pr.instances.empty() && tris == n) return Prototype::Packing::triangles;
        if (pr.instances.empty() && discs == n) return Prototype::Packing::discs;
        return Prototype::Packing::mixed;
    }

    /// The build kinds of a mixed prototype's items (primitives, then instances).
    static std::vector<std::uint8_t> build_kinds(const Prototype& pr) {
        if (packing_of(pr) != Prototype::Packing::mixed) return {};
        std::vector<std::uint8_t> k(pr.primitives.size() + pr.instances.size(), kSingleKind);
        for (std::size_t i = 0; i < pr.primitives.size(); ++i) {
            const PrimType t = pr.primitives.ref(std::uint32_t(i)).type();
            if (t == PrimType::triangle) k[i] = kTriangleKind;
            else if (t == PrimType::disc) k[i] = kDiscKind;
        }
        return k;
    }

    /// Stores every leaf of a homogeneous prototype as one packet and renumbers the leaves to
    /// name their packets. Relies on reorder_to_leaf_order: position i of the hierarchy is
    /// primitive i, element i of its type's array (checked; otherwise nothing is packed and
    /// the per-primitive path is used).
    static void pack_leaves(Prototype& pr) {
        const Prototype::Packing packing = packing_of(pr);
        if (packing == Prototype::Packing::none) return;
        if (packing == Prototype::Packing::mixed) return pack_mixed_leaves(pr);
        const auto items = pr.bvh.primitive_indices();
        const auto& set = pr.primitives;
        for (std::uint32_t i = 0; i < items.size(); ++i)
            if (items[i] != i || set.ref(i).index() != i) return;
        pr.packing = packing;
        std::size_t leaves = 0;
        for (const auto& n : pr.bvh.nodes())
            for (auto c : n.child) leaves += accel::is_leaf(c) && accel::leaf_count(c) != 0;
        if (packing == Prototype::Packing::triangles) pr.triangle_blocks.reserve(leaves);
        else pr.disc_blocks.reserve(leaves);
        pr.bvh.renumber_leaves([&](std::uint32_t first, std::uint32_t count) -> std::uint32_t {
            if (packing == Prototype::Packing::triangles) {
                pr.triangle_blocks.push_back(TriangleBlock::make(&set.triangles()[first], first, int(count)));
                return std::uint32_t(pr.triangle_blocks.size() - 1);
            }
            pr.disc_blocks.push_back(DiscBlock::make(&set.discs()[first], first, int(count)));
            return std::uint32_t(pr.disc_blocks.size() - 1);
        });
    }

    /// pack_leaves for a mixed prototype: each leaf (one kind, see build_kinds) becomes a
    /// triangle packet, a disc packet or a single item; the packets' items (and TraceHit::prim)
    /// are primitive-set indices, which reorder_to_leaf_order made consecutive within a leaf.
    static void pack_mixed_leaves(Prototype& pr) {
        const auto items = pr.bvh.primitive_indices();
        const auto np = std::uint32_t(pr.primitives.size());
        const auto& set = pr.primitives;
        auto packable = [&](std::uint32_t item) {
            return item < np && (set.ref(item).type() == PrimType::triangle || set.ref(item).type() == PrimType::disc);
        };
        // Check the layout the packets rely on (a leaf of several items: consecutive items of
        // one packable type, consecutive in that type's array); otherwise keep the per-item path.
        for (const auto& n : pr.bvh.nodes())
            for (auto c : n.child) {
                const std::uint32_t first = accel::leaf_first(c), count = accel::leaf_count(c);
                if (!accel::is_leaf(c) || count <= 1) continue;
                const std::uint32_t i0 = items[first];
                if (count > kPacketCodes || !packable(i0)) return;
                const PrimRef r0 = set.ref(i0);
                for (std::uint32_t j = 1; j < count; ++j)
                    if (items[first + j] != i0 + j || i0 + j >= np ||
                        set.ref(i0 + j) != PrimRef::make(r0.type(), r0.index() + j))
                        return;
            }
        pr.packing = Prototype::Packing::mixed;
        pr.bvh.relabel_leaves([&](std::uint32_t first, std::uint32_t count) -> accel::NodeRef {
            const std::uint32_t item = items[first];
            if (!packable(item)) return accel::make_leaf(item, kSingleItemCode);
            const PrimRef r = set.ref(item);
            if (r.type() == PrimType::triangle) {
                pr.triangle_blocks.push_back(TriangleBlock::make(&set.triangles()[r.index()], item, int(count)));
                return accel::make_leaf(std::uint32_t(pr.triangle_blocks.size() - 1), count);
            }
            pr.disc_blocks.push_back(DiscBlock::make(&set.discs()[r.index()], item, int(count)));
            return accel::make_leaf(std::uint32_t(pr.disc_blocks.size() - 1), kPacketCodes + count);
        });
    }

    /// The build options for one prototype: with max_leaf_size == 0 (automatic, the default),
    /// leaves of up to kPacket primitives charged as one packet test for homogeneous prototypes
    /// (see Prototype::packing), single-item leaves otherwise (each primitive's own box in a
    /// wide node, ordered by the traversal).
    static accel::BvhBuildOptions prototype_build_options(const Prototype& pr,
                                                          const accel::BvhBuildOptions& options) {
        accel::BvhBuildOptions o = options;
        if (o.max_leaf_size != 0) return o;
        o.max_leaf_size = packing_of(pr) != Prototype::Packing::none ? std::uint32_t(kPacket) : 1u;
        o.leaf_block = o.max_leaf_size;
        return o;
    }

    /// Rebuilds pr's primitive set and instance list in the hierarchy's leaf order and renames
    /// the leaves' items accordingly (primitives stay before instances).
    static void reorder_to_leaf_order(Prototype& pr) {
        const auto leaf_items = pr.bvh.primitive_indices();
        const auto np = std::uint32_t(pr.primitives.size());
        std::vector<std::uint32_t> new_index(np + pr.instances.size(), kNoPrimitive);
        PrimitiveSet ps;
        for (int t = 0; t < kPrimTypeCount; ++t) ps.reserve(PrimType(t), pr.primitives.count(PrimType(t)));
        std::vector<accel::Instance> inst;
        inst.reserve(pr.instances.size());
        for (std::uint32_t item : leaf_items) {
            if (item < np) {
                new_index[item] = std::uint32_t(ps.size());
                ps.append(pr.primitives, pr.primitives.ref(item));
            } else {
                new_index[item] = np + std::uint32_t(inst.size());
                inst.push_back(pr.instances[item - np]);
            }
        }
        // Items the hierarchy left out (empty boxes) keep their data at the end.
        for (std::uint32_t i = 0; i < new_index.size(); ++i) {
            if (new_index[i] != kNoPrimitive) continue;
            if (i < np) {
                new_index[i] = std::uint32_t(ps.size());
                ps.append(pr.primitives, pr.primitives.ref(i));
            } else {
                inst.push_back(pr.instances[i - np]);
            }
        }
        pr.primitives = std::move(ps);
        pr.instances = std::move(inst);
        pr.bvh.remap_primitives(new_index);
    }

    std::vector<Prototype> protos_;
    std::vector<Plane> planes_;
    std::uint32_t root_ = 0;
    Vec3d offset_{0, 0, 0};
    bool has_height_fields_ = false;
};

// ---------------------------------------------------------------------------------------------

template <class Exec>
SceneGeometry SceneGeometry::assemble(std::vector<PrototypeParts> parts, std::vector<Plane> planes,
                                      Vec3d offset, const accel::BvhBuildOptions& options,
                                      const Exec& exec) {
    SceneGeometry g;
    g.planes_ = std::move(planes);
    g.offset_ = offset;
    if (parts.empty()) return g;
    g.root_ = std::uint32_t(parts.size() - 1);
    g.protos_.resize(parts.size());
    // Step 1 (children first): primitives, instances with world boxes, bounds, counts.
    std::vector<std::vector<Bbox3<Real>>> boxes(parts.size());
    for (std::size_t k = 0; k < parts.size(); ++k) {
        Prototype& pr = g.protos_[k];
        pr.primitives = std::move(parts[k].primitives);
        pr.rendered_primitives = pr.primitives.size();
        if (pr.primitives.count(PrimType::height_field)) g.has_height_fields_ = true;
        auto& bx = boxes[k];
        bx.resize(pr.primitives.size() + parts[k].instances.size());
        exec.parallel_for(pr.primitives.size(), [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) bx[i] = pr.primitives.bounds(pr.primitives.ref(i));
        });
        for (const auto& pl : parts[k].instances) {
            if (pl.prototype >= k)
                throw std::invalid_argument("SceneGeometry::assemble: instance of a later prototype");
            const Prototype& child = g.protos_[pl.prototype];
            if (child.height + 1 > kMaxInstanceDepth)
                throw std::invalid_argument("SceneGeometry::assemble: instances nested deeper than " +
                                            std::to_string(kMaxInstanceDepth));
            pr.height = std::max(pr.height, child.height + 1);
            pr.instances.push_back(accel::make_instance(pl.local_to_parent, pl.prototype, child.bounds));
            bx[pr.primitives.size() + pr.instances.size() - 1] = pr.instances.back().world_bounds;
            pr.rendered_primitives += child.rendered_primitives;
            pr.rendered_instances += 1 + child.rendered_instances;
        }
        for (const auto& b : bx) pr.bounds.extend(b);
    }
    // Step 2: every hierarchy (independent of each other); then primitives and instances are
    // stored in leaf order, so that neighbouring leaves touch neighbouring memory.
    exec.parallel_for(parts.size(), [&](std::size_t b, std::size_t e) {
        for (std::size_t k = b; k < e; ++k) {
            Prototype& pr = g.protos_[k];
            const std::vector<std::uint8_t> kinds =
                options.max_leaf_size <= std::uint32_t(kPacket) ? build_kinds(pr) : std::vector<std::uint8_t>{};
            pr.bvh = accel::Bvh::build(boxes[k], prototype_build_options(pr, options), exec, kinds);
            reorder_to_leaf_order(pr);
            if (options.max_leaf_size <= std::uint32_t(kPacket)) pack_leaves(pr);  // 0: automatic
        }
    });
    return g;
}

}  // namespace ararat
