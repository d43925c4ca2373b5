// SceneGeometry (scene/traceable.hpp) built from scene descriptions (scene/build_geometry.hpp):
// - instanced scenes (every primitive type, clones, nested clones, a cloned in-place group,
//   non-uniform scales) give exactly the brute-force closest hit over every rendered primitive
//   (rays moved down each instance chain as the tracer does), any-hit agrees;
// - the flattened copy of a cloned scene gives the same answers within float tolerance;
// - memory grows with unique geometry; a tiled ground has no leaks at edges and vertices;
// - load errors carry file:line.
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/synthetic.hpp"
#include "catch.hpp"
#include "test_accel_util.hpp"

using namespace ararat;
using namespace ararat::accel_test;

namespace {

struct SceneMaker {
    SceneDescription d;
    RngStream rng{1234, 0, 0, 0};
    SceneMaker() { d.files = {"test.obj"}; d.materials.resize(3); }
    double u() { return rng.next_double(); }
    std::uint32_t v(Vec3d p) { d.vertices.push_back(p); return std::uint32_t(d.vertices.size() - 1); }
    std::uint32_t group(const std::string& name, bool def, std::uint32_t parent, Transform t = {}) {
        GroupDesc g;
        g.name = name;
        g.is_definition = def;
        g.parent = parent;
        g.transform = t;
        g.loc = {0, std::uint32_t(10 + d.groups.size())};
        d.groups.push_back(g);
        const auto k = std::uint32_t(d.groups.size() - 1);
        d.groups[parent].children.push_back(k);
        return k;
    }
    void clone(std::uint32_t target, std::uint32_t in, Transform t) {
        d.clones.push_back({target, in, t, {0, std::uint32_t(1000 + d.clones.size())}});
    }
    Vec3d around(Vec3d c, double r) { return c + Vec3d((2 * u() - 1) * r, (2 * u() - 1) * r, (2 * u() - 1) * r); }
    void leaves(std::uint32_t g, Vec3d c, double spread, int n, bool round_too = true) {
        for (int i = 0; i < n; ++i) {
            const Vec3d p = around(c, spread);
            const Vec3d a = random_unit(rng) * 0.08, b = random_unit(rng) * 0.08;
            d.triangles.push_back({{v(p), v(p + a), v(p + b)}, {1, g}});
            if (round_too) d.discs.push_back({v(around(c, spread)), v(random_unit(rng)), 0.02 + 0.05 * u(), {2, g}});
        }
    }
    void solids(std::uint32_t g, Vec3d c, bool ellipsoid) {
        d.spheres.push_back({v(c + Vec3d(0, 0, 1.0)), 0.15, {1, g}});
        d.cylinders.push_back({v(c), v(c + Vec3d(0.05, 0.02, 0.9)), 0.03, true, {2, g}});
        d.cylinders.push_back({v(c + Vec3d(0.3, 0, 0)), v(c + Vec3d(0.2, 0.1, 0.5)), 0.02, false, {2, g}});
        d.spheroids.push_back({v(c + Vec3d(0.2, 0.2, 0.3)), v(c + Vec3d(0.3, 0.3, 0.7)), 0.08, {1, g}});
        if (ellipsoid) d.ellipsoids.push_back({v(c + Vec3d(-0.3, 0.1, 0.2)), {0.1, 0.15, 0.2}, {1, g}});
    }
    static Transform place(double x, double y, double rz, double s = 1) {
        return Transform::translate({x, y, 0}) * Transform::rotate_axis(2, rz) * Transform::scale({s, s, s});
    }
};

/// A field with every primitive type, clones nested 3 deep (root -> pair -> plant -> leafset),
/// a cloned non-definition group with its own transform, and optionally non-uniform scales
/// and rotated ellipsoids (which a flattened copy cannot represent).
SceneDescription field_scene(bool flattenable, Vec3d origin = {0, 0, 0}) {
    SceneMaker m;
    auto& d = m.d;
    const std::uint32_t leafset = m.group("leafset", true, 0);
    m.leaves(leafset, {0, 0, 0}, 0.25, 15);
    const std::uint32_t plant = m.group("plant", true, 0);
    m.solids(plant, {0, 0, 0}, !flattenable);
    m.leaves(plant, {0, 0, 0.8}, 0.3, 5);
    for (int k = 0; k < 5; ++k) {
        Transform t = Transform::translate({0.2 * std::cos(k), 0.2 * std::sin(k), 0.5 + 0.15 * k}) *
                      Transform::rotate_axis(0, 20.0 * k) * Transform::rotate_axis(2, 70.0 * k);
        if (!flattenable && k == 3) t = t * Transform::scale({1.5, 0.7, 1.0});
        m.clone(leafset, plant, t);
    }
    const std::uint32_t pair = m.group("pair", true, 0);
    m.clone(plant, pair, Transform::translate({-0.6, 0, 0}));
    m.clone(plant, pair, Transform::translate({0.6, 0, 0}) * Transform::rotate_axis(2, 90));
    // in-place group with its own transform, cloned too
    const std::uint32_t bush = m.group("bush", false, 0, Transform::translate({8, 3, 0}) * Transform::rotate_axis(2, 30));
    m.leaves(bush, {0, 0, 0.4}, 0.4, 20);
    m.solids(bush, {0.5, 0.5, 0}, false);
    // root content
    for (int i = 0; i < 12; ++i) m.clone(plant, 0, SceneMaker::place(10 * m.u(), 10 * m.u(), 360 * m.u(), i == 5 ? 1.3 : 1.0));
    for (int i = 0; i < 3; ++i) m.clone(pair, 0, SceneMaker::place(10 * m.u(), 10 * m.u(), 360 * m.u()));
    m.clone(bush, 0, SceneMaker::place(2, 8, 45));
    m.clone(bush, 0, SceneMaker::place(6, 1, 200));
    m.leaves(0, {5, 5, 1}, 5, 60);
    d.planes.push_back({m.v({0, 0, 1}), m.v({0, 0, -0.01}), {0, 0}});
    d.groups[0].transform = Transform::translate(origin);
    return d;
}

/// Every rendered primitive's chain, for brute force: (prototype, instance chain).
struct Rendered {
    std::uint32_t prototype;
    std::vector<std::uint32_t> chain;
};
void enumerate(const SceneGeometry& g, std::uint32_t p, std::vector<std::uint32_t>& chain, std::vector<Rendered>& out) {
    out.push_back({p, chain});
    const auto& pr = g.prototypes()[p];
    for (std::uint32_t i = 0; i < pr.instances.size(); ++i) {
        chain.push_back(i);
        enumerate(g, pr.instances[i].prototype, chain, out);
        chain.pop_back();
    }
}

struct Brute {
    bool hit = false;
    TraceHit h;
};
Brute brute_closest(const SceneGeometry& g, const std::vector<Rendered>& all, Ray r) {
    Brute b;
    for (std::uint32_t i = 0; i < g.planes().size(); ++i) {
        PrimHit h;
        if (g.planes()[i].intersect(r, h)) {
            r.t_max = h.t;
            b.hit = true;
            b.h.prim_hit = h;
            b.h.prototype = kPlanePrototype;
            b.h.prim = i;
        }
    }
    for (const Rendered& x : all) {
        Ray l = r;
        std::uint32_t p = g.root();
        for (auto k : x.chain) {
            const auto& inst = g.prototypes()[p].instances[k];
            l = accel::to_local(inst, l);
            p = inst.prototype;
        }
        const PrimitiveSet& ps = g.prototypes()[p].primitives;
        for (std::uint32_t i = 0; i < ps.size(); ++i) {
            PrimHit h;
            if (ps.intersect(ps.ref(i), l, h)) {
                l.t_max = r.t_max = h.t;
                b.hit = true;
                b.h.prim_hit = h;
                b.h.prim = i;
                b.h.prototype = p;
                b.h.depth = std::uint32_t(x.chain.size());
                for (std::size_t k = 0; k < x.chain.size(); ++k) b.h.instance[k] = x.chain[k];
            }
        }
    }
    return b;
}

bool same_surface(const TraceHit& a, const TraceHit& b) {
    if (a.prototype != b.prototype || a.prim != b.prim || a.depth != b.depth) return false;
    for (std::uint32_t k = 0; k < a.depth; ++k)
        if (a.instance[k] != b.instance[k]) return false;
    return true;
}

std::vector<Ray> scene_rays(const SceneGeometry& g, std::size_t n, std::uint64_t seed) {
    std::vector<Bbox3<Real>> boxes;
    for (const auto& p : g.prototypes()) {
        for (std::uint32_t i = 0; i < p.primitives.size(); ++i) {
            // primitive boxes of the root only are in world space; others are local, used
            // only as "some box" positions, which is still a valid (if arbitrary) origin
            if (&p == &g.prototypes()[g.root()]) boxes.push_back(p.primitives.bounds(p.primitives.ref(i)));
        }
        for (const auto& in : p.instances)
            if (&p == &g.prototypes()[g.root()]) boxes.push_back(in.world_bounds);
    }
    Bbox3<Real> b = g.bounds();
    return hard_rays(boxes, b, n, seed);
}

}  // namespace

