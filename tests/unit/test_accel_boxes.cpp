// User boxes and unused prototypes change nothing and cost nothing (scene/build_geometry.hpp):
// - the same leaves flat, in a box each, in named boxes, in nested boxes and in boxes whose
//   `transformation_matrix translate` holds the leaf's position (coordinates on a dyadic grid, so
//   that every transform is exact) give the same geometry bit for bit: stored primitives, memory,
//   and the closest hit (t, primitive, prototype) and any-hit of every ray;
// - a `#define` group that nothing clones adds no stored primitive, instance, prototype or
//   memory; its DEM's raster is never read, and its materials are not used
//   (materials_used_by_primitives): a material map that only it names is never loaded;
// - rendered_groups: what sub-groups and clones reach from the root.
#include <cstdint>
#include <cstring>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/io/scene_reader.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "ararat/scene/build_materials.hpp"
#include "ararat/scene/synthetic.hpp"
#include "catch.hpp"
#include "test_accel_util.hpp"

using namespace ararat;
using namespace ararat::accel_test;

namespace {

enum class Layout { flat, boxed, named, nested, translated };

/// On the grid of 1/1024 m: sums and differences of such numbers below 2^20 m are exact.
double grid(double x) { return std::round(x * 1024) / 1024; }

/// n leaves (triangles or discs) of a Poisson canopy, their vertices on the grid, as scene text.
std::string leaves_text(std::size_t n, bool triangles, Layout l, const std::string& extra = "") {
    SceneDescription c;
    synthetic::add_poisson_canopy(c, synthetic::bench_canopy(n, triangles, 7));
    const std::size_t per = triangles ? 3 : 2, count = triangles ? c.triangles.size() : c.discs.size();
    std::ostringstream os;
    os.precision(17);
    os << "usemtl leaf\n";
    for (std::size_t i = 0; i < count; ++i) {
        const Vec3d o{grid(c.vertices[per * i].x), grid(c.vertices[per * i].y), grid(c.vertices[per * i].z)};
        if (l == Layout::nested && i % 10 == 0) os << "!{\ng branch" << i / 10 << "\n";
        if (l != Layout::flat) os << "!{\n";
        if (l == Layout::named || l == Layout::nested) os << "g leaf" << i << "\n";
        if (l == Layout::translated) os << "transformation_matrix translate " << o.x << ' ' << o.y << ' ' << o.z << "\n";
        for (std::size_t k = 0; k < per; ++k) {
            const Vec3d& p = c.vertices[per * i + k];
            Vec3d v{grid(p.x), grid(p.y), grid(p.z)};
            if (l == Layout::translated && (triangles || k == 0)) v = v - o;  // a disc's normal is a direction
            os << "v " << v.x << ' ' << v.y << ' ' << v.z << "\n";
        }
        os << (triangles ? "f -3 -2 -1\n" : "disc -2 -1 0.05\n");
        if (l != Layout::flat) os << "!}\n";
        if (l == Layout::nested && (i % 10 == 9 || i + 1 == count)) os << "!}\n";
    }
    return os.str() + extra;
}

SceneDescription parse(const std::string& text) {
    io::ReadOptions ro;
    ro.require_materials = false;
    return io::parse_scene_text(text, "boxes.obj", ro);
}

/// Boxes of every stored primitive (traced coordinates), for the ray sets.
std::vector<Bbox3<Real>> primitive_boxes(const SceneGeometry& g) {
    std::vector<Bbox3<Real>> b;
    for (const auto& p : g.prototypes())
        for (std::uint32_t i = 0; i < p.primitives.size(); ++i) b.push_back(p.primitives.bounds(p.primitives.ref(i)));
    return b;
}

std::uint32_t bits(Real x) {
    static_assert(sizeof(Real) == 4 || sizeof(Real) == 8);
    if constexpr (sizeof(Real) == 4) {
        std::uint32_t u;
        std::memcpy(&u, &x, 4);
        return u;
    } else {
        std::uint64_t u;
        std::memcpy(&u, &x, 8);
        return std::uint32_t(u ^ (u >> 32));
    }
}

}  // namespace

TEST_CASE("boxes: boxed leaves trace bit for bit as the same leaves flat", "[accel]") {
    for (const bool triangles : {true, false}) {
        const SceneDescription flat = parse(leaves_text(2000, triangles, Layout::flat));
        const SceneGeometry gf = build_scene_geometry(flat, {}, TbbExecutor{});
        const std::vector<Bbox3<Real>> boxes = primitive_boxes(gf);
        const std::vector<Ray> rays = hard_rays(boxes, gf.bounds(), 20000, 11);
        for (const Layout l : {Layout::boxed, Layout::named, Layout::nested, Layout::translated}) {
            INFO((triangles ? "triangles, layout " : "discs, layout ") << int(l));
            const SceneDescription d = parse(leaves_text(2000, triangles, l));
            REQUIRE(d.groups.size() > 2000);
            const SceneGeometry g = build_scene_geometry(d, {}, TbbExecutor{});
            CHECK(g.prototypes().size() == gf.prototypes().size());
            CHECK(g.stored_primitive_count() == gf.stored_primitive_count());
            CHECK(g.memory_bytes() == gf.memory_bytes());
            CHECK((g.offset().x == gf.offset().x && g.offset().y == gf.offset().y && g.offset().z == gf.offset().z));
            REQUIRE(primitive_boxes(g).size() == boxes.size());
            std::size_t hits = 0, differ = 0;
            for (const Ray& r0 : rays) {
                Ray a = r0, b = r0;
                TraceHit ha, hb;
                const bool fa = gf.intersect(a, ha), fb = g.intersect(b, hb);
                if (fa) ++hits;
                if (fa != fb || (fa && (bits(a.t_max) != bits(b.t_max) || ha.prim != hb.prim ||
                                        ha.prototype != hb.prototype || ha.depth != hb.depth)))
                    ++differ;
                if (gf.occluded(r0) != g.occluded(r0)) ++differ;
            }
            CHECK(hits > rays.size() / 10);
            CHECK(differ == 0);
        }
    }
}

