// `ararat lai SCENE [--json] [--materials LIB]... [--ground M...] [--leaf M...] [--tile x0 y0 x1 y1]
// [--bins N] [--layers N] [--z-range LO HI]`: leaf area index per material, the leaf-area-density
// profile and the leaf-angle histogram of a scene (docs/tools.md; ararat/tools/canopy_structure.hpp).
#include <array>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "ararat/io/dem_source.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/tools/canopy_structure.hpp"
#include "commands.hpp"

namespace ararat::cli {
namespace {

struct LaiOptions {
    std::string scene;
    bool json = false;
    bool allow_undefined = false;
    std::vector<std::string> materials, ground, leaf;
    std::vector<double> tile, z_range;
    int bins = 18, layers = 20;
};

int run_lai(const LaiOptions& o, const GlobalOptions& g) {
    io::ReadOptions ro;
    ro.material_libraries = o.materials;
    ro.require_materials = !o.allow_undefined;
    const io::SceneDescription d = io::read_scene(o.scene, ro);
    tools::CanopyOptions co;
    if (!o.tile.empty()) co.tile = std::array<double, 4>{o.tile[0], o.tile[1], o.tile[2], o.tile[3]};
    if (!o.z_range.empty()) co.z_range = std::array<double, 2>{o.z_range[0], o.z_range[1]};
    co.ground_materials = o.ground;
    co.leaf_materials = o.leaf;
    co.angle_bins = o.bins;
    co.layers = o.layers;
#if ARARAT_HAVE_HEAVY
    co.load_dem = [](const DemDesc& dem) { return io::read_dem_raster(dem.filename); };
#endif
    const tools::CanopyStructure c = tools::canopy_structure(d, co);
    const double bw = 90.0 / c.angle_area.size();
    if (o.json) {
        nlohmann::json j;
        j["scene"] = o.scene;
        j["ground"] = {{"rect", c.ground_rect}, {"area", c.ground_area}, {"from", c.tile_given ? "tile" : "footprint"}};
        j["lai"] = c.lai;
        j["leaf_area"] = c.leaf_area;
        nlohmann::json mats = nlohmann::json::array();
        for (const auto& m : c.materials)
            mats.push_back({{"name", m.name},
                            {"index", m.index},
                            {"ground", m.ground},
                            {"leaf", m.leaf},
                            {"flat_primitives", m.flat_primitives},
                            {"solid_primitives", m.solid_primitives},
                            {"flat_area", m.flat_area},
                            {"solid_area", m.solid_area},
                            {"leaf_area", m.leaf_area},
                            {"lai", m.lai}});
        j["materials"] = mats;
        j["instances"] = c.instances;
        j["leaves"] = c.leaves;
        j["ground_primitives"] = c.ground_primitives;
        std::vector<double> zc(c.lad.size());
        for (std::size_t k = 0; k < zc.size(); ++k) zc[k] = c.z_lo + (double(k) + 0.5) * c.dz;
        j["profile"] = {{"z_lo", c.z_lo},          {"z_hi", c.z_hi},           {"dz", c.dz},
                        {"z", zc},                 {"lad", c.lad},             {"lai", c.profile_lai},
                        {"area_below", c.area_below}, {"area_above", c.area_above}};
        std::vector<double> lo(c.angle_area.size());
        for (std::size_t k = 0; k < lo.size(); ++k) lo[k] = double(k) * bw;
        j["leaf_angles"] = {{"bin_width_deg", bw},
                            {"lo_deg", lo},
                            {"area", c.angle_area},
                            {"fraction", c.angle_fraction},
                            {"mean_deg", c.mean_leaf_angle_deg}};
        j["notes"] = c.notes;
        j["warnings"] = d.warnings;
        std::cout << j.dump(2) << "\n";
        return 0;
    }
    std::ostringstream out;
    out << std::setprecision(6);
    out << "scene        " << o.scene << "\n";
    out << std::setprecision(10) << "ground       [" << c.ground_rect[0] << ", " << c.ground_rect[1] << "] .. ["
        << c.ground_rect[2] << ", " << c.ground_rect[3] << "], " << std::setprecision(6) << c.ground_area << " m2 ("
        << (c.tile_given ? "tile" : "xy footprint of the scene") << ")\n";
    out << "LAI          " << c.lai << "  (leaf area " << c.leaf_area << " m2; " << c.instances
        << " clone instances)\n";
    out << "materials    leaf area (m2)        LAI   facets+discs     solids\n";
    for (const auto& m : c.materials) {
        out << "  " << std::left << std::setw(14) << m.name << std::right;
        if (m.ground) {
            out << "  ground (left out)\n";
            continue;
        }
        out << std::setw(12) << m.leaf_area << std::setw(12) << m.lai << std::setw(15) << m.flat_primitives
            << std::setw(11) << m.solid_primitives << (m.leaf ? "" : "  (not a leaf material)") << "\n";
    }
    if (c.leaves == 0) {
        out << "LAD profile  none: no facets or discs of leaf materials\n";
        for (const auto& n : c.notes) out << "note: " << n << "\n";
        std::cout << out.str();
        if (!g.quiet)
            for (const auto& w : d.warnings) std::cerr << "ararat: warning: " << w << "\n";
        return 0;
    }
    out << "LAD profile  " << c.lad.size() << " layers of " << c.dz << " m from z = " << c.z_lo << " to " << c.z_hi
        << " (m2/m3; facets and discs: LAI " << c.profile_lai << ")\n";
    for (std::size_t k = c.lad.size(); k-- > 0;)
        out << "  " << std::setw(10) << c.z_lo + double(k) * c.dz << " .. " << std::left << std::setw(10)
            << (k + 1 == c.lad.size() ? c.z_hi : c.z_lo + double(k + 1) * c.dz) << std::right << std::setw(12) << c.lad[k]
            << "\n";
    out << "leaf angles  area fraction per " << bw << " deg of normal zenith (mean " << c.mean_leaf_angle_deg << " deg)\n";
    for (std::size_t k = 0; k < c.angle_fraction.size(); ++k)
        out << "  " << std::setw(5) << double(k) * bw << " .. " << std::left << std::setw(5) << double(k + 1) * bw
            << std::right << std::setw(12) << c.angle_fraction[k] << "\n";
    for (const auto& n : c.notes) out << "note: " << n << "\n";
    std::cout << out.str();
    if (!g.quiet)
        for (const auto& w : d.warnings) std::cerr << "ararat: warning: " << w << "\n";
    return 0;
}

}  // namespace

Action add_lai(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<LaiOptions>();
    app.footer(
        "Leaf area index of a scene: one-sided leaf area over ground area, per material, with the\n"
        "leaf-area-density profile over height and the leaf-angle histogram (docs/tools.md).\n"
        "Ground is left out: infinite planes, dem objects, materials marked `ground` and --ground.\n"
        "Facets and discs count one-sided; spheres, cylinders, ellipsoids and spheroids at half\n"
        "their surface area (and are not in the profile or the histogram). Clones are expanded.");
    app.add_option("SCENE", o->scene, "object file (extended Wavefront or plain OBJ)")->required();
    app.add_flag("--json", o->json, "print the results as JSON");
    app.add_option("--materials", o->materials, "material library to load first (repeatable)")->allow_extra_args(false);
    app.add_flag("--allow-undefined-materials", o->allow_undefined,
                 "accept usemtl names that no library defines (no material range check)");
    app.add_option("--ground", o->ground, "material names that are ground besides those marked `ground`");
    app.add_option("--leaf", o->leaf, "material names that are leaves (default: every material that is not ground)");
    app.add_option("--tile", o->tile, "ground rectangle x0 y0 x1 y1 (periodic scenes; default: the xy footprint)")
        ->expected(4);
    app.add_option("--bins", o->bins, "leaf-angle histogram bins over 0-90 degrees (default 18: 5 degrees)")
        ->check(CLI::Range(1, 9000));
    app.add_option("--layers", o->layers, "layers of the leaf-area-density profile (default 20)")
        ->check(CLI::Range(1, 1000000));
    app.add_option("--z-range", o->z_range, "heights LO HI of the profile (default: the leaves' z extent)")->expected(2);
    return [o, &g] { return run_lai(*o, g); };
}

}  // namespace ararat::cli