TEST_CASE("scene: instanced closest hit equals brute force over every rendered primitive", "[accel]") {
    const SceneDescription d = field_scene(false);
    const SceneGeometry g = build_scene_geometry(d);
    // structure: leafset, plant, pair, bush, world
    CHECK(g.prototype_count() == 5);
    CHECK(g.planes().size() == 1);
    CHECK(g.prototypes()[g.root()].height == 3);
    // Prototypes that mix triangles or discs with other primitives or clones keep packets
    // (leaves of one kind), so this test checks that path against brute force too.
    std::size_t mixed = 0, mixed_packets = 0;
    for (const auto& p : g.prototypes()) {
        mixed += p.packing == Prototype::Packing::mixed;
        if (p.packing == Prototype::Packing::mixed) mixed_packets += p.triangle_blocks.size() + p.disc_blocks.size();
    }
    CHECK(mixed >= 1);
    CHECK(mixed_packets >= 1);
    std::vector<Rendered> all;
    std::vector<std::uint32_t> chain;
    enumerate(g, g.root(), chain, all);
    std::size_t rendered = 0;
    for (const auto& x : all) rendered += g.prototypes()[x.prototype].primitives.size();
    CHECK(rendered == g.instanced_primitive_count());
    CHECK(g.stored_primitive_count() < g.instanced_primitive_count() / 5);

    const auto rays = scene_rays(g, 100000, 3);
    std::size_t hits = 0, deep_hits = 0, mismatches = 0, any_mismatches = 0;
    for (const Ray& r0 : rays) {
        const Brute b = brute_closest(g, all, r0);
        Ray r = r0;
        TraceHit h;
        const bool found = g.intersect(r, h);
        bool ok = found == b.hit;
        if (ok && found) {
            ok = r.t_max == b.h.prim_hit.t && (same_surface(h, b.h) || h.prim_hit.t == b.h.prim_hit.t);
            ++hits;
            deep_hits += h.depth >= 2;
        }
        if (!ok) {
            if (mismatches < 5)
                UNSCOPED_INFO("org " << r0.org.x << ' ' << r0.org.y << ' ' << r0.org.z << " dir " << r0.dir.x << ' '
                                     << r0.dir.y << ' ' << r0.dir.z << " found " << found << " t " << r.t_max
                                     << " brute " << b.hit << " t " << b.h.prim_hit.t);
            ++mismatches;
        }
        if (g.occluded(r0) != b.hit) ++any_mismatches;
        if (b.hit) {
            Ray s = r0;
            s.t_max = b.h.prim_hit.t;
            if (g.occluded(s)) ++any_mismatches;
        }
    }
    INFO("hits " << hits << " of " << rays.size() << ", depth >= 2: " << deep_hits);
    CHECK(deep_hits > 100);
    CHECK(hits < rays.size());
    CHECK(mismatches == 0);
    CHECK(any_mismatches == 0);
}

