// Scene writer (io/scene_writer.hpp, docs/scene-format.md#writing-scenes): reading a written
// scene gives back the description it was written from, field by field (the fixed point
// read(write(read(f))) = read(f)), for every scene of the repository the reader accepts and a
// hand-written one with every keyword; the rendered BRF of the written files is bit for bit that
// of the originals; writes are atomic and their errors name the file.
#include <sys/stat.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_writer.hpp"
#include "ararat/scene/synthetic.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using namespace ararat;
using namespace ararat::io;
using reader_test::TempDir;
namespace fs = std::filesystem;

namespace {

const fs::path kSource = ARARAT_SOURCE_DIR;

bool same(double a, double b) {
    return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b) || (std::isnan(a) && std::isnan(b));
}

bool same_file(const std::string& a, const std::string& b) {
    std::error_code ec;
    return fs::weakly_canonical(a, ec) == fs::weakly_canonical(b, ec);
}

bool is_number(const std::string& s) {
    std::istringstream in(s);
    double x;
    return (in >> x) && in.eof();
}

/// Every difference between two descriptions, except files, warnings and SourceLoc (which name
/// the files read): doubles bit for bit (NaN = NaN), resolved paths by the file they name, the
/// file name of a vpd `omega=FILE` by nothing (its spectrum is compared).
class Differences {
public:
    Differences(const SceneDescription& a, const SceneDescription& b) {
        if (a.vertices.size() != b.vertices.size()) add("vertex count");
        for (std::size_t i = 0; i < std::min(a.vertices.size(), b.vertices.size()); ++i)
            vec("vertex " + std::to_string(i), a.vertices[i], b.vertices[i]);
        if (a.vertex_normals.size() != b.vertex_normals.size()) add("vertex_normals size");
        for (std::size_t i = 0; i < std::min(a.vertex_normals.size(), b.vertex_normals.size()); ++i)
            vec("normal " + std::to_string(i), a.vertex_normals[i], b.vertex_normals[i]);
        if (a.vertex_uv.size() != b.vertex_uv.size()) add("vertex_uv size");
        for (std::size_t i = 0; i < std::min(a.vertex_uv.size(), b.vertex_uv.size()); ++i)
            if (!same(a.vertex_uv[i].x, b.vertex_uv[i].x) || !same(a.vertex_uv[i].y, b.vertex_uv[i].y))
                add("uv " + std::to_string(i));
        list("group", a.groups, b.groups, [&](const GroupDesc& x, const GroupDesc& y) {
            return x.name == y.name && x.is_definition == y.is_definition && x.parent == y.parent &&
                   transform(x.transform, y.transform) && x.children == y.children;
        });
        list("clone", a.clones, b.clones, [&](const CloneDesc& x, const CloneDesc& y) {
            return x.target == y.target && x.group == y.group && transform(x.transform, y.transform);
        });
        list("material", a.materials, b.materials, [&](const MaterialDesc& x, const MaterialDesc& y) {
            return material(x, y);
        });
        auto tag = [](const PrimTag& x, const PrimTag& y) { return x.material == y.material && x.group == y.group; };
        list("triangle", a.triangles, b.triangles, [&](const TriangleDesc& x, const TriangleDesc& y) {
            return x.v[0] == y.v[0] && x.v[1] == y.v[1] && x.v[2] == y.v[2] && tag(x.tag, y.tag);
        });
        list("disc", a.discs, b.discs, [&](const DiscDesc& x, const DiscDesc& y) {
            return x.centre == y.centre && x.normal == y.normal && same(x.radius, y.radius) && tag(x.tag, y.tag);
        });
        list("sphere", a.spheres, b.spheres, [&](const SphereDesc& x, const SphereDesc& y) {
            return x.centre == y.centre && same(x.radius, y.radius) && tag(x.tag, y.tag);
        });
        list("cylinder", a.cylinders, b.cylinders, [&](const CylinderDesc& x, const CylinderDesc& y) {
            return x.base == y.base && x.top == y.top && same(x.radius, y.radius) && x.capped == y.capped &&
                   tag(x.tag, y.tag);
        });
        list("ellipsoid", a.ellipsoids, b.ellipsoids, [&](const EllipsoidDesc& x, const EllipsoidDesc& y) {
            return x.base == y.base && bits(x.semi_axes, y.semi_axes) && tag(x.tag, y.tag);
        });
        list("spheroid", a.spheroids, b.spheroids, [&](const SpheroidDesc& x, const SpheroidDesc& y) {
            return x.base == y.base && x.tip == y.tip && same(x.radius, y.radius) && tag(x.tag, y.tag);
        });
        list("plane", a.planes, b.planes, [&](const PlaneDesc& x, const PlaneDesc& y) {
            return x.normal == y.normal && x.point == y.point && tag(x.tag, y.tag);
        });
        list("dem", a.dems, b.dems, [&](const DemDesc& x, const DemDesc& y) {
            return same_file(x.filename, y.filename) && same(x.extent_x, y.extent_x) && same(x.extent_y, y.extent_y) &&
                   bits(x.origin, y.origin) && x.origin_given == y.origin_given &&
                   same(x.vertical_scale, y.vertical_scale) && same(x.fill, y.fill) && tag(x.tag, y.tag);
        });
    }
    const std::vector<std::string>& list() const { return out_; }
    bool empty() const { return out_.empty(); }
    std::string text() const {
        std::string s;
        for (const std::string& x : out_) s += "  " + x + "\n";
        return s;
    }

private:
    void add(std::string s) {
        if (out_.size() < 20) out_.push_back(std::move(s));
    }
    static bool bits(Vec3d a, Vec3d b) { return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z); }
    void vec(const std::string& what, Vec3d a, Vec3d b) {
        if (!bits(a, b)) add(what);
    }
    static bool transform(const Transform& a, const Transform& b) {
        for (std::size_t i = 0; i < 9; ++i)
            if (!same(a.m[i], b.m[i])) return false;
        return bits(a.t, b.t);
    }
    static bool table(const Tabulated& a, const Tabulated& b) {
        if (a.x.size() != b.x.size() || a.y.size() != b.y.size()) return false;
        for (std::size_t i = 0; i < a.x.size(); ++i)
            if (!same(a.x[i], b.x[i])) return false;
        for (std::size_t i = 0; i < a.y.size(); ++i)
            if (!same(a.y[i], b.y[i])) return false;
        return true;
    }
    static bool material(const MaterialDesc& x, const MaterialDesc& y) {
        bool params = x.params.size() == y.params.size();
        for (std::size_t i = 0; params && i < x.params.size(); ++i) {
            const auto &p = x.params[i], &q = y.params[i];
            params = p.first == q.first &&
                     (p.second == q.second || (p.first == "omega" && !is_number(p.second) && !is_number(q.second)));
        }
        bool weights = x.weights.size() == y.weights.size();
        for (std::size_t i = 0; weights && i < x.weights.size(); ++i) weights = same(x.weights[i], y.weights[i]);
        bool nm = x.map_wavelengths.size() == y.map_wavelengths.size();
        for (std::size_t i = 0; nm && i < x.map_wavelengths.size(); ++i)
            nm = same(x.map_wavelengths[i], y.map_wavelengths[i]);
        return x.name == y.name && x.kind == y.kind && table(x.reflectance, y.reflectance) &&
               table(x.transmittance, y.transmittance) && same(x.p_transmit, y.p_transmit) &&
               x.components == y.components && weights && table(x.rpv_rho0, y.rpv_rho0) &&
               table(x.rpv_k, y.rpv_k) && table(x.rpv_theta, y.rpv_theta) && table(x.rpv_rhoc, y.rpv_rhoc) &&
               params && (x.image == y.image || same_file(x.image, y.image)) && x.dn_materials == y.dn_materials &&
               x.bump_mode == y.bump_mode && same(x.bump_height, y.bump_height) && nm && x.defined == y.defined &&
               x.ground == y.ground;
    }
    template <class T, class Eq>
    void list(const char* what, const std::vector<T>& a, const std::vector<T>& b, Eq eq) {
        if (a.size() != b.size()) add(std::string(what) + " count " + std::to_string(a.size()) + " vs " +
                                      std::to_string(b.size()));
        for (std::size_t i = 0; i < std::min(a.size(), b.size()); ++i)
            if (!eq(a[i], b[i])) add(std::string(what) + " " + std::to_string(i));
    }
    std::vector<std::string> out_;
};