TEST_CASE("boxes: a #define group nothing clones costs no stored geometry", "[accel]") {
    const std::string spare = [] {
        std::string s = leaves_text(1000, true, Layout::flat);
        return "!{\n#define\ng spare\n" + s.substr(s.find('\n') + 1) + "!}\n";
    }();
    const SceneDescription plain = parse(leaves_text(500, true, Layout::flat));
    const SceneDescription unused = parse(leaves_text(500, true, Layout::flat, spare));
    REQUIRE(unused.triangles.size() > plain.triangles.size() + 900);
    const SceneGeometry gp = build_scene_geometry(plain), gu = build_scene_geometry(unused);
    CHECK(gu.stored_primitive_count() == gp.stored_primitive_count());
    CHECK(gu.instanced_primitive_count() == gp.instanced_primitive_count());
    CHECK(gu.prototypes().size() == gp.prototypes().size());
    CHECK(gu.memory_bytes() == gp.memory_bytes());
    // cloned, it is built (once) and rendered
    const SceneDescription cloned = parse(leaves_text(500, true, Layout::flat, spare + "clone 0 0 10 spare\n"));
    const SceneGeometry gc = build_scene_geometry(cloned);
    CHECK(gc.stored_primitive_count() == unused.triangles.size());
    CHECK(gc.prototypes().size() == gp.prototypes().size() + 1);
}

TEST_CASE("boxes: an unused prototype's DEM is never read, a cloned one's is", "[accel]") {
    for (const bool clone : {false, true}) {
        SceneDescription d = parse(leaves_text(50, true, Layout::flat, std::string("!{\n#define\ng hill\n!}\n") +
                                                                           (clone ? "clone 0 0 0 hill\n" : "")));
        const std::uint32_t hill = io::find_group(d, "hill");
        REQUIRE(hill != kNone);
        DemDesc dem;
        dem.filename = "hill.tif";
        dem.tag = {0, hill};
        d.dems.push_back(dem);
        int reads = 0;
        BuildSceneOptions o;
        o.load_dem = [&](const DemDesc&) {
            ++reads;
            DemRaster r;
            r.cols = r.rows = 2;
            r.heights = {0, 1, 1, 0};
            return r;
        };
        const SceneGeometry g = build_scene_geometry(d, o);
        CHECK(reads == (clone ? 1 : 0));
        CHECK(g.has_height_fields() == clone);
    }
}

TEST_CASE("boxes: materials only an unused prototype uses are not used, their maps not read", "[accel]") {
    for (const bool clone : {false, true}) {
        SceneDescription d =
            parse(leaves_text(50, true, Layout::flat,
                              "!{\n#define\ng mapped\nusemtl leafmap\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf -3 -2 -1\n!}\n" +
                                  std::string(clone ? "clone 0 0 5 mapped\n" : "")));
        const std::uint32_t leaf = io::find_material(d, "leaf"), map = io::find_material(d, "leafmap");
        REQUIRE((leaf != kNone && map != kNone));
        d.materials[leaf].defined = true;
        d.materials[leaf].reflectance = {{550}, {0.5}};
        MaterialDesc& m = d.materials[map];
        m.defined = true;
        m.kind = MaterialDesc::Kind::matmap;
        m.image = "never-read.pgm";
        m.dn_materials = {{0, "leaf"}};
        const std::vector<char> used = io::materials_used_by_primitives(d);
        CHECK(used[leaf] == 1);
        CHECK(used[map] == (clone ? 1 : 0));
        int reads = 0;
        MaterialBuildOptions opt;
        opt.load_dn_image = [&](const std::string& path) {
            CHECK(path == "never-read.pgm");
            ++reads;
            return DnImage{1, 1, {0}};
        };
        std::vector<std::string> warnings;
        build_materials(d, used, WavebandSet::impulses({650}), opt, warnings);
        CHECK(reads == (clone ? 1 : 0));
    }
}

TEST_CASE("boxes: rendered_groups follows sub-groups and clones from the root", "[accel]") {
    SceneDescription d;
    auto group = [&](std::uint32_t parent, bool def) {
        GroupDesc g;
        g.parent = parent;
        g.is_definition = def;
        d.groups.push_back(g);
        d.groups[parent].children.push_back(std::uint32_t(d.groups.size() - 1));
        return std::uint32_t(d.groups.size() - 1);
    };
    const std::uint32_t box = group(0, false), def = group(0, true);
    group(def, false);  // a box in the definition
    group(def, true);   // a definition in the definition, never cloned
    const std::uint32_t by_unused = group(0, true), by_box = group(0, true);
    d.clones.push_back({by_unused, def, {}, {}});  // a clone inside a definition nothing clones
    d.clones.push_back({by_box, box, {}, {}});
    std::vector<char> r = rendered_groups(d);
    CHECK(r == std::vector<char>{1, 1, 0, 0, 0, 0, 1});
    d.clones.push_back({def, 0, {}, {}});  // now the definition is cloned: its clone counts too
    r = rendered_groups(d);
    CHECK(r == std::vector<char>{1, 1, 1, 1, 0, 1, 1});
}