namespace {

/// Flattens every clone of d into world-space primitives of the root group (double precision
/// transforms; similarity transforms only: discs, spheres, cylinders, spheroids keep their kind).
SceneDescription flatten(const SceneDescription& d) {
    SceneDescription f;
    f.files = d.files;
    f.materials = d.materials;
    auto v = [&](Vec3d p) { f.vertices.push_back(p); return std::uint32_t(f.vertices.size() - 1); };
    std::function<void(std::uint32_t, const Transform&)> emit = [&](std::uint32_t g, const Transform& t) {
        double s = 1;
        detail::is_similarity(t, s);
        for (const auto& x : d.triangles)
            if (x.tag.group == g)
                f.triangles.push_back({{v(t.apply_point(d.vertices[x.v[0]])), v(t.apply_point(d.vertices[x.v[1]])),
                                        v(t.apply_point(d.vertices[x.v[2]]))}, {x.tag.material, 0}});
        for (const auto& x : d.discs)
            if (x.tag.group == g)
                f.discs.push_back({v(t.apply_point(d.vertices[x.centre])), v(t.apply_normal(d.vertices[x.normal])),
                                   x.radius * s, {x.tag.material, 0}});
        for (const auto& x : d.spheres)
            if (x.tag.group == g) f.spheres.push_back({v(t.apply_point(d.vertices[x.centre])), x.radius * s, {x.tag.material, 0}});
        for (const auto& x : d.cylinders)
            if (x.tag.group == g)
                f.cylinders.push_back({v(t.apply_point(d.vertices[x.base])), v(t.apply_point(d.vertices[x.top])),
                                       x.radius * s, x.capped, {x.tag.material, 0}});
        for (const auto& x : d.spheroids)
            if (x.tag.group == g)
                f.spheroids.push_back({v(t.apply_point(d.vertices[x.base])), v(t.apply_point(d.vertices[x.tip])),
                                       x.radius * s, {x.tag.material, 0}});
        for (const auto& x : d.planes)
            if (x.tag.group == g)
                f.planes.push_back({v(t.apply_normal(d.vertices[x.normal])), v(t.apply_point(d.vertices[x.point])),
                                    {x.tag.material, 0}});
        for (auto c : d.groups[g].children)
            if (!d.groups[c].is_definition) emit(c, t * d.groups[c].transform);
        for (const auto& c : d.clones)
            if (c.group == g) emit(c.target, t * c.transform * d.groups[c.target].transform);
    };
    emit(0, d.groups[0].transform);
    return f;
}

}  // namespace