/// Writes d as dir/name.obj (and its library), reads it back with the same options, and
/// requires the same description; also that writing the re-read description gives the same
/// text (the written form is itself a fixed point).
SceneDescription round_trip(const SceneDescription& d, const fs::path& objects, const ReadOptions& ro,
                            const WriteSceneOptions& wo = {}) {
    fs::create_directories(objects.parent_path());
    if (!wo.matlib.empty()) fs::create_directories(fs::path(wo.matlib).parent_path());
    const WrittenScene w = write_scene(d, objects.string(), wo);
    CHECK(w.objects == objects.string());
    for (const std::string& f : w.files) CHECK(fs::is_regular_file(f));
    const SceneDescription back = read_scene(w.objects, ro);
    const Differences diff(d, back);
    INFO("written " << w.objects << "; differences:\n" << diff.text());
    CHECK(diff.empty());
    const std::vector<SceneFile> again = scene_files(back, objects.string(), wo);
    REQUIRE(again.size() == w.files.size());
    for (std::size_t i = 0; i < again.size(); ++i) {
        std::ifstream in(w.files[i], std::ios::binary);
        std::ostringstream text;
        text << in.rdbuf();
        INFO(w.files[i]);
        CHECK(again[i].text == text.str());
    }
    return back;
}

/// The reader's options that accept f (materials required if possible), or false.
bool readable(const std::string& f, ReadOptions& ro, SceneDescription& d) {
    for (bool require : {true, false}) {
        ro.require_materials = require;
        try {
            d = read_scene(f, ro);
            return true;
        } catch (const Error&) {
        }
    }
    return false;
}

