// Unit tests of the closed primitive set: PrimRef packing, insertion order, dispatch equal to
// direct calls for every type, per-triangle shading normals, memory accounting.
#include <array>
#include <vector>

#include "ararat/geometry/primitive_set.hpp"
#include "catch.hpp"
#include "geometry_fixtures.hpp"

using namespace ararat;
using namespace ararat::test;

TEST_CASE("PrimRef packs the type in 3 bits and the index in 29", "[geometry]") {
    static_assert(sizeof(PrimRef) == 4);
    for (PrimType t : {PrimType::triangle, PrimType::disc, PrimType::sphere, PrimType::cylinder,
                       PrimType::ellipsoid, PrimType::spheroid}) {
        for (std::uint32_t i : {0u, 1u, 12345u, PrimRef::kMaxIndex}) {
            const PrimRef r = PrimRef::make(t, i);
            CHECK(r.type() == t);
            CHECK(r.index() == i);
            CHECK((r.bits >> 29) == std::uint32_t(t));
        }
    }
    CHECK(PrimRef::kMaxIndex == (1u << 29) - 1);
}

TEST_CASE("PrimitiveSet: insertion order and dispatch match direct calls", "[geometry]") {
    PrimitiveSet set;
    CHECK(set.empty());
    const Triangle tri{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 10};
    const Disc disc{{0, 0, 1}, {0, 0, 1}, 0.5f, 11};
    const Sphere sph{{3, 0, 0}, 0.5f, 12};
    const Cylinder cyl{{-3, 0, 0}, {-3, 0, 1}, 0.2f, 13, true};
    const Ellipsoid ell{{0, 3, 0}, {0.2f, 0.3f, 0.4f}, 14};
    const Spheroid spd{{0, -3, 0}, {0, -3, 1}, 0.7f, 15};
    std::vector<PrimRef> refs;
    refs.push_back(set.add(sph));
    refs.push_back(set.add(tri));
    refs.push_back(set.add(cyl));
    refs.push_back(set.add(disc));
    refs.push_back(set.add(ell));
    refs.push_back(set.add(spd));
    refs.push_back(set.add(tri));
    REQUIRE(set.size() == 7);
    for (std::size_t i = 0; i < refs.size(); ++i) CHECK(set.ref(i) == refs[i]);
    CHECK(refs[0].type() == PrimType::sphere);
    CHECK(refs[1].type() == PrimType::triangle);
    CHECK(refs[6].type() == PrimType::triangle);
    CHECK(refs[6].index() == 1);
    CHECK(set.count(PrimType::triangle) == 2);
    CHECK(set.triangle_normals().empty());

    auto check_same = [&](PrimRef r, const auto& prim) {
        CHECK(set.bounds(r) == prim.bounds());
        CHECK(set.area(r) == prim.area());
        CHECK(set.material(r) == prim.material);
        // rays from above onto the primitive's box centre
        const Vec3d c = Vec3d(prim.bounds().center());
        const Ray ray = make_ray(c + Vec3d{-0.1, -0.05, 5}, {0, 0, -1});
        PrimHit a, b;
        const bool ha = set.intersect(r, ray, a), hb = prim.intersect(ray, b);
        CHECK(ha == hb);
        CHECK(set.occluded(r, ray) == hb);
        REQUIRE(hb);
        CHECK(a.t == b.t);
        const SurfaceRecord sa = set.surface(r, ray, a), sb = prim.surface(ray, b);
        CHECK(sa.p == sb.p);
        CHECK(sa.ng == sb.ng);
        CHECK(sa.uv == sb.uv);
        CHECK(sa.material == prim.material);
    };
    check_same(refs[0], sph);
    check_same(refs[1], Triangle{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 10});
    check_same(refs[2], cyl);
    check_same(refs[3], disc);
    check_same(refs[4], ell);
    check_same(refs[5], spd);
    // whole-set bounds contain every primitive's box
    const Bbox3<Real> all = set.bounds();
    for (std::size_t i = 0; i < set.size(); ++i) {
        const Bbox3<Real> b = set.bounds(set.ref(i));
        CHECK(all.contains(b.lo));
        CHECK(all.contains(b.hi));
    }
    std::size_t min_bytes = 2 * sizeof(Triangle) + sizeof(Disc) + sizeof(Sphere) + sizeof(Cylinder) +
                            sizeof(Ellipsoid) + sizeof(Spheroid) + 7 * sizeof(PrimRef);
    CHECK(set.memory_bytes() >= min_bytes);
}

