// `ararat export` through the library (ararat/tools/scene_vtk.hpp): the .vtp reopened with VTK's
// XML readers has the expected points, cells, areas and cell/field arrays; clones expanded and
// kept (.vtm: world, instances with transforms, prototypes) describe the same geometry; planes,
// DEMs; atomic writing and its errors. And the preview: a PNG of the requested size with
// pixels other than the background (when an X display is available; else a clear error).
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <limits>
#include <string>
#include <vector>

#include "ararat/core/math.hpp"
#include "ararat/image/image_io.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/tools/scene_vtk.hpp"
#include "catch.hpp"
#include "test_reader_util.hpp"

using ararat::kPi;
using ararat::io::SceneDescription;
using ararat::tools::export_scene_vtk;
using ararat::tools::read_vtk_summary;
using ararat::tools::VtkBlockSummary;
using ararat::tools::VtkExportOptions;
using ararat::tools::VtkInstances;
using reader_test::TempDir;
namespace fs = std::filesystem;

namespace {

SceneDescription read(const TempDir& dir, const std::string& obj,
                      const std::string& matlib = "srm leaf 0.5\nsrm bark 0.2\nsrm soil 0.1\nground soil\n") {
    const std::string lib = dir.write("m.matlib", matlib);
    const std::string f = dir.write("s.obj", obj);
    ararat::io::ReadOptions ro;
    ro.material_libraries = {lib};
    return ararat::io::read_scene(f, ro);
}

std::uint64_t count(const std::vector<std::int32_t>& v, std::int32_t x) {
    std::uint64_t n = 0;
    for (auto a : v) n += a == x;
    return n;
}

/// Area of the regular n-gon inscribed in a circle of radius r.
double ngon(int n, double r) { return 0.5 * n * r * r * std::sin(2 * kPi / n); }

}  // namespace

TEST_CASE("export: every primitive's tessellation, the cell arrays and name tables, read back by VTK", "[vtk][export]") {
    TempDir dir;
    const SceneDescription d = read(dir,
                                    "usemtl soil\nv -2 -2 0\nv 2 -2 0\nv 2 2 0\nv -2 2 0\nf 1 2 3 4\n"  // 4 points, 2 cells
                                    "!{\ng crown\nusemtl leaf\nv 0 0 1\nv 0 0 1\ndisc -2 -1 0.5\n"      // 24 points, 1 cell
                                    "v 0 0 2\nsph -1 0.25\n"                                           // 266 points, 288 cells
                                    "usemtl bark\nv 0 0 0\nv 0 0 1\nccyl -2 -1 0.1\n"                  // 48 points, 26 cells
                                    "v 1 1 0\nell -1 0.2 0.3 0.4\n"                                    // 266, 288
                                    "v -1 -1 0\nv -1 -1 1\nspheroid -2 -1 0.2\n!}\n");                 // 266, 288
    const std::string out = dir / "s.vtp";
    const auto s = export_scene_vtk(d, out);
    CHECK(s.points == 4 + 24 + 266 + 48 + 266 + 266);
    CHECK(s.cells == 2 + 1 + 288 + 26 + 288 + 288);
    CHECK(s.instances == 0);
    REQUIRE(s.files == std::vector<std::string>{out});
    const auto blocks = read_vtk_summary(out);
    REQUIRE(blocks.size() == 1);
    const VtkBlockSummary& b = blocks[0];
    CHECK(b.points == s.points);
    CHECK(b.cells == s.cells);
    CHECK(b.cell_arrays == std::vector<std::string>{"material", "group", "primitive", "prototype", "instance"});
    for (const char* f : {"material_names", "group_names", "primitive_names", "scene", "segments"})
        CHECK(std::find(b.field_arrays.begin(), b.field_arrays.end(), f) != b.field_arrays.end());
    REQUIRE(b.material.size() == b.cells);
    REQUIRE(b.material_names.size() == d.materials.size());
    const auto idx = [&](const char* n) { return std::int32_t(ararat::io::find_material(d, n)); };
    CHECK(b.material_names[std::size_t(idx("leaf"))] == "leaf");
    CHECK(count(b.material, idx("soil")) == 2);
    CHECK(count(b.material, idx("leaf")) == 1 + 288);
    CHECK(count(b.material, idx("bark")) == 26 + 288 + 288);
    CHECK(b.primitive_names.at(std::size_t(b.primitive[2])) == "disc");
    CHECK(b.cell_sizes[2] == 24);
    CHECK(count(b.primitive, 0) == 2);  // triangles
    CHECK(count(b.primitive, 4) == 26);  // closed_cylinder
    CHECK(b.group_names.at(std::size_t(b.group[2])) == "crown");
    CHECK(b.group_names.at(std::size_t(b.group[0])) == "(root)");
    CHECK(count(b.prototype, -1) == b.cells);
    // areas: the soil quad, the 24-gon, the sphere's mesh (a little under 4 pi r^2)
    CHECK(b.bounds[0] == -2.0);
    CHECK(b.bounds[5] == Approx(2.25));
    const double expect_min = 16 + ngon(24, 0.5);
    CHECK(b.area > expect_min);
    // segments: a coarser tessellation has fewer points
    VtkExportOptions o;
    o.segments = 6;
    const auto s6 = export_scene_vtk(d, out, o);
    CHECK(s6.points == 4 + 6 + (2 + 2 * 6) + 12 + 2 * (2 + 2 * 6));
    CHECK(read_vtk_summary(out)[0].cells == s6.cells);
    // the disc alone: its polygon's area is the inscribed 24-gon's
    const SceneDescription disc = read(dir, "usemtl leaf\nv 0 0 1\nv 0 0 1\ndisc -2 -1 0.5\n");
    export_scene_vtk(disc, out);
    CHECK(read_vtk_summary(out)[0].area == Approx(ngon(24, 0.5)).epsilon(1e-12));
}

