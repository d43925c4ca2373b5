#pragma once
/// \file
/// The closed set of bounded primitives and its dispatch: one vector per type, a 32-bit
/// reference (type in the top 3 bits, index in the low 29), and a switch per query. No virtual
/// calls; the hierarchy stores PrimRefs and calls back here. Planes (infinite) are not part of
/// the set: the scene keeps them outside the hierarchy.
///
/// The types are listed once, in Primitives (in PrimType order); the vectors, add, count,
/// reserve and memory_bytes follow from the list. visit's switch, the traversal's dispatch, is
/// written out: a new type adds its PrimType, its list entry and its case there (the compiler's
/// -Wswitch names a missing one).
///
/// Height fields (DEMs, geometry/height_field.hpp) are primitives like the others, one per
/// `dem` object, each with its own min-max hierarchy under one leaf of the scene's; they are
/// held through shared pointers (a 4096^2 DEM is 100 MB: copies of a set share them).
#include <array>
#include <cstddef>
#include <cmath>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <tuple>
#include <type_traits>
#include <utility>
#include <vector>

#include "ararat/core/bbox.hpp"
#include "ararat/core/ray.hpp"
#include "ararat/core/type_list.hpp"
#include "ararat/core/vec.hpp"
#include "ararat/geometry/cylinder.hpp"
#include "ararat/geometry/disc.hpp"
#include "ararat/geometry/ellipsoid.hpp"
#include "ararat/geometry/height_field.hpp"
#include "ararat/geometry/sphere.hpp"
#include "ararat/geometry/spheroid.hpp"
#include "ararat/geometry/surface.hpp"
#include "ararat/geometry/triangle.hpp"

namespace ararat {

enum class PrimType : std::uint8_t { triangle, disc, sphere, cylinder, ellipsoid, spheroid, height_field };
/// The bounded primitive types, PrimType(k) the k-th.
using Primitives = TypeList<Triangle, Disc, Sphere, Cylinder, Ellipsoid, Spheroid, HeightField>;
inline constexpr int kPrimTypeCount = int(Primitives::size);
static_assert(kPrimTypeCount <= 8, "PrimRef holds the type in 3 bits");

/// The PrimType of primitive type P.
template <class P>
inline constexpr PrimType prim_type_of = PrimType(type_index_v<P, Primitives>);

/// How a PrimitiveSet holds a P: by value; a height field through a shared pointer (a 4096^2
/// DEM is 100 MB: copies of a set share it).
template <class P>
struct PrimitiveStorage {
    using type = P;
};
template <>
struct PrimitiveStorage<HeightField> {
    using type = std::shared_ptr<const HeightField>;
};

/// The material index of a primitive (a data member, or an accessor for height fields).
template <class P>
std::uint32_t material_of(const P& p) {
    if constexpr (requires { p.material(); }) return p.material();
    else return p.material;
}

/// Type (3 bits) and index within that type's array (29 bits) of one primitive.
struct PrimRef {
    std::uint32_t bits = 0;
    static constexpr std::uint32_t kIndexBits = 29;
    static constexpr std::uint32_t kIndexMask = (1u << kIndexBits) - 1;
    static constexpr std::uint32_t kMaxIndex = kIndexMask;

    /// Precondition: index <= kMaxIndex.
    static constexpr PrimRef make(PrimType type, std::uint32_t index) {
        return PrimRef{(std::uint32_t(type) << kIndexBits) | (index & kIndexMask)};
    }
    constexpr PrimType type() const { return PrimType(bits >> kIndexBits); }
    constexpr std::uint32_t index() const { return bits & kIndexMask; }
    friend constexpr bool operator==(PrimRef, PrimRef) = default;
};

/// Owner of all bounded primitives of one prototype (or of the whole flat scene).
/// Loading-time calls (add) may throw std::length_error when a type exceeds 2^29 primitives;
/// the queries never throw or allocate.
class PrimitiveSet {
public:
    /// Call f(primitive) for the primitive p refers to (switch over the closed set).
    template <class F>
    auto visit(PrimRef p, F&& f) const -> decltype(f(std::declval<const Triangle&>())) {
        const std::uint32_t i = p.index();
        switch (p.type()) {
            case PrimType::triangle: return f(list<Triangle>()[i]);
            case PrimType::disc: return f(list<Disc>()[i]);
            case PrimType::sphere: return f(list<Sphere>()[i]);
            case PrimType::cylinder: return f(list<Cylinder>()[i]);
            case PrimType::ellipsoid: return f(list<Ellipsoid>()[i]);
            case PrimType::height_field: return f(*list<HeightField>()[i]);
            case PrimType::spheroid: break;
        }
        return f(list<Spheroid>()[i]);
    }