std::string slurp(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
}

/// A scene with every primitive, material kind and grouping construct (and images and a DEM
/// from tests/regression/every_keyword), written into dir; returns the object file.
std::string every_construct(const TempDir& dir) {
    const fs::path src = kSource / "tests/regression/every_keyword";
    fs::copy_file(src / "dem.hips", dir.path / "dem.hips");
    fs::copy_file(src / "mask.hips", dir.path / "mask.hips");
    dir.write("leaf3.dat", "# wavelength reflectance transmittance\n400 0.05 0.03\n700 0.08 0.05\n"
                           "750 0.45 0.40\n2500 0.30 0.25\n");
    dir.write("bark2.dat", "400 0.1\n900 0.3\n");
    dir.write("refl.dat", "400 0.1\n650 0.12\n860 0.2\n");
    dir.write("trans.dat", "500 0.2\n800 0.3\n");
    dir.write("omega.dat", "400 0.3\n2500 0.8\n");
    dir.write("tile.matmap", "material_map: mask.hips\nattributes:\n0 leaf\n255 TRANSPARENT\n");
    dir.write("all.matlib", R"(srm soil 0.2
srm leaf leaf3.dat
srm bark bark2.dat 0.3
srm leaf2 rho=0.45 tau=0.40 pt=0.5
srm leaf3 rho=refl.dat tau=0.1
srm leaf4 rho=refl.dat tau=trans.dat
srm third 0.1 0
transparent glass
mix mixed soil 0.25 leaf 0.75
rpv rough rho0=0.1 k=0.6 theta=-0.2
srm p_rho0 0.05
srm p_k 0.6
srm p_theta -0.2
rpv legacy p_rho0 2 p_k 1 p_theta 1
rpv spectral rho0=refl.dat k=0.7 theta=-0.1 rhoc=0.3
mix blend2 rough 0.5 soil 0.5
vpd background omega=0.90 theta=-0.1 lad=1 radius=0.05 chi=0
vpd leaves omega=omega.dat lad=2 radius=0.02 kappa1=0.5 kappa2=0 multiple=0
matmap tilemap tile.matmap
bump dimples mask.hips u material=soil height=0.01
bump bare mask.hips
srmmap land mask.hips nm=650,860
srmmap gray mask.hips
ground soil land
ground WHITE
)");
    return dir.write("scene.obj", R"(# every primitive, material kind, nesting, definitions and clones
mtllib all.matlib
v 0 0 1
v 0 0 0
usemtl soil
plane 1 2
dem -filename dem.hips -extent 4 4 -origin 20 20 0.5 -v 0.01 -fill 0
v -5 -5 0.1
v -4 -5 0.1
v -4 -4 0.1
usemtl leaf2
f 3 4 5
!{
  g parts
  transformation_matrix rotate_about_z_axis 30
  transformation_matrix translate 1 2 3
  usemtl leaf
  v 0 0 1
  sph -1 0.5
  v 1 0 0
  v 1 0 2
  cyl -2 -1 0.1
  usemtl bark
  ccyl -2 -1 0.2
  v 2 0 1
  v 0.1 0.2 0.9
  disc -2 -1 0.3
  usemtl rough
  v 3 0 0
  ell -1 0.5 0.6 0.7
  v 4 0 0
  v 4 1 2
  spheroid -2 -1 0.4
  !{
    g inner
    transformation_matrix scale 0.5
    usemtl WHITE
    v 0 0 5
    sph -1 0.2
    usemtl TRANSPARENT
    v 0 1 5
    v 0 0 1
    disc -2 -1 0.2
    !{
      g innermost
      usemtl legacy
      sph -3 0.1
    !}
    usemtl mixed
    v 1 1 5
    sph -1 0.1
  !}
  usemtl spectral
  v 5 5 5
  sph -1 0.3
  usemtl third
  v 5 6 5
  v 6 6 5
  f -3 -2 -1
!}
!{
  #define
  g bush
  usemtl blend2
  v 0 0 0.5
  sph -1 0.5
  usemtl tilemap
  v 0 0 0
  !n -1 0 0.1 1
  !local -1 0 0
  v 1 0 0
  !n -1 0.1 0 1
  !local -1 1 0
  v 1 1 0
  !n -1 0.1 0.1 1
  !local -1 1 1
  v 0 1 0
  !n -1 -0.1 0.3 0.9
  !local -1 0 1
  f -4 -3 -2 -1
  usemtl dimples
  v 0 0 1
  !local -1 0 0
  v 1 0 1
  !local -1 1 0
  !n -1 0 0 1
  v 1 1 1
  !local -1 1 1
  f -3 -2 -1
!}
clone 3 0 0 bush
clone -3 0 0 Rx 10 Ry 20 Rz 45 bush
clone 0 20 0 Transform 2 0 0 0 3 0 0 0 1 bush
clone 5 5 0 30 bush
!{
  g holder
  transformation_matrix rotate_about_arbitrary_axis 1 1 1 40 0 0 1
  clone 1 1 1 Rz 90 Transform 1 0.2 0 0 1 0 0 0 1 bush
  usemtl leaf3
  v 9 9 9
  v 10 9 9
  v 9 10 9.5
  f -3 -2 -1
!}
!{
  g holder
  usemtl leaf4
  v 9 9 12
  v 10 9 12
  v 9 10 12.5
  f -3 -2 -1
!}
clone 0 0 10 holder
usemtl glass
f 3 4 5
v 100 100 100
)");
}

