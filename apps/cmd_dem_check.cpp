// `ararat dem-check DEM [--rays N] [--seed S] [--json] [-v SCALE] [--unconstrained]`: the
// height-field primitive checked against CGAL's exact triangulation of the same raster
// (tools/dem_check.hpp; docs/terrain.md, "Checking a DEM against CGAL").
// Exit status: 0 the check passed, 1 it failed (one line on stderr says why), or the raster
// cannot be read, or this build has no CGAL; 2 usage errors.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <utility>

#include "ararat/core/error.hpp"
#include "ararat/io/dem_source.hpp"
#include "ararat/tools/dem_check.hpp"
#include "commands.hpp"

namespace ararat::cli {
namespace {

struct DemCheckCliOptions {
    std::string dem;
    std::size_t rays = 100000;
    std::uint64_t seed = 1;
    bool json = false;
    double vertical_scale = 1.0;
    bool unconstrained = false;
};

#if ARARAT_HAVE_HEAVY
nlohmann::json counts_json(const tools::DemCheckCounts& c) {
    return {{"rays", c.rays},
            {"cgal_hits", c.cgal_hits},
            {"our_hits", c.our_hits},
            {"agree", c.agree},
            {"hits_agree", c.hits_agree},
            {"misses", c.misses},
            {"false_hits", c.false_hits},
            {"marginal_false_hits", c.marginal_false_hits},
            {"wrong_hits", c.wrong_hits},
            {"wrong_hits_behind", c.wrong_hits_behind},
            {"double_hits", c.double_hits},
            {"in_plane", c.in_plane},
            {"origin_near_plane", c.origin_near_plane},
            {"touches", c.touches},
            {"rim", c.rim},
            {"max_height_error", c.max_height_error},
            {"max_point_error", c.max_point_error},
            {"max_t_rel_error", c.max_t_rel_error},
            {"max_tol_fraction", c.max_tol_fraction}};
}

nlohmann::json report_json(const tools::DemCheckReport& r, const DemCheckCliOptions& o, double cx, double cy) {
    nlohmann::json j;
    j["dem"] = o.dem;
    j["origin"] = {cx, cy};
    j["vertical_scale"] = o.vertical_scale;
    j["seed"] = o.seed;
    j["samples"] = {r.samples_x, r.samples_y};
    j["cells"] = r.cells;
    j["hole_cells"] = r.hole_cells;
    j["constrained"] = r.constrained;
    j["cgal_vertices"] = r.cgal_vertices;
    j["cgal_faces"] = r.cgal_faces;
    j["cgal_surface_faces"] = r.cgal_surface_faces;
    j["triangulation_mismatches"] = r.triangulation_mismatches;
    j["our_area"] = r.our_area;
    j["cgal_area"] = r.cgal_area;
    j["area_rel_error"] = r.area_rel_error;
    j["area_tolerance"] = r.area_tolerance;
    j["cgal_area_uncertainty"] = r.cgal_area_uncertainty;
    j["rays"] = r.rays;
    j["relaunched"] = r.relaunched;
    j["exact_vertex_rays"] = r.exact_vertex_rays;
    j["exact_diagonal_rays"] = r.exact_diagonal_rays;
    // the totals at the top level (every class, relaunch included), and by class
    const nlohmann::json total = counts_json(r.total);
    for (auto it = total.begin(); it != total.end(); ++it)
        if (it.key() != "rays") j[it.key()] = it.value();
    j["total"] = total;
    nlohmann::json classes;
    for (std::size_t c = 0; c < tools::kRayClassCount; ++c)
        classes[tools::ray_class_name(tools::RayClass(c))] = counts_json(r.classes[c]);
    j["classes"] = classes;
    j["seconds"] = {{"triangulation", r.seconds_triangulation},
                    {"area", r.seconds_area},
                    {"tree", r.seconds_tree},
                    {"rays", r.seconds_rays}};
    nlohmann::json ex = nlohmann::json::array();
    for (const tools::DemCheckExample& x : r.examples) {
        nlohmann::json e = {{"class", tools::ray_class_name(x.ray_class)},
                            {"outcome", x.outcome},
                            {"org", x.org},
                            {"dir", x.dir},
                            {"our_hit", x.our_hit},
                            {"cgal_hit", x.cgal_hit}};
        if (x.our_hit) {
            e["our_t"] = x.our_t;
            e["our_p"] = x.our_p;
            e["cell"] = {x.cell_i, x.cell_j, x.triangle};
        }
        if (x.cgal_hit) {
            e["cgal_t"] = x.cgal_t;
            e["cgal_p"] = x.cgal_p;
        }
        ex.push_back(e);
    }
    j["examples"] = ex;
    j["passed"] = r.passed;
    j["failure"] = r.failure;
    return j;
}
#endif

int run_dem_check(const DemCheckCliOptions& o, const GlobalOptions& g) {
    if (!std::isfinite(o.vertical_scale) || o.vertical_scale == 0)
        throw CLI::ValidationError("--vertical-scale", "must be finite and non-zero");
#if ARARAT_HAVE_HEAVY
    io::DemRaster raster = io::read_dem_raster(o.dem);
    // Re-centre in double on the raster's centre (height_field.hpp, "Re-centring"): a UTM
    // corner's float ulp would otherwise be centimetres to decimetres.
    const double cx = raster.x0 + 0.5 * double(raster.cols) * raster.dx;
    const double cy = raster.y0 + 0.5 * double(raster.rows) * raster.dy;
    tools::DemGrid grid;
    grid.x0 = raster.x0 - cx;
    grid.y0 = raster.y0 - cy;
    grid.dx = raster.dx;
    grid.dy = raster.dy;
    grid.nx = std::size_t(raster.cols);
    grid.ny = std::size_t(raster.rows);
    grid.heights = std::move(raster.heights);
    grid.vertical_scale = o.vertical_scale;
    tools::DemCheckOptions opt;
    opt.rays = o.rays;
    opt.seed = o.seed;
    opt.constrain_diagonals = !o.unconstrained;
    tools::DemCheckReport r;
    try {
        r = tools::check_dem(grid, opt);
    } catch (const GeometryError& e) {
        throw GeometryError(o.dem, 0, e.message());  // "ararat: FILE: height field: ..."
    }
    if (o.json) {
        std::cout << report_json(r, o, cx, cy).dump(2) << "\n";
    } else {
        std::ostringstream label;
        label << std::setprecision(12) << o.dem << " (re-centred on " << cx << ", " << cy << ")";
        std::cout << tools::format_dem_check(r, label.str());
    }
    if (!r.passed) {
        std::cerr << "ararat: dem-check: " << o.dem << ": " << r.failure << "\n";
        return 1;
    }
    (void)g;
    return 0;
#else
    (void)g;
    std::cerr << "ararat: dem-check: this build has no CGAL (configure with -DARARAT_WITH_HEAVY=ON)\n";
    return 1;
#endif
}

}  // namespace

Action add_dem_check(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<DemCheckCliOptions>();
    app.add_option("DEM", o->dem, "height raster (any GDAL raster: GeoTIFF, ESRI ASCII grid, ...; or HIPL)")
        ->required();
    app.add_option("--rays", o->rays, "primary rays (default 100000); those that hit are re-launched too")
        ->check(CLI::NonNegativeNumber);
    app.add_option("--seed", o->seed, "seed of the rays (default 1)");
    app.add_flag("--json", o->json, "print the report as JSON");
    app.add_option("-v,--vertical-scale", o->vertical_scale, "multiply the heights by this (default 1)");
    app.add_flag("--unconstrained", o->unconstrained,
                 "let CGAL's Delaunay choose the cell diagonals (a negative control: its symbolic perturbation "
                 "picks a-c in north-up rasters, the other diagonal where x and y grow together)");
    return [o, &g] { return run_dem_check(*o, g); };
}

}  // namespace ararat::cli