    PrimRef add(const Triangle& p) { return add(p, nullptr, nullptr); }
    /// Triangle with per-vertex shading normals (any length; interpolated in surface()).
    PrimRef add(const Triangle& p, const std::array<Vec3r, 3>& vertex_normals) {
        return add(p, &vertex_normals, nullptr);
    }
    /// Triangle with optional per-vertex shading normals and (u,v) coordinates (nullptr: none;
    /// the (u,v) are then the barycentrics). Either table is stored only once some triangle
    /// has it.
    PrimRef add(const Triangle& p, const std::array<Vec3r, 3>* vertex_normals, const std::array<Vec2r, 3>* vertex_uv) {
        if (vertex_normals && triangle_normals_.empty()) triangle_normals_.assign(list<Triangle>().size(), kNoNormals);
        if (vertex_normals || !triangle_normals_.empty())
            triangle_normals_.push_back(vertex_normals ? *vertex_normals : kNoNormals);
        if (vertex_uv && triangle_uv_.empty()) triangle_uv_.assign(list<Triangle>().size(), no_uv());
        if (vertex_uv || !triangle_uv_.empty()) triangle_uv_.push_back(vertex_uv ? *vertex_uv : no_uv());
        return push(list_of<Triangle>(), p, PrimType::triangle);
    }
    /// Per-vertex normals / (u,v) of triangle i, or nullptr.
    const std::array<Vec3r, 3>* triangle_normals(std::uint32_t i) const {
        return !triangle_normals_.empty() && triangle_normals_[i][0] != Vec3r(0) ? &triangle_normals_[i] : nullptr;
    }
    const std::array<Vec2r, 3>* triangle_uv(std::uint32_t i) const {
        return !triangle_uv_.empty() && !std::isnan(triangle_uv_[i][0].x) ? &triangle_uv_[i] : nullptr;
    }
    /// Any other primitive held by value (a disc, sphere, ...).
    template <class P>
        requires(!std::is_same_v<P, Triangle> && std::is_same_v<typename PrimitiveStorage<P>::type, P>)
    PrimRef add(const P& p) {
        return push(list_of<P>(), p, prim_type_of<P>);
    }
    /// A height field, shared (not copied).
    PrimRef add(std::shared_ptr<const HeightField> p) {
        if (!p) throw std::invalid_argument("PrimitiveSet::add: null height field");
        return push(list_of<HeightField>(), std::move(p), PrimType::height_field);
    }
    /// Primitive r of `from` appended to this set, with its per-vertex data (triangles) and
    /// sharing its height field.
    PrimRef append(const PrimitiveSet& from, PrimRef r) {
        const std::uint32_t i = r.index();
        switch (r.type()) {
            case PrimType::triangle: return add(from.list<Triangle>()[i], from.triangle_normals(i), from.triangle_uv(i));
            case PrimType::height_field: return add(from.list<HeightField>()[i]);
            default: return from.visit(r, [&](const auto& prim) -> PrimRef {
                if constexpr (std::is_same_v<std::decay_t<decltype(prim)>, HeightField>) return PrimRef{};
                else return add(prim);
            });
        }
    }

    /// Number of primitives of all types.
    std::size_t size() const { return refs_.size(); }
    bool empty() const { return refs_.empty(); }
    /// The i-th primitive added (0 <= i < size()).
    PrimRef ref(std::size_t i) const { return refs_[i]; }
    const std::vector<PrimRef>& refs() const { return refs_; }