/// A small BRF job over `objects`, all orders, fixed seed.
RunResult render(const TempDir& dir, const std::string& objects, bool periodic = false) {
    const std::string job = dir.write("job.toml", "[scene]\nobjects = \"" + objects + "\"\n" +
                                                      (periodic ? "periodic = true\ntile = [0, 0, 6, 6]\n" : "") +
                                                      R"([spectral]
bands_nm = [650, 860]
[sun]
zenith_deg = 30.0
azimuth_deg = 20.0
[sensor]
type = "brf"
view_zenith_deg = [0, 40]
view_azimuth_deg = [0, 180]
[sampling]
rays_per_view = 3000
max_order = 0
seed = 11
)");
    RunOptions o;
    o.threads = 2;
    return run_job(load_job(job), o);
}

void require_same_brf(const RunResult& a, const RunResult& b) {
    REQUIRE(a.views.size() == b.views.size());
    bool lit = false;
    for (std::size_t v = 0; v < a.views.size(); ++v) {
        const auto &x = a.views[v], &y = b.views[v];
        REQUIRE(x.brf.value.size() == y.brf.value.size());
        for (std::size_t k = 0; k < x.brf.value.size(); ++k) {
            INFO("view " << v << " band " << k << ": " << x.brf.value[k] << " vs " << y.brf.value[k]);
            CHECK(same(x.brf.value[k], y.brf.value[k]));
            CHECK(same(x.brf.stderr[k], y.brf.stderr[k]));
            CHECK(same(x.multiple.value[k], y.multiple.value[k]));
            lit = lit || x.brf.value[k] > 0;
        }
    }
    CHECK(lit);
}

/// No temporary file of the writer left in dir.
void require_no_temporaries(const fs::path& dir) {
    for (const auto& e : fs::directory_iterator(dir)) {
        const std::string n = e.path().filename().string();
        INFO(n);
        CHECK(!(n.size() > 4 && n[0] == '.' && n.substr(n.size() - 4) == ".tmp"));
    }
}

}  // namespace

