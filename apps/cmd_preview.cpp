// `ararat preview SCENE OUT.png [--size W H] [--view NAME] [--zenith DEG] [--azimuth DEG] ...`: an
// offscreen picture of the scene, materials coloured (docs/tools.md; ararat/tools/scene_vtk.hpp).
// Debian's VTK 9.1 renders through X only: without DISPLAY the command runs itself again under
// `xvfb-run -a` (once: ARARAT_PREVIEW_XVFB marks the second run).
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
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

struct PreviewCliOptions {
    std::string scene, out, view = "oblique";
    std::vector<int> size;
    double zenith = -1, azimuth = -1e300;
    bool perspective = false, no_legend = false, allow_undefined = false;
    int segments = 16;
    std::vector<std::string> materials;
};

/// The named views: camera zenith and azimuth (clockwise from north) as in the job file.
const std::map<std::string, std::pair<double, double>> kViews = {
    {"oblique", {55, 200}}, {"top", {0, 0}},    {"south", {90, 180}},
    {"north", {90, 0}},     {"east", {90, 90}}, {"west", {90, 270}}};

std::string find_on_path(const std::string& prog) {
    const char* p = std::getenv("PATH");
    std::stringstream ss(p ? p : "/usr/bin:/bin");
    std::string dir;
    while (std::getline(ss, dir, ':')) {
        const std::string f = (dir.empty() ? "." : dir) + "/" + prog;
        if (access(f.c_str(), X_OK) == 0) return f;
    }
    return {};
}

/// Runs this command again under `xvfb-run -a` (a private X server with a 24-bit screen, not
/// reset when a client disconnects); returns only if that is impossible.
void reexec_under_xvfb(int width, int height) {
    const std::string xvfb = find_on_path("xvfb-run");
    if (xvfb.empty()) return;
    std::ifstream in("/proc/self/cmdline", std::ios::binary);
    std::vector<std::string> args;
    for (std::string a; std::getline(in, a, '\0');) args.push_back(a);
    char exe[4096];
    const ssize_t n = readlink("/proc/self/exe", exe, sizeof exe - 1);
    if (args.empty() || n <= 0) return;
    exe[n] = '\0';
    const std::string screen = "-screen 0 " + std::to_string(std::max(1280, width + 16)) + "x" +
                               std::to_string(std::max(1024, height + 16)) + "x24 -noreset";
    std::vector<std::string> cmd = {"xvfb-run", "-a", "-s", screen, exe};
    cmd.insert(cmd.end(), args.begin() + 1, args.end());
    std::vector<char*> argv;
    for (auto& a : cmd) argv.push_back(a.data());
    argv.push_back(nullptr);
    setenv("ARARAT_PREVIEW_XVFB", "1", 1);
    std::fflush(nullptr);
    execv(xvfb.c_str(), argv.data());
    unsetenv("ARARAT_PREVIEW_XVFB");  // exec failed: report the missing display below
}

int run_preview(const PreviewCliOptions& o, const GlobalOptions& g) {
#if ARARAT_HAVE_HEAVY
    tools::PreviewOptions po;
    if (!o.size.empty()) po.width = o.size[0], po.height = o.size[1];
    const auto v = kViews.at(o.view);
    po.view_zenith_deg = o.zenith >= 0 ? o.zenith : v.first;
    po.view_azimuth_deg = o.azimuth > -1e299 ? o.azimuth : v.second;
    po.perspective = o.perspective;
    po.legend = !o.no_legend;
    po.segments = o.segments;
    po.load_dem = [](const DemDesc& dem) { return io::read_dem_raster(dem.filename); };
    // no display: run again under xvfb-run (once); a display that does not work is reported by
    // the render (no probe here: see libararat/src/vtk/x_display.cpp)
    const char* disp = std::getenv("DISPLAY");
    if (!disp || !*disp) {
        if (std::getenv("ARARAT_PREVIEW_XVFB"))
            throw Error("preview: DISPLAY is not set under xvfb-run");
        reexec_under_xvfb(po.width, po.height);
        throw Error("preview: no X display (DISPLAY is not set) and no xvfb-run to start one "
                    "(apt-get install xvfb xauth; VTK 9.1 in Debian renders through X only)");
    }
    io::ReadOptions ro;
    ro.material_libraries = o.materials;
    ro.require_materials = !o.allow_undefined;
    const io::SceneDescription d = io::read_scene(o.scene, ro);
    const tools::PreviewSummary s = tools::render_scene_preview(d, o.out, po);
    if (!g.quiet) {
        std::cout << "wrote " << o.out << ": " << po.width << " x " << po.height << " pixels, " << s.cells
                  << " cells, view zenith " << po.view_zenith_deg << " azimuth " << po.view_azimuth_deg << "\n";
        for (std::size_t k = 0; k < s.materials.size(); ++k) {
            char hex[8];
            std::snprintf(hex, sizeof hex, "#%02x%02x%02x", int(s.colours[k][0] * 255 + 0.5),
                          int(s.colours[k][1] * 255 + 0.5), int(s.colours[k][2] * 255 + 0.5));
            std::cout << "  " << std::left << std::setw(16) << s.materials[k] << hex << "\n";
        }
        for (const auto& n : s.notes) std::cout << "note: " << n << "\n";
        for (const auto& w : d.warnings) std::cerr << "ararat: warning: " << w << "\n";
    }
    return 0;
#else
    (void)o;
    (void)g;
    throw Error("preview needs the VTK adapter; this ararat was built without the heavy adapters");
#endif
}

}  // namespace

Action add_preview(CLI::App& app, const GlobalOptions& g) {
    auto o = std::make_shared<PreviewCliOptions>();
    app.footer(
        "Renders the scene offscreen with VTK to a PNG, each material in its own colour (ground in\n"
        "earth tones), with a legend (docs/tools.md). Parallel projection framed on the scene unless\n"
        "--perspective. Needs an X display (Debian's VTK has no OSMesa/EGL): without DISPLAY it runs\n"
        "itself under `xvfb-run -a`. The colour of each material is printed.");
    app.add_option("SCENE", o->scene, "object file (extended Wavefront or plain OBJ)")->required();
    app.add_option("OUT", o->out, "output PNG file")->required();
    app.add_option("--size", o->size, "image width and height in pixels (default 1024 768)")
        ->expected(2)
        ->check(CLI::Range(16, 16384));
    std::vector<std::string> names;
    for (const auto& [k, v] : kViews) names.push_back(k);
    app.add_option("--view", o->view,
                   "oblique (zenith 55, azimuth 200: from south-south-west; default), top (north up), "
                   "south, north, east, west (from the horizon)")
        ->check(CLI::IsMember(names));
    app.add_option("--zenith", o->zenith, "camera zenith angle in degrees (overrides the view's)")->check(CLI::Range(0.0, 180.0));
    app.add_option("--azimuth", o->azimuth, "camera azimuth in degrees, clockwise from north (+y), as in jobs");
    app.add_flag("--perspective", o->perspective, "perspective projection (default: parallel)");
    app.add_flag("--no-legend", o->no_legend, "no material legend");
    app.add_option("--segments", o->segments, "points around discs, cylinders and spheres (default 16)")
        ->check(CLI::Range(3, 1024));
    app.add_option("--materials", o->materials, "material library to load first (repeatable)")->allow_extra_args(false);
    app.add_flag("--allow-undefined-materials", o->allow_undefined,
                 "accept usemtl names that no library defines (no material range check)");
    return [o, &g] { return run_preview(*o, g); };
}

}  // namespace ararat::cli
