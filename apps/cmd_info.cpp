// `ararat info SCENE [--json] [--materials LIB]...`: counts, bounds, areas by material and memory
// of a scene file, as read by the extended-Wavefront reader.
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/io/dem_source.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_stats.hpp"
#include "ararat/scene/build_geometry.hpp"
#include "commands.hpp"

namespace ararat::cli {
namespace {

struct InfoOptions {
    std::string scene;
    bool json = false;
    bool allow_undefined = false;
    std::vector<std::string> materials;
};

nlohmann::json counts_json(const io::PrimitiveCounts& c) {
    nlohmann::json j;
    const auto& kinds = io::count_kinds();
    for (std::size_t k = 0; k < kinds.size(); ++k) j[kinds[k].key] = c.n[k];
    j["total"] = c.total();
    return j;
}

/// The CRS's name from its WKT (the first quoted string), or "none".
std::string crs_name(const std::string& wkt) {
    const auto a = wkt.find('"');
    if (a == std::string::npos) return "none";
    const auto b = wkt.find('"', a + 1);
    return b == std::string::npos ? wkt.substr(a + 1) : wkt.substr(a + 1, b - a - 1);
}

/// Each `dem` object's raster (docs/terrain.md), heights included; throws IoError for a raster
/// that cannot be read. Empty without the GDAL adapter.
std::vector<io::DemRaster> dem_rasters(const io::SceneDescription& d) {
    std::vector<io::DemRaster> out;
#if ARARAT_HAVE_HEAVY
    for (const auto& dem : d.dems) out.push_back(io::read_dem_raster(dem.filename));
#else
    (void)d;
#endif
    return out;
}

int run_info(const InfoOptions& o, const GlobalOptions& g) {
    io::ReadOptions ro;
    ro.material_libraries = o.materials;
    ro.require_materials = !o.allow_undefined;
    const io::SceneDescription d = io::read_scene(o.scene, ro);
    // The rasters are read once: their heights go to the statistics (the DEMs' true bounds and
    // areas), the rest stays for the report.
    std::vector<io::DemRaster> dems = dem_rasters(d);
    io::SceneStatsOptions so;
    if (!dems.empty())
        so.load_dem = [&](const io::DemDesc& dem) {
            io::DemRaster& kept = dems[std::size_t(&dem - d.dems.data())];
            std::vector<float> heights = std::move(kept.heights);
            kept.heights = {};
            io::DemRaster r = kept;
            r.heights = std::move(heights);
            return r;
        };
    const io::SceneStats s = io::compute_scene_stats(d, so);
    const std::uint64_t prims = s.stored.total();
    // The traced scene as `render` builds it: memory held (primitives + hierarchies), and the
    // one-sided area of finite primitives per unit area of their xy bounds (an LAI for canopies).
    std::uint64_t traced_bytes = 0;
    bool traced = false;
    if (d.dems.empty()) {
        const SceneGeometry geom = build_scene_geometry(d);
        traced_bytes = geom.memory_bytes();
        traced = true;
    }
    double finite_area = 0;
    for (const auto& m : s.materials) finite_area += std::isfinite(m.area) ? m.area : 0.0;
    const double ground = s.bounds.empty() ? 0.0 : (s.bounds.hi.x - s.bounds.lo.x) * (s.bounds.hi.y - s.bounds.lo.y);
    const double area_index = ground > 0 ? finite_area / ground : 0.0;
    if (o.json) {
        nlohmann::json j;
        j["scene"] = o.scene;
        j["files"] = d.files;
        j["vertices"] = s.vertices;
        j["groups"] = s.groups;
        j["definition_groups"] = s.definition_groups;
        j["clones"] = s.clones;
        j["instanced_clones"] = s.instanced_clones;
        j["stored"] = counts_json(s.stored);
        j["rendered"] = counts_json(s.rendered);
        if (s.bounds.empty())
            j["bounds"] = nullptr;
        else
            j["bounds"] = {{"min", {s.bounds.lo.x, s.bounds.lo.y, s.bounds.lo.z}},
                           {"max", {s.bounds.hi.x, s.bounds.hi.y, s.bounds.hi.z}}};
        j["unbounded"] = s.unbounded;
        j["total_area"] = s.total_area;
        nlohmann::json mats = nlohmann::json::array();
        for (const auto& m : s.materials)
            mats.push_back({{"name", m.name},
                            {"kind", m.kind},
                            {"defined", m.defined},
                            {"primitives", m.primitives},
                            {"area", m.area}});
        j["materials"] = mats;
        j["memory_bytes"] = s.memory_bytes;
        if (traced) j["traced_memory_bytes"] = traced_bytes;
        j["area_index"] = area_index;
        j["memory_bytes_per_primitive"] = prims ? double(s.memory_bytes) / double(prims) : 0.0;
        nlohmann::json dj = nlohmann::json::array();
        for (std::size_t i = 0; i < dems.size(); ++i) {
            const io::DemRaster& r = dems[i];
            dj.push_back({{"file", d.dems[i].filename},
                          {"driver", r.driver},
                          {"cols", r.cols},
                          {"rows", r.rows},
                          {"geotransform", {r.x0, r.dx, 0.0, r.y0, 0.0, r.dy}},
                          {"georeferenced", r.georeferenced},
                          {"crs", crs_name(r.crs_wkt)},
                          {"crs_wkt", r.crs_wkt},
                          {"area_or_point", r.area_or_point},
                          {"nodata_cells", r.nodata_cells}});
        }
        j["dem_rasters"] = dj;
        j["notes"] = s.notes;
        j["warnings"] = d.warnings;
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    std::ostringstream out;
    out << std::setprecision(6);
    out << "scene      " << o.scene << "  (" << s.files << " file" << (s.files == 1 ? "" : "s")
        << " read)\n";
    out << "vertices   " << s.vertices << "\n";
    out << "groups     " << s.groups << " (" << s.definition_groups << " #define), clones "
        << s.clones << " (" << s.instanced_clones << " instances rendered)\n";
    out << "primitives          stored      rendered\n";
    auto num = [](std::uint64_t v) {
        return v == std::numeric_limits<std::uint64_t>::max() ? std::string(">= 2^64")
                                                              : std::to_string(v);
    };
    auto row = [&](const char* name, std::uint64_t a, std::uint64_t b) {
        if (a == 0 && b == 0) return;
        out << "  " << std::left << std::setw(16) << name << std::right << std::setw(10) << num(a)
            << " " << std::setw(13) << num(b) << "\n";
    };
    const auto& kinds = io::count_kinds();
    for (std::size_t k = 0; k < kinds.size(); ++k) row(kinds[k].label, s.stored.n[k], s.rendered.n[k]);
    row("total", s.stored.total(), s.rendered.total());
    if (s.bounds.empty()) {
        out << "bounds     (empty)\n";
    } else {
        out << "bounds     [" << s.bounds.lo.x << ", " << s.bounds.lo.y << ", " << s.bounds.lo.z
            << "] .. [" << s.bounds.hi.x << ", " << s.bounds.hi.y << ", " << s.bounds.hi.z << "]"
            << (s.unbounded ? "  (plus infinite planes)" : "") << "\n";
    }
    for (std::size_t i = 0; i < dems.size(); ++i) {
        const io::DemRaster& r = dems[i];
        out << "dem        " << d.dems[i].filename << ": " << r.driver << ", " << r.cols << " x " << r.rows
            << " pixels of " << r.dx << " x " << -r.dy << ", corner (" << std::setprecision(12) << r.x0 << ", " << r.y0
            << std::setprecision(6) << "), CRS " << crs_name(r.crs_wkt) << ", pixel is " << r.area_or_point
            << (r.georeferenced ? "" : " (not georeferenced: unit pixels)") << ", " << r.nodata_cells
            << " nodata cells\n";
    }
    out << "materials  (rendered primitives, one-sided area)\n";
    for (const auto& m : s.materials)
        out << "  " << std::left << std::setw(16) << m.name << std::setw(12) << m.kind << std::right
            << std::setw(10) << m.primitives << std::setw(16) << m.area
            << (m.defined ? "" : "  (undefined)") << "\n";
    out << "  total area " << s.total_area << "\n";
    out << "area index " << area_index << " (one-sided area of finite primitives / xy bounds area)\n";
    out << "memory     " << s.memory_bytes << " bytes read";
    if (prims)
        out << " (" << double(s.memory_bytes) / double(prims) << " bytes per stored primitive)";
    if (traced) {
        out << "; traced scene " << traced_bytes << " bytes";
        if (prims) out << " (" << double(traced_bytes) / double(prims) << " per primitive, hierarchy included)";
    }
    out << "\n";
    for (const auto& n : s.notes) out << "note: " << n << "\n";
    std::cout << out.str();
    if (!g.quiet)
        for (const auto& w : d.warnings) std::cerr << "ararat: warning: " << w << "\n";
    return 0;
}

}  // namespace

Action add_info(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<InfoOptions>();
    app.add_option("SCENE", o->scene, "object file (extended Wavefront or plain OBJ)")->required();
    app.add_flag("--json", o->json, "print the statistics as JSON");
    app.add_option("--materials", o->materials, "material library to load first (repeatable)")
        ->allow_extra_args(false);
    app.add_flag("--allow-undefined-materials", o->allow_undefined,
                 "accept usemtl names that no library defines (no material range check)");
    return [o, &g] { return run_info(*o, g); };
}

}  // namespace ararat::cli