TEST_CASE("export: clones expanded and kept describe the same geometry", "[vtk][export]") {
    TempDir dir;
    const SceneDescription d = read(dir,
                                    "usemtl soil\nv 0 0 0\nv 6 0 0\nv 6 6 0\nv 0 6 0\nf 1 2 3 4\n"
                                    "!{\n#define\ng plant\nusemtl leaf\nv 0 0 1\nv 1 0 1\ndisc -2 -1 0.2\n"
                                    "v 0 0 0\nv 0.3 0 0.5\nv 0 0.3 0.8\nf -3 -2 -1\n!}\n"
                                    "!{\n#define\ng pair\nclone 0 0 0 plant\nclone 1 0 0 Rz 90 plant\n!}\n"
                                    "clone 1 1 0 plant\nclone 3 1 0 Rz 45 plant\nclone 1 4 0 pair\nclone 4 4 0 Transform 2 0 0 0 1 0 0 0 1 pair\n");
    // plant: 24 + 3 points, 2 cells; rendered: 2 + 2 x 2 = 6 plant instances (+ 2 pair instances)
    const std::string out = dir / "c.vtp";
    const auto s = export_scene_vtk(d, out);
    CHECK(s.instances == 8);
    CHECK(s.cells == 2 + 6 * 2);
    CHECK(s.points == 4 + 6 * 27);
    const VtkBlockSummary e = read_vtk_summary(out).at(0);
    CHECK(e.cells == s.cells);
    const auto plant = std::int32_t(ararat::io::find_group(d, "plant"));
    CHECK(count(e.prototype, plant) == 12);
    CHECK(count(e.prototype, -1) == 2);
    // the stretched pair: its plants' discs are ellipses of twice the area (x stretched by 2)

    // keep: a .vtm
    const std::string vtm = dir / "c.vtm";
    VtkExportOptions o;
    o.instances = VtkInstances::keep;
    const auto k = export_scene_vtk(d, vtm, o);
    CHECK(k.prototypes == 1);  // plant; pair has no cells of its own (its clones are instances)
    CHECK(k.instances == 8);
    CHECK(k.files.size() == 1 + 3);
    for (const auto& f : k.files) CHECK(fs::is_regular_file(f));
    const auto blocks = read_vtk_summary(vtm);
    REQUIRE(blocks.size() == 3);
    CHECK(blocks[0].name == "world");
    CHECK(blocks[0].cells == 2);
    CHECK(blocks[1].name == "instances");
    CHECK(blocks[1].points == 6);  // the plant instances
    CHECK(blocks[1].point_arrays == std::vector<std::string>{"prototype", "instance", "transform"});
    REQUIRE(blocks[1].transforms.size() == 6 * 9);
    const VtkBlockSummary* pb = nullptr;
    for (const auto& b : blocks)
        if (b.name == "prototype plant") pb = &b;
    REQUIRE(pb);
    CHECK(pb->cells == 2);
    CHECK(pb->points == 27);
    // expanding the kept instances (point p -> M p + t, M column-major) gives, instance by
    // instance, the points of the expanded .vtp in the same order
    const auto& ib = blocks[1];
    REQUIRE(ib.instance_prototype.size() == 6);
    REQUIRE(ib.instance_id.size() == 6);
    CHECK(count(ib.instance_prototype, plant) == 6);
    double worst = 0;
    for (std::uint64_t i = 0; i < ib.points; ++i) {
        if (ib.instance_prototype[i] != plant) continue;
        const double* M = &ib.transforms[9 * i];
        const double* t = &ib.point_coords[3 * i];
        // the expanded cells of this instance and their points in order of first use
        std::vector<std::int64_t> used;
        std::uint64_t at = 0;
        for (std::uint64_t c = 0; c < e.cells; ++c) {
            for (std::uint64_t q = 0; q < e.cell_sizes[c]; ++q) {
                const std::int64_t id = e.connectivity[at + q];
                if (e.instance[c] == ib.instance_id[i] && std::find(used.begin(), used.end(), id) == used.end())
                    used.push_back(id);
            }
            at += e.cell_sizes[c];
        }
        REQUIRE(used.size() == pb->points);
        for (std::uint64_t p = 0; p < pb->points; ++p) {
            const double* x = &pb->point_coords[3 * p];
            for (int r = 0; r < 3; ++r) {
                const double y = M[r] * x[0] + M[r + 3] * x[1] + M[r + 6] * x[2] + t[r];
                worst = std::max(worst, std::abs(y - e.point_coords[3 * std::size_t(used[p]) + std::size_t(r)]));
            }
        }
    }
    CHECK(worst < 1e-12);
    // areas: the plant's 24-gon and facet; in the x-stretched pair (M = diag(2, 1, 1)) a disc of
    // unit normal n has its area times det(M) |M^-T n|: sqrt(2.5) for the first plant's
    // n = (1, 0, 1) / sqrt 2, 2 for the second's (turned by Rz 90: n = (0, 1, 1) / sqrt 2); their
    // facets' cross products worked out by hand
    const double plant_area = pb->area;
    CHECK(plant_area == Approx(ngon(24, 0.2) + 0.5 * std::sqrt(0.0882)).epsilon(1e-12));
    CHECK(e.area == Approx(36 + 4 * plant_area + (2 + std::sqrt(2.5)) * ngon(24, 0.2) + 0.5 * (std::sqrt(0.2853) + std::sqrt(0.18))).epsilon(1e-12));
    // exporting again over the same name replaces the files (the folder holds only earlier blocks)
    CHECK(export_scene_vtk(d, vtm, o).files.size() == 4);
    // a folder of that name with other files in it is not touched
    dir.write("c2/notes.txt", "mine\n");
    reader_test::require_error([&] { export_scene_vtk(d, dir / "c2.vtm", o); }, dir / "c2.vtm: ", "holds other files");
    CHECK(fs::exists(dir / "c2/notes.txt"));
    CHECK(!fs::exists(dir / "c2.vtm"));
    // wrong extensions
    reader_test::require_error([&] { export_scene_vtk(d, dir / "c.vtp", o); }, dir / "c.vtp: ", "must end in .vtm");
    reader_test::require_error([&] { export_scene_vtk(d, dir / "c.obj"); }, dir / "c.obj: ", "must end in .vtp");
}