TEST_CASE("scene: flattened copy of a cloned scene gives the same hits within float tolerance", "[accel]") {
    // Far from the origin (UTM-sized) so that re-centring is exercised too.
    const Vec3d utm{512345.0, 5123456.0, 80.0};
    const SceneDescription d = field_scene(true, utm);
    const SceneDescription f = flatten(d);
    const SceneGeometry gi = build_scene_geometry(d);
    const SceneGeometry gf = build_scene_geometry(f);
    CHECK(gf.prototype_count() == 1);
    CHECK(gf.stored_primitive_count() == gi.instanced_primitive_count());
    CHECK(std::abs(gi.offset().x - (utm.x + 5)) < 3);  // the field's centre, rounded to 1 m
    CHECK(gi.offset() == gf.offset());
    // Tolerance: both scenes are exact in double up to the float rounding of re-centred
    // coordinates (~6e-8 relative of <= 20 m), of the instance matrices (6e-8 relative) and of
    // the moved rays; the hit distance then differs by ~1e-6 m. We allow 1e-4 relative +
    // 1e-5 m. A disagreement is counted unless it is grazing (a ray through an edge, a vertex
    // or a silhouette): then nudging the origin by +-2e-5 m on some axis changes the answer
    // of one of the two scenes.
    const auto rays = scene_rays(gi, 100000, 5);
    std::size_t hits = 0, mismatches = 0, grazing = 0;
    auto trace = [](const SceneGeometry& g, Ray r, Real& t) {
        TraceHit h;
        const bool found = g.intersect(r, h);
        t = r.t_max;
        return found;
    };
    for (const Ray& r0 : rays) {
        Real ti, tf;
        const bool hi = trace(gi, r0, ti), hf = trace(gf, r0, tf);
        hits += hf;
        const Real tol = Real(1e-4) * std::max(ti, tf) + Real(1e-5) * (Real(1) + length(r0.dir)) / length(r0.dir);
        if (hi == hf && (!hi || std::abs(ti - tf) <= tol)) continue;
        // grazing: either scene's answer changes when the origin is nudged
        bool stable = true;
        for (int a = 0; a < 3 && stable; ++a)
            for (Real s : {Real(-2e-5), Real(2e-5)}) {
                Ray q = r0;
                q.org[std::size_t(a)] += s;
                Real tq, tqi;
                const bool hq = trace(gf, q, tq), hqi = trace(gi, q, tqi);
                if (hq != hf || (hq && std::abs(tq - tf) > tol)) stable = false;
                if (hqi != hi || (hqi && std::abs(tqi - ti) > tol)) stable = false;
            }
        if (stable) {
            if (mismatches < 5)
                UNSCOPED_INFO("org " << r0.org.x << ' ' << r0.org.y << ' ' << r0.org.z << " dir " << r0.dir.x << ' '
                                     << r0.dir.y << ' ' << r0.dir.z << " instanced " << hi << " t " << ti
                                     << " flat " << hf << " t " << tf);
            ++mismatches;
        } else {
            ++grazing;
        }
    }
    INFO("hits " << hits << " grazing " << grazing);
    CHECK(hits > rays.size() / 3);
    CHECK(mismatches == 0);
    CHECK(grazing < rays.size() / 200);
}