TEST_CASE("scene_writer: the comparison notices a changed bit and a reordered list", "[writer]") {
    const SceneDescription d = reader_test::parse("v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\nf 1 2 4\n", false);
    CHECK(Differences(d, d).empty());
    SceneDescription e = d;
    e.vertices[1].x = std::nextafter(1.0, 2.0);
    CHECK(Differences(d, e).list() == std::vector<std::string>{"vertex 1"});
    e = d;
    std::swap(e.triangles[0], e.triangles[1]);
    CHECK(Differences(d, e).list().size() == 2);
    e = d;
    e.groups[0].transform.t.x = -0.0;  // +0 and -0 differ in their bits
    CHECK(!Differences(d, e).empty());
}

TEST_CASE("scene_writer: every scene of the repository that the reader accepts reads back the same", "[writer]") {
    std::vector<std::string> scenes;
    for (const char* top : {"data", "tests"})
        for (const auto& e : fs::recursive_directory_iterator(kSource / top))
            if (e.is_regular_file() && e.path().extension() == ".obj") scenes.push_back(e.path().string());
    std::sort(scenes.begin(), scenes.end());
    TempDir tmp;
    std::vector<std::string> accepted;
    for (std::size_t i = 0; i < scenes.size(); ++i) {
        ReadOptions ro;
        SceneDescription d;
        if (!readable(scenes[i], ro, d)) continue;
        accepted.push_back(fs::relative(scenes[i], kSource).string());
        INFO(scenes[i] << (ro.require_materials ? "" : " (materials not required)"));
        const fs::path out = tmp.path / std::to_string(i);
        round_trip(d, out / "scene.obj", ro);
        WriteSceneOptions rel;  // relative paths, the library in another folder
        rel.paths = PathStyle::relative;
        rel.matlib = (out / "rel" / "lib" / "materials.matlib").string();
        round_trip(d, out / "rel" / "objects" / "scene.obj", ro, rel);
    }
    for (const char* f : {"data/examples/canopy/canopy.obj", "data/examples/librat/scene.obj",
                          "data/examples/valley/valley.obj", "tests/regression/every_keyword/scene.obj",
                          "tests/regression/nested_groups/scene.obj", "tests/regression/cloned_field/scene.obj",
                          "tests/fuzz/regressions/fuzz_scene/clone_bomb.obj",
                          "tests/fuzz/regressions/fuzz_scene/deep_nesting.obj"}) {
        INFO(f);
        CHECK(std::find(accepted.begin(), accepted.end(), f) != accepted.end());
    }
    CHECK(accepted.size() >= 12);
}

TEST_CASE("scene_writer: every primitive, material kind, group, definition and clone reads back the same", "[writer]") {
    TempDir dir;
    const SceneDescription d = read_scene(every_construct(dir));
    // the scene holds what it claims to
    for (std::size_t n : {d.triangles.size(), d.discs.size(), d.spheres.size(), d.cylinders.size(),
                          d.ellipsoids.size(), d.spheroids.size(), d.planes.size(), d.dems.size()})
        CHECK(n > 0);
    CHECK(d.cylinders.size() == 2);
    std::vector<int> kinds(8, 0);
    for (const MaterialDesc& m : d.materials) ++kinds[std::size_t(m.kind)];
    for (int k : kinds) CHECK(k > 0);
    CHECK(d.groups.size() == 7);
    CHECK(d.groups[find_group(d, "innermost")].parent == find_group(d, "inner"));
    CHECK(d.clones.size() == 6);
    CHECK(d.clones.back().target == find_group(d, "holder"));  // the first of the two holders
    CHECK(!d.vertex_normals.empty());
    CHECK(!d.vertex_uv.empty());
    CHECK(d.materials[0].ground);
    CHECK(d.triangles.back().tag.material == find_material(d, "glass"));
    const SceneDescription back = round_trip(d, dir.path / "out" / "copy.obj", {});
    // the written library holds a spectrum file per table and a .matmap
    const std::string lib = slurp((dir.path / "out" / "copy.matlib").string());
    INFO(lib);
    CHECK(lib.find("srm leaf copy.leaf.dat\n") != std::string::npos);
    CHECK(lib.find("srm leaf4 rho=copy.leaf4.rho.dat tau=copy.leaf4.tau.dat\n") != std::string::npos);
    CHECK(lib.find("vpd background omega=0.90 ") != std::string::npos);
    CHECK(lib.find("matmap tilemap copy.tilemap.matmap\n") != std::string::npos);
    CHECK(lib.find("ground WHITE soil land\n") != std::string::npos);
    CHECK(fs::is_regular_file(dir.path / "out" / "copy.leaves.omega.dat"));
}

