// `ararat export SCENE OUT.vtp [--instances expand|keep] [--segments N] [--materials LIB]...`: the
// scene as VTK PolyData for ParaView (docs/tools.md; ararat/tools/scene_vtk.hpp).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/dem_source.hpp"
#include "ararat/io/scene_reader.hpp"
#include "commands.hpp"
#if ARARAT_HAVE_HEAVY
#include "ararat/tools/scene_vtk.hpp"
#endif

namespace ararat::cli {
namespace {

struct ExportOptions {
    std::string scene, out, instances = "expand";
    bool allow_undefined = false;
    int segments = 24;
    std::vector<std::string> materials;
};

int run_export(const ExportOptions& o, const GlobalOptions& g) {
#if ARARAT_HAVE_HEAVY
    io::ReadOptions ro;
    ro.material_libraries = o.materials;
    ro.require_materials = !o.allow_undefined;
    const io::SceneDescription d = io::read_scene(o.scene, ro);
    tools::VtkExportOptions eo;
    eo.instances = o.instances == "keep" ? tools::VtkInstances::keep : tools::VtkInstances::expand;
    eo.segments = o.segments;
    eo.load_dem = [](const DemDesc& dem) { return io::read_dem_raster(dem.filename); };
    const tools::VtkExportSummary s = tools::export_scene_vtk(d, o.out, eo);
    if (!g.quiet) {
        std::cout << "wrote " << o.out << ": " << s.points << " points, " << s.cells << " cells";
        if (eo.instances == tools::VtkInstances::keep)
            std::cout << " in " << s.prototypes + 2 << " blocks (world, instances: " << s.listed_instances << " of "
                      << s.prototypes << " prototype" << (s.prototypes == 1 ? "" : "s") << "; " << s.instances
                      << " clone instances in all), " << s.files.size() - 1 << " block files\n";
        else
            std::cout << " (" << s.instances << " clone instances expanded)\n";
        for (const auto& n : s.notes) std::cout << "note: " << n << "\n";
        for (const auto& w : d.warnings) std::cerr << "ararat: warning: " << w << "\n";
    }
    return 0;
#else
    (void)o;
    (void)g;
    throw Error("export needs the VTK adapter; this ararat was built without the heavy adapters");
#endif
}

}  // namespace

Action add_export(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<ExportOptions>();
    app.footer(
        "Writes the scene as VTK PolyData for ParaView (docs/tools.md): facets as triangles; discs,\n"
        "cylinders, spheres, ellipsoids and spheroids tessellated (--segments points around); planes\n"
        "as quads over the scene's xy bounds; DEMs as their triangulated height fields. Cell data:\n"
        "material, group, primitive, prototype, instance (name tables in the field data). Clones are\n"
        "expanded into one .vtp, or kept (--instances keep) in a .vtm: a world block, an instances\n"
        "block (points with a 3x3 'transform' tensor) and a block per prototype. Written atomically.");
    app.add_option("SCENE", o->scene, "object file (extended Wavefront or plain OBJ)")->required();
    app.add_option("OUT", o->out, "output file: .vtp (expand) or .vtm (keep)")->required();
    app.add_option("--instances", o->instances, "clones: expand (one .vtp, default) or keep (.vtm with prototypes and transforms)")
        ->check(CLI::IsMember({"expand", "keep"}));
    app.add_option("--segments", o->segments, "points around discs, cylinders and spheres (default 24)")
        ->check(CLI::Range(3, 1024));
    app.add_option("--materials", o->materials, "material library to load first (repeatable)")->allow_extra_args(false);
    app.add_flag("--allow-undefined-materials", o->allow_undefined,
                 "accept usemtl names that no library defines (no material range check)");
    return [o, &g] { return run_export(*o, g); };
}

}  // namespace ararat::cli