TEST_CASE("PrimitiveSet: per-triangle vertex normals, only where given", "[geometry]") {
    PrimitiveSet set;
    const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
    const PrimRef plain0 = set.add(t);
    const PrimRef smooth = set.add(t, {Vec3r{0, 0, 1}, Vec3r{1, 0, 1}, Vec3r{0, 1, 1}});
    const PrimRef plain1 = set.add(t);
    REQUIRE(set.triangle_normals().size() == 3);
    const Ray r = make_ray({0.25, 0.5, 1}, {0, 0, -1});
    PrimHit h;
    REQUIRE(set.intersect(smooth, r, h));
    const SurfaceRecord s = set.surface(smooth, r, h);
    const Vec3d want = normalize(Vec3d{0, 0, 1} * 0.25 + Vec3d{1, 0, 1} * 0.25 + Vec3d{0, 1, 1} * 0.5);
    CHECK(double(s.ns.x) == Approx(want.x).margin(1e-6));
    CHECK(double(s.ns.y) == Approx(want.y).margin(1e-6));
    CHECK(double(s.ns.z) == Approx(want.z).margin(1e-6));
    for (PrimRef p : {plain0, plain1}) {
        REQUIRE(set.intersect(p, r, h));
        const SurfaceRecord sp = set.surface(p, r, h);
        CHECK(sp.ns == sp.ng);
    }
}

TEST_CASE("PrimitiveSet: per-triangle (u,v) (`!local`), only where given, from the first triangle on", "[geometry]") {
    // The first triangle added carries (u,v): its table entry must exist (it once did not).
    for (bool uv_first : {true, false}) {
        PrimitiveSet set;
        const Triangle t{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 0};
        const std::array<Vec2r, 3> uv{Vec2r{0.2f, 0.1f}, Vec2r{0.6f, 0.1f}, Vec2r{0.2f, 0.9f}};
        const PrimRef plain = uv_first ? PrimRef{} : set.add(t);
        const PrimRef mapped = set.add(t, nullptr, &uv);
        const PrimRef after = set.add(t);
        REQUIRE(set.triangle_uv(mapped.index()) != nullptr);
        CHECK(set.triangle_uv(after.index()) == nullptr);
        CHECK(set.triangle_normals(mapped.index()) == nullptr);
        const Ray r = make_ray({0.25, 0.5, 1}, {0, 0, -1});  // barycentrics w1 = 0.25, w2 = 0.5
        PrimHit h;
        REQUIRE(set.intersect(mapped, r, h));
        const SurfaceRecord s = set.surface(mapped, r, h);
        CHECK(double(s.uv.x) == Approx(0.2 * 0.25 + 0.6 * 0.25 + 0.2 * 0.5).margin(1e-6));
        CHECK(double(s.uv.y) == Approx(0.1 * 0.25 + 0.1 * 0.25 + 0.9 * 0.5).margin(1e-6));
        REQUIRE(set.intersect(after, r, h));
        const SurfaceRecord sb = set.surface(after, r, h);  // barycentric (u,v)
        CHECK(double(sb.uv.x) == Approx(0.25).margin(1e-6));
        CHECK(double(sb.uv.y) == Approx(0.5).margin(1e-6));
        if (!uv_first) CHECK(set.triangle_uv(plain.index()) == nullptr);
    }
}