TEST_CASE("export: planes as quads over the scene, DEMs as height fields, atomic writes", "[vtk][export]") {
    TempDir dir;
    dir.write("g.asc", "placeholder: the raster is made by the test's reader\n");
    const SceneDescription d = read(dir,
                                    "usemtl soil\nv 0 0 1\nv 0 0 0\nplane -2 -1\n"
                                    "usemtl leaf\nv 2 3 1\nv 0 0 1\ndisc -2 -1 0.5\n"
                                    "usemtl soil\ndem -filename g.asc -origin 10 20 5\n");
    const std::string out = dir / "p.vtp";
    // without a raster reader the DEM is left out, with a note
    auto s = export_scene_vtk(d, out);
    CHECK(s.cells == 1 + 1);
    REQUIRE(s.notes.size() == 1);
    CHECK(s.notes[0].find("dem") != std::string::npos);
    auto b = read_vtk_summary(out).at(0);
    // the plane's quad spans the disc's xy bounds at z = 0
    CHECK(b.bounds[0] == 1.5);
    CHECK(b.bounds[1] == 2.5);
    CHECK(b.bounds[4] == 0.0);
    CHECK(b.area == Approx(1.0 + ngon(24, 0.5)));
    // a 4 x 3 raster, one nodata sample (column 1, row 1): 11 samples; of the 6 cells, the 4
    // around it are holes: 2 cells, 4 triangles
    VtkExportOptions o;
    o.load_dem = [](const ararat::DemDesc&) {
        ararat::DemRaster r;
        r.cols = 4, r.rows = 3, r.x0 = 0, r.y0 = 3, r.dx = 1, r.dy = -1;
        r.heights = {1, 2, 3, 4, 5, std::numeric_limits<float>::quiet_NaN(), 7, 8, 9, 10, 11, 12};
        return r;
    };
    s = export_scene_vtk(d, out, o);
    b = read_vtk_summary(out).at(0);
    CHECK(b.cells == 1 + 1 + 4);
    CHECK(count(b.primitive, 8) == 4);
    CHECK(b.points == 4 + 24 + 11);
    // -origin 10 20 5: the south-west outer corner at (10, 20), heights + 5; samples at pixel centres
    CHECK(b.bounds[0] == 1.5);   // the disc (the plane quad now spans the DEM too)
    CHECK(b.bounds[1] == 13.5);  // the last sample column's centre
    CHECK(b.bounds[3] == 22.5);
    CHECK(b.bounds[5] == 17.0);
    // atomic: a folder that does not exist is an IoError naming the file, nothing left behind
    reader_test::require_error([&] { export_scene_vtk(d, dir / "no/such/p.vtp"); }, dir / "no/such/p.vtp: ");
    // an existing file is replaced whole; no temporary files remain
    const auto before = fs::file_size(out);
    export_scene_vtk(d, out);
    CHECK(fs::file_size(out) != before);
    for (const auto& f : fs::directory_iterator(dir.path)) CHECK(f.path().filename().string().rfind(".p.vtp", 0) != 0);
    // reading back a file that is not VTK
    reader_test::require_error([&] { read_vtk_summary(dir / "g.asc"); }, dir / "g.asc: ");
}