TEST_CASE("scene: memory grows with unique geometry (142 plants from 5 prototypes)", "[accel]") {
    SceneMaker m;
    std::vector<std::uint32_t> protos;
    for (int k = 0; k < 5; ++k) {
        const std::uint32_t g = m.group("plant" + std::to_string(k), true, 0);
        m.leaves(g, {0, 0, 1}, 0.5, 400, false);  // 400 triangles each
        protos.push_back(g);
    }
    for (int i = 0; i < 142; ++i) m.clone(protos[std::size_t(i % 5)], 0, SceneMaker::place(40 * m.u(), 40 * m.u(), 360 * m.u()));
    const SceneGeometry g = build_scene_geometry(m.d);
    CHECK(g.stored_primitive_count() == 2000);
    CHECK(g.instanced_primitive_count() == 142 * 400);
    CHECK(g.instance_count() == 142);
    // Flattened, the same field stores 56 800 triangles.
    const SceneGeometry f = build_scene_geometry(flatten(m.d));
    INFO("instanced " << g.memory_bytes() << " B, flattened " << f.memory_bytes() << " B");
    CHECK(g.memory_bytes() * 10 < f.memory_bytes());
    // and ~ 5 prototypes' worth: 2000 triangles plus 142 instances and their hierarchy
    CHECK(g.memory_bytes() < 2000 * 200 + 142 * 400);
}

