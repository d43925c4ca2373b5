// `ararat preview`: an offscreen picture of the scene, materials coloured (see
// ararat/tools/scene_vtk.hpp). Debian's VTK 9.1 renders through X (GLX; neither OSMesa nor EGL
// is built in): a display is needed, e.g. Xvfb (`ararat preview` starts one through xvfb-run
// when DISPLAY is not set).
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkLegendBoxActor.h>
#include <vtkLookupTable.h>
#include <vtkPNGWriter.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkProperty2D.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkTextProperty.h>
#include <vtkUnsignedCharArray.h>
#include <vtkWindowToImageFilter.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <string>

#include "ararat/core/error.hpp"
#include "ararat/core/math.hpp"
#include "ararat/tools/scene_vtk.hpp"
#include "ararat/tools/scene_walk.hpp"
#include "vtk_util.hpp"

namespace ararat::tools {

using namespace vtk_detail;

namespace {

// Leaves and other surfaces: distinct, mostly vegetation-friendly colours (Tableau 20 order
// rearranged, greens first); ground (planes, DEMs, `ground` materials): earth tones.
constexpr double kPalette[][3] = {
    {0.17, 0.63, 0.17}, {0.58, 0.40, 0.74}, {0.84, 0.15, 0.16}, {0.12, 0.47, 0.71}, {1.00, 0.50, 0.05},
    {0.74, 0.74, 0.13}, {0.09, 0.75, 0.81}, {0.89, 0.47, 0.76}, {0.60, 0.87, 0.54}, {0.68, 0.78, 0.91},
    {1.00, 0.73, 0.47}, {0.77, 0.69, 0.84}, {0.86, 0.86, 0.55}, {0.62, 0.85, 0.90}, {1.00, 0.60, 0.59},
    {0.97, 0.71, 0.82}, {0.50, 0.50, 0.50}, {0.25, 0.25, 0.25}};
constexpr double kEarth[][3] = {{0.72, 0.60, 0.45}, {0.55, 0.42, 0.30}, {0.85, 0.78, 0.62}, {0.45, 0.38, 0.32}};
constexpr double kBackground[3] = {0.97, 0.97, 0.99};

std::string display_name() {
    const char* d = std::getenv("DISPLAY");
    return d ? d : "";
}

/// An open X connection, closed last (after every VTK object that uses it).
struct XConnection {
    void* display = nullptr;
    XConnection() = default;
    XConnection(const XConnection&) = delete;
    XConnection& operator=(const XConnection&) = delete;
    ~XConnection() { x_close_display(display); }
};

/// Opens the display into c; false (and why) if there is none or it cannot render.
bool open_display(XConnection& c, std::string* why) {
    const std::string disp = display_name();
    if (disp.empty()) {
        if (why) *why = "no X display (DISPLAY is not set; VTK 9.1 in Debian renders through X: run under xvfb-run -a)";
        return false;
    }
    c.display = x_open_display();
    const int depth = x_display_depth(c.display);
    if (depth < 0) {
        if (why) *why = "cannot open the X display '" + disp + "'";
        return false;
    }
    if (depth < 24) {
        if (why)
            *why = "the X display '" + disp + "' has a screen of depth " + std::to_string(depth) +
                   "; OpenGL needs 24 bits (xvfb-run -a -s '-screen 0 1280x1024x24')";
        return false;
    }
    return true;
}

}  // namespace

bool preview_available(std::string* why) {
    XConnection c;
    return open_display(c, why);
}

PreviewSummary render_scene_preview(const io::SceneDescription& d, const std::string& png, const PreviewOptions& o) {
    if (o.width < 16 || o.height < 16 || o.width > 16384 || o.height > 16384)
        throw Error("preview size must be in [16, 16384] pixels, not " + std::to_string(o.width) + " x " + std::to_string(o.height));
    if (!(o.view_zenith_deg >= 0 && o.view_zenith_deg <= 180) || !std::isfinite(o.view_azimuth_deg))
        throw Error("view zenith must be in [0, 180] degrees and the azimuth finite");
    // one X connection for the whole render, handed to VTK (see x_display.cpp); declared first
    // so that it is closed after every VTK object
    XConnection x;
    std::string why;
    if (!open_display(x, &why)) throw Error("preview: " + why);

    const GroupIndex ix(d);
    MeshBuilder mb(d, ix, o.segments, o.load_dem);
    Mesh m;
    for_each_rendered_group(d, ix, [&](const GroupVisit& v) {
        const std::int32_t proto = v.prototype == kNone ? -1 : std::int32_t(v.prototype);
        mb.add_group(m, v.group, v.to_world, proto, std::int64_t(v.instance));
        mb.note_planes(v.group, v.to_world, proto, std::int64_t(v.instance));
    });
    mb.add_planes(m, {});
    mb.finish_notes();
    if (m.cells() == 0) throw Error(d.files.empty() ? std::string() : d.files[0], 0, "nothing is rendered: no picture to make");

    PreviewSummary s;
    s.cells = m.cells();
    s.notes = mb.notes();
    // colours: materials in the order of first use; ground ones in earth tones
    const std::size_t M = std::max<std::size_t>(1, d.materials.size());
    std::vector<char> used(M, 0), earthy(M, 0);
    std::vector<std::size_t> order;
    for (std::size_t c = 0; c < m.cells(); ++c) {
        const auto k = std::size_t(m.material[c]);
        if (k >= M) continue;
        if (!used[k]) {
            used[k] = 1;
            order.push_back(k);
        }
        if (m.primitive[c] == kPlane || m.primitive[c] == kDem) earthy[k] = 1;
    }
    for (std::size_t k = 0; k < d.materials.size(); ++k) earthy[k] = earthy[k] || d.materials[k].ground;
    vtkNew<vtkLookupTable> lut;
    lut->SetNumberOfTableValues(vtkIdType(M));
    lut->SetTableRange(-0.5, double(M) - 0.5);
    for (std::size_t k = 0; k < M; ++k) lut->SetTableValue(vtkIdType(k), 0.5, 0.5, 0.5, 1.0);
    std::size_t np = 0, ne = 0;
    for (std::size_t k : order) {
        const double* c = earthy[k] ? kEarth[ne++ % std::size(kEarth)] : kPalette[np++ % std::size(kPalette)];
        lut->SetTableValue(vtkIdType(k), c[0], c[1], c[2], 1.0);
        s.materials.push_back(k < d.materials.size() ? d.materials[k].name : std::string("?"));
        s.colours.push_back({c[0], c[1], c[2]});
    }

    auto pd = to_polydata(m, d, d.files.empty() ? std::string() : d.files[0], o.segments);
    vtkNew<vtkPolyDataMapper> mapper;
    mapper->SetInputData(pd);
    mapper->SetScalarModeToUseCellFieldData();
    mapper->SelectColorArray("material");
    mapper->SetLookupTable(lut);
    mapper->SetScalarRange(-0.5, double(M) - 0.5);
    mapper->SetColorModeToMapScalars();
    mapper->ScalarVisibilityOn();
    vtkNew<vtkActor> actor;
    actor->SetMapper(mapper);
    actor->GetProperty()->SetAmbient(0.3);
    actor->GetProperty()->SetDiffuse(0.75);
    vtkNew<vtkRenderer> ren;
    ren->AddActor(actor);
    ren->SetBackground(kBackground[0], kBackground[1], kBackground[2]);
    ren->TwoSidedLightingOn();
    ren->UseFXAAOn();

    // camera: from the direction (zenith, azimuth clockwise from north = +y), up = +z (north for
    // a view from the zenith); parallel projection framed on the scene's box
    const double zr = radians(o.view_zenith_deg), ar = radians(o.view_azimuth_deg);
    const Vec3d dir{std::sin(zr) * std::sin(ar), std::sin(zr) * std::cos(ar), std::cos(zr)};
    const Vec3d up_hint = std::sin(zr) < 1e-6 ? Vec3d{0, 1, 0} : Vec3d{0, 0, 1};
    const Vec3d f = dir * -1.0;
    const Vec3d right = normalize(cross(f, up_hint)), up = cross(right, f);
    const Bbox3<double> box = m.box;
    const Vec3d c = box.center();
    const double diag = std::max(1e-9, length(box.diagonal()));
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (int k = 0; k < 8; ++k) {
        const Vec3d p{(k & 1) ? box.hi.x : box.lo.x, (k & 2) ? box.hi.y : box.lo.y, (k & 4) ? box.hi.z : box.lo.z};
        const double px = dot(p - c, right), py = dot(p - c, up);
        x0 = std::min(x0, px), x1 = std::max(x1, px), y0 = std::min(y0, py), y1 = std::max(y1, py);
    }
    const Vec3d focal = c + right * (0.5 * (x0 + x1)) + up * (0.5 * (y0 + y1));
    // the legend has a strip of its own on the right, so that it never hides the scene
    const bool with_legend = o.legend && !s.materials.empty();
    std::size_t longest = 4;
    for (const auto& n : s.materials) longest = std::max(longest, n.size());
    const double strip = with_legend ? std::min(0.35, double(longest + 4) * 11.0 / o.width) : 0.0;
    ren->SetViewport(0, 0, 1 - strip, 1);
    const double aspect = double(o.width) * (1 - strip) / double(o.height);
    vtkCamera* cam = ren->GetActiveCamera();
    cam->SetFocalPoint(focal.x, focal.y, focal.z);
    const Vec3d pos = focal + dir * (2.0 * diag);
    cam->SetPosition(pos.x, pos.y, pos.z);
    cam->SetViewUp(up.x, up.y, up.z);
    if (o.perspective) {
        cam->SetViewAngle(30);
        ren->ResetCamera();
    } else {
        cam->ParallelProjectionOn();
        cam->SetParallelScale(std::max(1e-9, 1.04 * std::max(0.5 * (y1 - y0), 0.5 * (x1 - x0) / aspect)));
    }
    ren->ResetCameraClippingRange();

    vtkNew<vtkLegendBoxActor> legend;
    vtkNew<vtkRenderer> legend_ren;
    if (with_legend) {
        vtkNew<vtkPolyData> square;
        {
            vtkNew<vtkPoints> p;
            p->InsertNextPoint(0, 0, 0);
            p->InsertNextPoint(1, 0, 0);
            p->InsertNextPoint(1, 1, 0);
            p->InsertNextPoint(0, 1, 0);
            vtkNew<vtkCellArray> q;
            const vtkIdType ids[4] = {0, 1, 2, 3};
            q->InsertNextCell(4, ids);
            square->SetPoints(p);
            square->SetPolys(q);
        }
        const int n = int(std::min<std::size_t>(s.materials.size(), 24));
        legend->SetNumberOfEntries(n);
        for (int k = 0; k < n; ++k) {
            double col[3] = {s.colours[std::size_t(k)][0], s.colours[std::size_t(k)][1], s.colours[std::size_t(k)][2]};
            legend->SetEntry(k, square, s.materials[std::size_t(k)].c_str(), col);
        }
        legend->GetEntryTextProperty()->SetColor(0.1, 0.1, 0.1);
        legend->UseBackgroundOff();
        legend->BorderOff();
        const double h = std::min(0.95, 26.0 * n / o.height);  // about 26 pixels per entry
        legend->GetPositionCoordinate()->SetCoordinateSystemToNormalizedViewport();
        legend->GetPositionCoordinate()->SetValue(0.02, 0.98 - h);
        legend->GetPosition2Coordinate()->SetCoordinateSystemToNormalizedViewport();
        legend->GetPosition2Coordinate()->SetValue(0.96, h);
        legend_ren->SetViewport(1 - strip, 0, 1, 1);
        legend_ren->SetBackground(kBackground[0], kBackground[1], kBackground[2]);
        legend_ren->AddViewProp(legend);
        if (s.materials.size() > std::size_t(n))
            s.notes.push_back("the legend shows the first " + std::to_string(n) + " materials");
    }

    vtkSmartPointer<vtkRenderWindow> rw = vtkSmartPointer<vtkRenderWindow>::New();
    if (!rw) throw Error("preview: VTK has no render window (the OpenGL module is not initialised)");
    vtkNew<ErrorCatcher> err;
    err->watch(rw);
    rw->SetDisplayId(x.display);
    rw->SetOffScreenRendering(1);
    rw->SetSize(o.width, o.height);
    rw->AddRenderer(ren);
    if (with_legend) rw->AddRenderer(legend_ren);
    rw->SetMultiSamples(0);
    if (!rw->SupportsOpenGL()) throw Error("preview: no OpenGL 3.2 context on the X display '" + display_name() + "'");
    rw->Render();
    if (err->failed) throw Error("preview: rendering failed: " + err->text());
    vtkNew<vtkWindowToImageFilter> grab;
    grab->SetInput(rw);
    grab->SetInputBufferTypeToRGB();
    grab->ReadFrontBufferOff();
    grab->Update();
    vtkNew<vtkPNGWriter> w;
    err->watch(w);
    w->SetInputConnection(grab->GetOutputPort());
    w->WriteToMemoryOn();
    w->Write();
    vtkUnsignedCharArray* bytes = w->GetResult();
    if (err->failed || !bytes || bytes->GetNumberOfTuples() == 0) throw IoError(png, 0, "cannot encode the PNG: " + err->text());
    write_file_atomic(png, bytes->GetPointer(0), std::size_t(bytes->GetNumberOfTuples() * bytes->GetNumberOfComponents()));
    return s;
}

}  // namespace ararat::tools