TEST_CASE("scene_writer: names used before their library, and never defined, keep their order", "[writer]") {
    TempDir dir;
    dir.write("m.matlib", "srm soil 0.3\nsrm dark 0.1\nmix blend soil 0.5 dark 0.5\n");
    // `blend` is named (index 2) before the library defines its components (3, 4); `ghost` never is
    const std::string f = dir.write("s.obj", "v 0 0 1\nv 0 0 0\nusemtl blend\nplane 1 2\nmtllib m.matlib\n"
                                             "usemtl ghost\nsph 2 1\nusemtl dark\nsph 1 1\n");
    ReadOptions ro;
    ro.require_materials = false;
    const SceneDescription d = read_scene(f, ro);
    REQUIRE(d.materials.size() == 6);
    CHECK(d.materials[2].name == "blend");
    CHECK(d.materials[2].components == std::vector<std::uint32_t>{3, 4});
    CHECK(!d.materials[5].defined);
    round_trip(d, dir.path / "out" / "s.obj", ro);
    const std::string text = slurp((dir.path / "out" / "s.obj").string());
    CHECK(text.find("usemtl blend\nusemtl soil\nusemtl dark\nusemtl ghost\nmtllib s.matlib\n") != std::string::npos);
    CHECK(slurp((dir.path / "out" / "s.matlib").string()).find("ghost") == std::string::npos);
}

TEST_CASE("scene_writer: clones of a box whose name another box took first, and of a renamed box", "[writer]") {
    // box 1 is 'a'; box 2 is first 'b', then renamed 'a' (clones of 'b' mean box 2); box 3 is 'c',
    // deep inside a definition, cloned from the top level
    const SceneDescription d = reader_test::parse(R"(v 0 0 0
!{
  g a
  sph 1 1
!}
!{
  g b
  g a
  sph 1 2
!}
!{
  #define
  !{
    g c
    sph 1 3
  !}
!}
clone 1 0 0 a
clone 2 0 0 b
clone 3 0 0 Transform 1 0 0 0 1 0 0 0 2 c
)");
    REQUIRE(d.clones.size() == 3);
    CHECK(d.clones[0].target == 1);
    CHECK(d.clones[1].target == 2);
    CHECK(d.groups[2].name == "a");
    TempDir dir;
    round_trip(d, dir.path / "s.obj", {});
}

TEST_CASE("scene_writer: synthetic canopies, of discs and of triangles, read back the same", "[writer]") {
    TempDir dir;
    ReadOptions ro;
    ro.require_materials = false;  // "leaf" and "soil" are names the canopy uses, not definitions
    for (bool triangles : {false, true}) {
        SceneDescription d = reader_test::parse("", false);  // the built-ins only
        synthetic::CanopyParams p;
        p.tile_x = p.tile_y = 4;
        p.triangles = triangles;
        REQUIRE(synthetic::add_poisson_canopy(d, p) > 1000);
        round_trip(d, dir.path / (triangles ? "triangles.obj" : "discs.obj"), ro);
    }
}

TEST_CASE("scene_writer: coordinates are written exactly (17 digits), or to the precision asked", "[writer]") {
    std::ostringstream s;
    s << "v 500000.123456789 4649776.22482 123.456\nv 500001.5 4649776.25 0.1\nv 500000.1 4649777.3 -0.0\n"
         "f 1 2 3\n";
    std::mt19937_64 rng(3);
    std::uniform_real_distribution<double> utm(0, 1);
    s.precision(17);
    for (int i = 0; i < 3000; ++i) s << "v " << 4e5 + 2e5 * utm(rng) << ' ' << 5e6 * utm(rng) << ' ' << 3000 * utm(rng) << "\n";
    const SceneDescription d = reader_test::parse(s.str(), false);
    TempDir dir;
    round_trip(d, dir.path / "utm.obj", {});
    const std::string text = slurp(dir / "utm.obj");
    CHECK(text.find("v 500000.123456789 4649776.22482 123.456\n") != std::string::npos);
    CHECK(text.find("v 500000.1 4649777.3 -0\n") != std::string::npos);
    WriteSceneOptions coarse;
    coarse.precision = 9;
    const std::vector<SceneFile> files = scene_files(d, dir / "coarse.obj", coarse);
    CHECK(files[0].text.find("v 500000.123 4649776.22 123.456\n") != std::string::npos);
}