TEST_CASE("scene: tiled ground mesh has no leaks at edges and vertices through the hierarchy", "[accel]") {
    // 150 x 150 quads of 0.5 m, two triangles each, shared vertices, UTM-sized coordinates.
    SceneDescription d;
    d.files = {"ground.obj"};
    const int n = 150;
    const Vec3d o{500000.0, 4000000.0, 120.0};
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) d.vertices.push_back(o + Vec3d(0.5 * i, 0.5 * j, 0.01 * ((i * 7 + j * 3) % 5)));
    auto at = [&](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            const bool flip = (i + j) % 2;  // alternate diagonals
            if (flip) {
                d.triangles.push_back({{at(i, j), at(i + 1, j), at(i + 1, j + 1)}, {0, 0}});
                d.triangles.push_back({{at(i, j), at(i + 1, j + 1), at(i, j + 1)}, {0, 0}});
            } else {
                d.triangles.push_back({{at(i, j), at(i + 1, j), at(i, j + 1)}, {0, 0}});
                d.triangles.push_back({{at(i + 1, j), at(i + 1, j + 1), at(i, j + 1)}, {0, 0}});
            }
        }
    const SceneGeometry g = build_scene_geometry(d);
    // traced vertex coordinates: exact (multiples of 0.5 relative to a 1 m-rounded centre)
    const Vec3d c = g.offset();
    std::size_t rays = 0, leaks = 0;
    RngStream rng(77, 0, 0, 0);
    for (int j = 1; j < n; ++j)
        for (int i = 1; i < n; ++i)
            for (int k = 0; k < 4; ++k) {
                // aim at a vertex (k = 0), an edge midpoint (1, 2) or a diagonal midpoint (3)
                const double x = 0.5 * i + (k == 1 ? 0.25 : 0.0) + (k == 3 ? 0.25 : 0.0);
                const double y = 0.5 * j + (k == 2 ? 0.25 : 0.0) + (k == 3 ? 0.25 : 0.0);
                const Vec3d target = o + Vec3d(x, y, 0.01 * ((i * 7 + j * 3) % 5)) - c;
                Vec3d dir = k % 2 ? Vec3d(0, 0, -1) : Vec3d(0.3 * (rng.next_double() - 0.5), 0.3 * (rng.next_double() - 0.5), -1);
                Ray r;
                r.dir = Vec3r(dir);
                r.org = Vec3r(target - Vec3d(r.dir) * 10.0);
                TraceHit h;
                ++rays;
                if (!g.intersect(r, h) || !g.occluded(Ray{r.org, r.dir})) ++leaks;
            }
    INFO(rays << " rays");
    CHECK(leaks == 0);
}

TEST_CASE("scene: axis-parallel rays on the planes of leaf boxes, outer mesh edges included", "[accel]") {
    // A flat 16 x 16 grid of unit quads: a ray along -z with dir.x = +-0 whose origin lies on a
    // grid line is on the far (or near) plane of the leaf boxes there, where (plane - org) * inf
    // is NaN in the node test. On the mesh's outer edges only the boxes on one side hold the
    // hit, so a NaN that drops the box loses it. Every sign of zero, every grid line.
    SceneDescription d;
    d.files = {"grid.obj"};
    const int n = 16;
    for (int j = 0; j <= n; ++j)
        for (int i = 0; i <= n; ++i) d.vertices.push_back(Vec3d(i, j, 0));
    auto at = [&](int i, int j) { return std::uint32_t(j * (n + 1) + i); };
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) {
            d.triangles.push_back({{at(i, j), at(i + 1, j), at(i + 1, j + 1)}, {0, 0}});
            d.triangles.push_back({{at(i, j), at(i + 1, j + 1), at(i, j + 1)}, {0, 0}});
        }
    const SceneGeometry g = build_scene_geometry(d);
    const Vec3d c = g.offset();
    std::size_t rays = 0, lost = 0, lost_any = 0, wrong = 0;
    for (int j = 0; j <= 2 * n; ++j)
        for (int i = 0; i <= 2 * n; ++i)
            for (int s = 0; s < 4; ++s) {
                if (i % 2 && j % 2) continue;  // at least one coordinate on a grid line
                Ray r;
                r.org = Vec3r(Vec3d(0.5 * i, 0.5 * j, 3.0) - c);
                r.dir = Vec3r(s & 1 ? -Real(0) : Real(0), s & 2 ? -Real(0) : Real(0), Real(-1));
                ++rays;
                Ray rc = r;
                TraceHit h;
                if (!g.intersect(rc, h)) ++lost;
                else if (rc.t_max != Real(3)) ++wrong;
                if (!g.occluded(r)) ++lost_any;
            }
    INFO(rays << " rays");
    CHECK(rays > 2000);
    CHECK(lost == 0);
    CHECK(lost_any == 0);
    CHECK(wrong == 0);
    // Just outside the outer edges every ray misses.
    std::size_t stray = 0;
    for (int k = 0; k <= 2 * n; ++k) {
        const Real e = Real(n) + Real(1) / Real(1024);
        for (const Vec3d p : {Vec3d(0.5 * k, -1.0 / 1024, 3), Vec3d(0.5 * k, e, 3), Vec3d(-1.0 / 1024, 0.5 * k, 3), Vec3d(e, 0.5 * k, 3)}) {
            Ray r{Vec3r(p - c), Vec3r(0, 0, -1)};
            TraceHit h;
            stray += g.intersect(r, h) + g.occluded(Ray{Vec3r(p - c), Vec3r(0, 0, -1)});
        }
    }
    CHECK(stray == 0);
}