    Bbox3<Real> bounds(PrimRef p) const {
        return visit(p, [](const auto& prim) { return prim.bounds(); });
    }
    /// Box of all primitives (empty box if none).
    Bbox3<Real> bounds() const {
        Bbox3<Real> b;
        for (PrimRef p : refs_) b.extend(bounds(p));
        return b;
    }
    /// Closest hit of primitive p in (r.t_min, r.t_max); hit untouched on a miss.
    bool intersect(PrimRef p, const Ray& r, PrimHit& hit) const {
        return visit(p, [&](const auto& prim) { return prim.intersect(r, hit); });
    }
    bool occluded(PrimRef p, const Ray& r) const {
        return visit(p, [&](const auto& prim) { return prim.occluded(r); });
    }
    /// Phase two for the hit returned by intersect(p, r, hit) with the same ray.
    [[gnu::always_inline]] SurfaceRecord surface(PrimRef p, const Ray& r, const PrimHit& hit) const {
        if (p.type() == PrimType::triangle) {
            const std::uint32_t i = p.index();
            const auto* n = triangle_normals(i);
            const auto* uv = triangle_uv(i);
            return list<Triangle>()[i].surface(r, hit, n ? n->data() : nullptr, uv ? uv->data() : nullptr);
        }
        return visit(p, [&](const auto& prim) { return prim.surface(r, hit); });
    }
    /// One-sided area (capped cylinders include their caps).
    double area(PrimRef p) const {
        return visit(p, [](const auto& prim) { return prim.area(); });
    }
    std::uint32_t material(PrimRef p) const {
        return visit(p, [](const auto& prim) { return material_of(prim); });
    }
    /// Bytes held by the arrays (capacity, not size).
    std::size_t memory_bytes() const {
        std::size_t n = bytes(triangle_normals_) + bytes(triangle_uv_) + bytes(refs_) + height_field_bytes();
        for_each_type<Primitives>([&]<class P>() {
            if constexpr (!std::is_same_v<P, HeightField>) n += bytes(list<P>());
        });
        return n;
    }
    /// Bytes held by the height fields (heights, coordinates and their hierarchies).
    std::size_t height_field_bytes() const {
        std::size_t n = bytes(list<HeightField>());
        for (const auto& h : list<HeightField>()) n += sizeof(HeightField) + h->memory_bytes();
        return n;
    }
    /// Number of primitives of one type.
    std::size_t count(PrimType t) const {
        std::size_t n = 0;
        for_each_type<Primitives>([&]<class P>() {
            if (t == prim_type_of<P>) n = list<P>().size();
        });
        return n;
    }
    void reserve(PrimType t, std::size_t n) {
        for_each_type<Primitives>([&]<class P>() {
            if (t == prim_type_of<P>) list_of<P>().reserve(n);
        });
    }

    /// The primitives of type P, in the order added (height fields as shared pointers).
    template <class P>
    const std::vector<typename PrimitiveStorage<P>::type>& list() const {
        return std::get<type_index_v<P, Primitives>>(lists_);
    }
    const std::vector<Triangle>& triangles() const { return list<Triangle>(); }
    /// Per-triangle vertex normals: empty if no triangle has any; otherwise one entry per
    /// triangle, all-zero for triangles without normals.
    const std::vector<std::array<Vec3r, 3>>& triangle_normals() const { return triangle_normals_; }
    const std::vector<Disc>& discs() const { return list<Disc>(); }
    const std::vector<Sphere>& spheres() const { return list<Sphere>(); }
    const std::vector<Cylinder>& cylinders() const { return list<Cylinder>(); }
    const std::vector<Ellipsoid>& ellipsoids() const { return list<Ellipsoid>(); }
    const std::vector<Spheroid>& spheroids() const { return list<Spheroid>(); }
    const std::vector<std::shared_ptr<const HeightField>>& height_fields() const { return list<HeightField>(); }

private:
    static constexpr std::array<Vec3r, 3> kNoNormals{};
    static std::array<Vec2r, 3> no_uv() {
        const Real nan = std::numeric_limits<Real>::quiet_NaN();
        return {Vec2r{nan, nan}, Vec2r{nan, nan}, Vec2r{nan, nan}};
    }

    template <class T>
    PrimRef push(std::vector<T>& v, const T& p, PrimType t) {
        if (v.size() > PrimRef::kMaxIndex)
            throw std::length_error("too many primitives of one type (limit 2^29)");
        const PrimRef ref = PrimRef::make(t, std::uint32_t(v.size()));
        v.push_back(p);
        refs_.push_back(ref);
        return ref;
    }
    template <class T>
    static std::size_t bytes(const std::vector<T>& v) { return v.capacity() * sizeof(T); }
    template <class P>
    std::vector<typename PrimitiveStorage<P>::type>& list_of() {
        return std::get<type_index_v<P, Primitives>>(lists_);
    }
    template <class L>
    struct Lists;
    template <class... P>
    struct Lists<TypeList<P...>> {
        using type = std::tuple<std::vector<typename PrimitiveStorage<P>::type>...>;
    };

    typename Lists<Primitives>::type lists_;  ///< one vector per type of Primitives
    std::vector<std::array<Vec3r, 3>> triangle_normals_;
    std::vector<std::array<Vec2r, 3>> triangle_uv_;  ///< NaN first u: none (barycentric uv)
    std::vector<PrimRef> refs_;
};

}  // namespace ararat