TEST_CASE("scene_writer: shading normals read back bit for bit although the reader normalises them", "[writer]") {
    // about 40 % of unit vectors change in the last bit when normalised again
    std::ostringstream s;
    std::mt19937_64 rng(5);
    std::normal_distribution<double> g;
    s.precision(17);
    for (int i = 0; i < 20000; ++i) {
        double n[3] = {g(rng), g(rng), g(rng)};
        if (i % 5 == 1) n[2] = 0;
        else if (i % 7 == 2) n[0] = n[1] = 0;
        s << "v " << i << " 0 0\n!n -1 " << n[0] << ' ' << n[1] << ' ' << n[2] << "\n";
    }
    const SceneDescription d = reader_test::parse(s.str(), false);
    int changed = 0;
    for (const Vec3d& n : d.vertex_normals) changed += !(normalize(n) == n);
    CHECK(changed > 5000);
    TempDir dir;
    round_trip(d, dir.path / "normals.obj", {});
}

TEST_CASE("scene_writer: the rendered BRF of the written scene is that of the original, bit for bit", "[writer][render]") {
    TempDir dir;
    const std::string every = every_construct(dir);
    const std::vector<std::pair<std::string, bool>> scenes{
        {every, false},
        {(kSource / "tests/regression/every_keyword/scene.obj").string(), false},
        {(kSource / "data/examples/canopy/canopy.obj").string(), true}};
    for (std::size_t i = 0; i < scenes.size(); ++i) {
        const auto& [objects, periodic] = scenes[i];
        INFO(objects);
        const fs::path out = dir.path / ("written" + std::to_string(i)) / "scene.obj";
        fs::create_directories(out.parent_path());
        write_scene(read_scene(objects), out.string());
        require_same_brf(render(dir, objects, periodic), render(dir, out.string(), periodic));
    }
}

TEST_CASE("scene_writer: a failed write names the path and leaves the files there unchanged", "[writer]") {
    TempDir dir;
    const SceneDescription d = reader_test::parse("v 0 0 1\nv 0 0 0\nplane 1 2\n");
    // a folder that does not exist
    reader_test::require_error([&] { write_scene(d, dir / "missing/s.obj"); }, dir / "missing/s.obj", "cannot write");
    CHECK(!fs::exists(dir.path / "missing"));
    // a good scene, then a write whose library cannot be written: nothing is replaced
    const std::string good = dir / "s.obj";
    write_scene(d, good);
    const std::string before = slurp(good), lib_before = slurp(dir / "s.matlib");
    const std::string blocker = dir.write("file", "a file, not a folder\n");
    WriteSceneOptions o;
    o.matlib = blocker + "/s.matlib";
    const SceneDescription other = reader_test::parse("v 0 0 1\nv 0 0 5\nplane 1 2\n");
    reader_test::require_error([&] { write_scene(other, good, o); }, o.matlib, "cannot write");
    CHECK(slurp(good) == before);
    CHECK(slurp(dir / "s.matlib") == lib_before);
    require_no_temporaries(dir.path);
    // what the format cannot say fails before anything is written
    SceneDescription blank = other;
    blank.groups[0].name = "a b";
    reader_test::require_error([&] { write_scene(blank, good); }, good, "'a b' cannot be written");
    CHECK(slurp(good) == before);
    // a folder that is not writable (root writes anyway: only checked for other users)
    if (::geteuid() != 0) {
        const fs::path ro = dir.path / "ro";
        fs::create_directories(ro);
        write_scene(d, (ro / "s.obj").string());
        const std::string ro_before = slurp((ro / "s.obj").string());
        ::chmod(ro.c_str(), 0555);
        reader_test::require_error([&] { write_scene(other, (ro / "s.obj").string()); }, (ro / "s.obj").string(),
                                   "cannot write");
        ::chmod(ro.c_str(), 0755);
        CHECK(slurp((ro / "s.obj").string()) == ro_before);
        require_no_temporaries(ro);
    }
}