TEST_CASE("scene: a negative t_min is raised to 0", "[accel]") {
    SceneDescription d;
    d.files = {"tri.obj"};
    d.vertices = {Vec3d(0, 0, 0), Vec3d(1, 0, 0), Vec3d(0, 1, 0), Vec3d(0, 0, 2), Vec3d(1, 0, 2), Vec3d(0, 1, 2)};
    d.triangles = {{{0, 1, 2}, {0, 0}}, {{3, 4, 5}, {0, 0}}};
    const SceneGeometry g = build_scene_geometry(d);
    const Vec3r o = Vec3r(Vec3d(0.25, 0.25, 1) - g.offset());
    Ray r{o, Vec3r(0, 0, -1)};
    r.t_min = Real(-5);  // the triangle above the origin (t = -1) is behind: not reported
    TraceHit h;
    REQUIRE(g.intersect(r, h));
    CHECK(r.t_max == Real(1));
    CHECK(r.t_min == Real(0));
    Ray up{o, Vec3r(0, 0, 1)};
    up.t_min = Real(-5);
    up.t_max = Real(0.5);  // nothing in [0, 0.5] above; the lower triangle is at t = -1
    CHECK(!g.occluded(up));
}

TEST_CASE("scene: surface records in world space for instanced primitives", "[accel]") {
    // One sphere (radius 0.5 at the prototype's origin) cloned with rotation, scale 2, offset.
    SceneMaker m;
    const std::uint32_t p = m.group("ball", true, 0);
    m.d.spheres.push_back({m.v({0, 0, 0}), 0.5, {1, p}});
    m.clone(p, 0, Transform::translate({3, 4, 5}) * Transform::rotate_axis(1, 33) * Transform::scale({2, 2, 2}));
    const SceneGeometry g = build_scene_geometry(m.d);
    REQUIRE(g.prototypes()[g.root()].instances.size() == 1);
    const Vec3d centre = Vec3d(3, 4, 5) - g.offset();
    RngStream rng(5, 0, 0, 0);
    int n_hits = 0;
    for (int i = 0; i < 2000; ++i) {
        Ray r;
        r.org = Vec3r(centre + random_unit(rng) * 3.0);
        r.dir = Vec3r(centre + random_unit(rng) * 0.9 - Vec3d(r.org));
        TraceHit h;
        if (!g.intersect(r, h)) continue;
        ++n_hits;
        CHECK(h.depth == 1);
        const SurfaceRecord s = g.surface(r, h);
        const Vec3d pd = Vec3d(s.p) - centre;
        // on the world sphere of radius 1 within the reported error
        const double err = length(Vec3d(s.p_error));
        CHECK(std::abs(length(pd) - 1.0) <= err);
        CHECK(err < 1e-5);
        // outward unit normal
        CHECK(std::abs(length(Vec3d(s.ng)) - 1.0) < 1e-6);
        CHECK(dot(Vec3d(s.ng), pd / length(pd)) > 0.99999);
        // the hit point is on the ray at t
        CHECK(length(Vec3d(r.at(r.t_max)) - Vec3d(s.p)) < 1e-5);
        // an offset origin leaves the surface: the outgoing ray does not re-hit at t ~ 0
        const Vec3r w = s.ng;
        Ray out{offset_ray_origin(s.p, s.p_error, s.ng, w), w};
        TraceHit h2;
        CHECK(!g.intersect(out, h2));
    }
    CHECK(n_hits > 1000);
}