TEST_CASE("preview: a PNG of the requested size with pixels other than the background", "[vtk][preview]") {
    TempDir dir;
    const SceneDescription d = read(dir,
                                    "usemtl soil\nv 0 0 0\nv 4 0 0\nv 4 4 0\nv 0 4 0\nf 1 2 3 4\n"
                                    "usemtl leaf\nv 2 2 1\nv 0 0 1\ndisc -2 -1 1\nusemtl bark\nv 1 1 0\nv 1 1 1\ncyl -2 -1 0.1\n");
    ararat::tools::PreviewOptions o;
    o.width = 320;
    o.height = 200;
    const std::string png = dir / "p.png";
    std::string why;
    if (!ararat::tools::preview_available(&why)) {
        // the library needs a display; the command starts one (test_vtk_cli.cpp)
        reader_test::require_error([&] { ararat::tools::render_scene_preview(d, png, o); }, "preview: ");
        WARN("no X display here: the library-level preview is not rendered (" << why << ")");
        CHECK(!fs::exists(png));
        return;
    }
    const auto s = ararat::tools::render_scene_preview(d, png, o);
    CHECK(s.materials.size() == 3);
    const auto img = ararat::image::read_image(png);
    CHECK(img.width == 320);
    CHECK(img.height == 200);
    REQUIRE(img.channels.size() >= 3);
    std::size_t other = 0;
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x)
            if (std::abs(img.at(x, y, 0) - 0.97f) > 0.02f || std::abs(img.at(x, y, 2) - 0.99f) > 0.02f) ++other;
    CHECK(other > 320 * 200 / 10);
}