TEST_CASE("scene: load errors carry file:line; dems are rejected", "[accel]") {
    {  // zero-radius disc in a named group
        SceneMaker m;
        const std::uint32_t g = m.group("leafy", false, 0);
        m.d.discs.push_back({m.v({0, 0, 0}), m.v({0, 0, 1}), 0.0, {0, g}});
        try {
            build_scene_geometry(m.d);
            FAIL("no error");
        } catch (const GeometryError& e) {
            CHECK(std::string(e.what()).find("test.obj:11:") == 0);
            CHECK(std::string(e.what()).find("leafy") != std::string::npos);
        }
    }
    {  // a triangle that becomes degenerate in float after conversion (1e-5 m wide at y = 1000 m, below float resolution)
        SceneMaker m;
        m.d.triangles.push_back({{m.v({0, 1000, 0}), m.v({1, 1000, 0}), m.v({2, 1000.00001, 0})}, {0, 0}});
        BuildSceneOptions o;
        o.recentre_grid_m = 0;
        CHECK_THROWS_AS(build_scene_geometry(m.d, o), GeometryError);
    }
    {  // nesting deeper than 8
        SceneMaker m;
        std::uint32_t prev = m.group("g0", true, 0);
        m.d.spheres.push_back({m.v({0, 0, 0}), 1.0, {0, prev}});
        for (int k = 1; k <= 9; ++k) {
            const std::uint32_t g = m.group("g" + std::to_string(k), true, 0);
            m.clone(prev, g, Transform::translate({1, 0, 0}));
            prev = g;
        }
        m.clone(prev, 0, Transform{});
        CHECK_THROWS_WITH(build_scene_geometry(m.d), Catch::Contains("nested deeper than 8"));
    }
    {
        SceneDescription d;
        d.files = {"a.obj"};
        DemDesc dem;
        dem.loc = {0, 7};
        d.dems.push_back(dem);
        CHECK_THROWS_WITH(build_scene_geometry(d), Catch::Contains("a.obj:7:"));
    }
}

TEST_CASE("scene: synthetic canopy (discs and triangles) equals brute force; planes outside the tree", "[accel]") {
    for (bool tri : {false, true}) {
        SceneDescription d;
        synthetic::CanopyParams p;
        p.tile_x = p.tile_y = 3;
        p.lai = 2;
        p.leaf_radius = 0.06;
        p.triangles = tri;
        synthetic::add_poisson_canopy(d, p);
        const SceneGeometry g = build_scene_geometry(d, {}, TbbExecutor{});
        CHECK(g.planes().size() == 1);
        CHECK(g.prototype_count() == 1);
        std::vector<Rendered> all;
        std::vector<std::uint32_t> chain;
        enumerate(g, g.root(), chain, all);
        const auto rays = scene_rays(g, 100000, 9 + tri);
        std::size_t mismatches = 0, ground = 0;
        for (const Ray& r0 : rays) {
            const Brute b = brute_closest(g, all, r0);
            Ray r = r0;
            TraceHit h;
            const bool found = g.intersect(r, h);
            if (found != b.hit || (found && r.t_max != b.h.prim_hit.t)) ++mismatches;
            if (found && g.is_ground(h)) ++ground;
            if (g.occluded(r0) != b.hit) ++mismatches;
        }
        CHECK(mismatches == 0);
        CHECK(ground > 1000);
    }
}
