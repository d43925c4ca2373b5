// Bindings of scenes made in memory: NativeScene holds an ararat::SceneDescription (what the
// scene reader produces from files) filled from numpy arrays, or read from files, and the
// io::PreparedScene built from it, kept until the description changes so that re-renders of one
// scene (other suns, views, bands) do not build it again. ararat.Scene (scenes.py) wraps it.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "ararat/core/error.hpp"
#include "ararat/io/results.hpp"
#include "ararat/io/scene_reader.hpp"
#include "ararat/io/scene_writer.hpp"
#include "ararat/tools/canopy_structure.hpp"
#if ARARAT_HAVE_GDAL
#include "ararat/io/dem_source.hpp"
#include "ararat/io/geotiff.hpp"
#endif
#if ARARAT_HAVE_VTK
#include "ararat/tools/scene_vtk.hpp"
#endif
#include "bind.hpp"
#include "scene_handle.hpp"

namespace py = pybind11;

namespace ararat::python {

NativeScene::NativeScene(std::string scene_name) : name(std::move(scene_name)) {
    MaterialDesc white;  // the reader's built-ins, at the same indices
    white.name = "WHITE";
    white.reflectance = Tabulated{{0.0}, {1.0}};
    MaterialDesc transparent;
    transparent.name = "TRANSPARENT";
    transparent.kind = MaterialDesc::Kind::transparent;
    d.materials.push_back(std::move(white));
    d.materials.push_back(std::move(transparent));
}

std::shared_ptr<const io::PreparedScene> NativeScene::prepared(int threads) {
    if (!built) {
        py::gil_scoped_release release;
        built = io::PreparedScene::build(d, name, threads);
    }
    return built;
}

std::function<DemRaster(const DemDesc&)> NativeScene::dem_loader() {
#if ARARAT_HAVE_GDAL
    return with_memory_rasters([](const DemDesc& dem) { return io::read_dem_raster(dem.filename); });
#else
    return with_memory_rasters({});
#endif
}

namespace {

using Array = py::array_t<double, py::array::c_style | py::array::forcecast>;
using IndexArray = py::array_t<std::int64_t, py::array::c_style | py::array::forcecast>;

[[noreturn]] void fail(const NativeScene& s, const std::string& message) { throw GeometryError(s.name, 0, message); }

/// rows x k view of an array of shape (rows, k) or (k,) (one row); checks finiteness.
struct Rows {
    const double* p = nullptr;
    py::ssize_t n = 0, k = 0;
    Vec3d row3(py::ssize_t i) const { return {p[i * k], p[i * k + 1], p[i * k + 2]}; }
};
Rows rows(const NativeScene& s, const Array& a, py::ssize_t k, const char* what) {
    Rows r;
    r.k = k;
    if (a.ndim() == 1 && a.shape(0) == k) r.n = 1;
    else if (a.ndim() == 2 && a.shape(1) == k) r.n = a.shape(0);
    else fail(s, std::string(what) + " must be an array of shape (N, " + std::to_string(k) + ")");
    r.p = a.data();
    for (py::ssize_t i = 0; i < r.n * k; ++i)
        if (!std::isfinite(r.p[i])) fail(s, std::string(what) + " must be finite (row " + std::to_string(i / k) + ")");
    return r;
}

/// Per-row scalar: shape () or (n,), each > 0.
std::vector<double> positive(const NativeScene& s, const Array& a, py::ssize_t n, const char* what) {
    std::vector<double> v(static_cast<std::size_t>(n));
    if (a.ndim() == 0 || (a.ndim() == 1 && a.shape(0) == 1)) std::fill(v.begin(), v.end(), a.data()[0]);
    else if (a.ndim() == 1 && a.shape(0) == n) std::copy(a.data(), a.data() + n, v.begin());
    else fail(s, std::string(what) + " must be a number or an array of " + std::to_string(n) + " numbers");
    for (std::size_t i = 0; i < v.size(); ++i)
        if (!(v[i] > 0) || !std::isfinite(v[i]))
            fail(s, std::string(what) + " must be finite and > 0 (item " + std::to_string(i) + ": " + std::to_string(v[i]) + ")");
    return v;
}

std::uint32_t material_index(const NativeScene& s, const std::string& name) {
    for (std::uint32_t i = 0; i < s.d.materials.size(); ++i)
        if (s.d.materials[i].name == name && s.d.materials[i].defined) return i;
    std::string known;
    for (const auto& m : s.d.materials) known += (known.empty() ? "" : ", ") + m.name;
    fail(s, "unknown material '" + name + "' (defined: " + known + "; add it with Scene.material or Scene.read_materials)");
}

PrimTag tag(const NativeScene& s, const std::string& material, std::uint32_t group) {
    if (group >= s.d.groups.size())
        fail(s, "group " + std::to_string(group) + " does not exist (the scene has " + std::to_string(s.d.groups.size()) +
                    " groups; make one with Scene.group or Scene.define)");
    return {material_index(s, material), group};
}

std::uint32_t add_vertex(NativeScene& s, Vec3d v) {
    s.d.vertices.push_back(v);
    return std::uint32_t(s.d.vertices.size() - 1);
}

Tabulated table(const NativeScene& s, const Array& wavelengths, const Array& values, const std::string& what) {
    Tabulated t;
    if (values.ndim() == 0 || (values.ndim() == 1 && values.shape(0) == 1)) {
        t = {{0.0}, {values.data()[0]}};
    } else {
        if (values.ndim() != 1 || wavelengths.ndim() != 1 || wavelengths.shape(0) != values.shape(0))
            fail(s, what + ": a spectrum needs wavelengths_nm of the same length as its values");
        t.x.assign(wavelengths.data(), wavelengths.data() + wavelengths.shape(0));
        t.y.assign(values.data(), values.data() + values.shape(0));
        for (std::size_t i = 1; i < t.x.size(); ++i)
            if (!(t.x[i] > t.x[i - 1])) fail(s, what + ": wavelengths_nm must be strictly increasing");
    }
    for (double y : t.y)
        if (!(y >= 0 && y <= 1)) fail(s, what + " must be in [0, 1] (got " + std::to_string(y) + ")");
    return t;
}

Transform transform_from(const NativeScene& s, const double* m, const char* what) {
    for (int i = 0; i < 16; ++i)
        if (!std::isfinite(m[i])) fail(s, std::string(what) + ": a transform must be finite");
    if (m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
        fail(s, std::string(what) + ": a transform's last row must be (0, 0, 0, 1) (an affine 4 x 4 matrix)");
    const Transform t = Transform::from_matrix({m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]}, {m[3], m[7], m[11]});
    if (!(std::abs(t.determinant()) > 0)) fail(s, std::string(what) + ": a transform must not be singular");
    return t;
}

py::dict canopy_dict(const tools::CanopyStructure& c) {
    py::dict out;
    out["lai"] = c.lai;
    out["leaf_area"] = c.leaf_area;
    out["ground_area"] = c.ground_area;
    out["ground_rect"] = c.ground_rect;
    py::list mats;
    for (const auto& m : c.materials) {
        py::dict e;
        e["name"] = m.name;
        e["ground"] = m.ground;
        e["leaf"] = m.leaf;
        e["flat_primitives"] = m.flat_primitives;
        e["solid_primitives"] = m.solid_primitives;
        e["leaf_area"] = m.leaf_area;
        e["lai"] = m.lai;
        mats.append(e);
    }
    out["materials"] = mats;
    out["instances"] = c.instances;
    out["leaves"] = c.leaves;
    out["z_lo"] = c.z_lo;
    out["z_hi"] = c.z_hi;
    out["dz"] = c.dz;
    out["lad"] = py::array_t<double>(py::ssize_t(c.lad.size()), c.lad.data());
    out["profile_lai"] = c.profile_lai;
    out["angle_fraction"] = py::array_t<double>(py::ssize_t(c.angle_fraction.size()), c.angle_fraction.data());
    out["angle_area"] = py::array_t<double>(py::ssize_t(c.angle_area.size()), c.angle_area.data());
    out["mean_leaf_angle_deg"] = c.mean_leaf_angle_deg;
    out["notes"] = c.notes;
    return out;
}

}  // namespace

void bind_scene(py::module_& m) {
    using S = NativeScene;
    py::class_<S, std::shared_ptr<S>> c(m, "NativeScene",
                                        "A scene description (ararat::SceneDescription) made in memory or read from\n"
                                        "files, and its built form (kept until it changes). ararat.Scene wraps it.");
    c.def(py::init<std::string>(), py::arg("name") = std::string("<scene>"))
        .def_readwrite("name", &S::name)
        .def_static(
            "read",
            [](const std::string& path, const std::vector<std::string>& materials) {
                io::ReadOptions ro;
                ro.material_libraries = materials;
                auto s = std::make_shared<S>(path);
                s->d = io::read_scene(path, ro);
                return s;
            },
            py::arg("path"), py::arg("materials") = std::vector<std::string>{},
            "reads an object file and its material libraries (io::read_scene)")
        .def(
            "read_materials",
            [](S& s, const std::string& path) {
                io::read_material_library(path, s.d);
                s.changed();
            },
            py::arg("path"), "loads a material library file (every matlib keyword)")
        .def(
            "parse_materials",
            [](S& s, const std::string& text, const std::string& display) {
                io::parse_material_library_text(text, display, s.d);
                s.changed();
            },
            py::arg("text"), py::arg("display_name") = std::string("<materials>"),
            "loads material-library text (file names inside resolve from the current folder)")
        .def(
            "srm",
            [](S& s, const std::string& name, const Array& wl, const Array& rho, const Array& tau, bool ground,
               double p_transmit) {
                for (const auto& x : s.d.materials)
                    if (x.name == name && x.defined) fail(s, "material '" + name + "' is already defined");
                MaterialDesc md;
                md.name = name;
                md.kind = MaterialDesc::Kind::srm;
                md.reflectance = table(s, wl, rho, "material '" + name + "' reflectance");
                md.transmittance = table(s, wl, tau, "material '" + name + "' transmittance");
                for (const Tabulated* t : {&md.reflectance, &md.transmittance})
                    for (double x : t->x)
                        if (md.reflectance(x) + md.transmittance(x) > 1 + 1e-12)
                            fail(s, "material '" + name + "': reflectance + transmittance exceeds 1 at " +
                                        std::to_string(x) + " nm");
                md.p_transmit = p_transmit;
                md.ground = ground;
                s.d.materials.push_back(std::move(md));
                s.changed();
                return std::uint32_t(s.d.materials.size() - 1);
            },
            py::arg("name"), py::arg("wavelengths_nm"), py::arg("reflectance"), py::arg("transmittance"),
            py::arg("ground") = false, py::arg("p_transmit") = -1.0)
        .def(
            "group",
            [](S& s, const std::string& name, std::uint32_t parent, bool definition, const std::optional<Array>& matrix) {
                if (parent >= s.d.groups.size()) fail(s, "parent group " + std::to_string(parent) + " does not exist");
                GroupDesc g;
                g.name = name;
                g.is_definition = definition;
                g.parent = parent;
                if (definition && name.empty()) fail(s, "a definition (a prototype for clones) needs a name");
                if (definition)
                    for (const auto& x : s.d.groups)
                        if (x.is_definition && x.name == name) fail(s, "a definition named '" + name + "' exists already");
                if (matrix) {
                    if (matrix->size() != 16) fail(s, "group transform: a 4 x 4 matrix");
                    g.transform = transform_from(s, matrix->data(), "group transform");
                }
                s.d.groups.push_back(std::move(g));
                const auto i = std::uint32_t(s.d.groups.size() - 1);
                s.d.groups[parent].children.push_back(i);
                s.changed();
                return i;
            },
            py::arg("name"), py::arg("parent"), py::arg("definition"), py::arg("matrix") = std::nullopt)
        .def(
            "triangles",
            [](S& s, const Array& vertices, const IndexArray& faces, const std::string& material, std::uint32_t group,
               const std::optional<Array>& normals, const std::optional<Array>& uv) {
                const PrimTag t = tag(s, material, group);
                const Rows v = rows(s, vertices, 3, "triangle vertices");
                if (faces.ndim() != 2 || faces.shape(1) != 3) fail(s, "faces must be an integer array of shape (M, 3)");
                if (normals) {
                    const Rows n = rows(s, *normals, 3, "vertex normals");
                    if (n.n != v.n) fail(s, "normals: one per vertex");
                }
                if (uv) {
                    const Rows q = rows(s, *uv, 2, "vertex (u, v)");
                    if (q.n != v.n) fail(s, "uv: one (u, v) per vertex");
                }
                const std::int64_t* f = faces.data();
                for (py::ssize_t i = 0; i < faces.shape(0) * 3; ++i)
                    if (f[i] < 0 || f[i] >= v.n)
                        fail(s, "faces: index " + std::to_string(f[i]) + " out of range (" + std::to_string(v.n) + " vertices)");
                const std::size_t base = s.d.vertices.size();
                for (py::ssize_t i = 0; i < v.n; ++i) s.d.vertices.push_back(v.row3(i));
                // per-vertex tables, as the reader keeps them: empty, or one entry per vertex with NaN
                // where none was given
                const double nan = std::nan("");
                if (normals || !s.d.vertex_normals.empty()) s.d.vertex_normals.resize(s.d.vertices.size(), Vec3d{nan, nan, nan});
                if (uv || !s.d.vertex_uv.empty()) s.d.vertex_uv.resize(s.d.vertices.size(), Vec2d{nan, nan});
                {
                    if (normals)
                        for (py::ssize_t i = 0; i < v.n; ++i)
                            s.d.vertex_normals[base + std::size_t(i)] = normalize(Vec3d{
                                normals->data()[3 * i], normals->data()[3 * i + 1], normals->data()[3 * i + 2]});
                    if (uv)
                        for (py::ssize_t i = 0; i < v.n; ++i)
                            s.d.vertex_uv[base + std::size_t(i)] = {uv->data()[2 * i], uv->data()[2 * i + 1]};
                }
                for (py::ssize_t i = 0; i < faces.shape(0); ++i)
                    s.d.triangles.push_back({{std::uint32_t(base + std::size_t(f[3 * i])), std::uint32_t(base + std::size_t(f[3 * i + 1])),
                                              std::uint32_t(base + std::size_t(f[3 * i + 2]))},
                                             t});
                s.changed();
            },
            py::arg("vertices"), py::arg("faces"), py::arg("material"), py::arg("group") = 0,
            py::arg("normals") = std::nullopt, py::arg("uv") = std::nullopt)
        .def(
            "discs",
            [](S& s, const Array& centres, const Array& normals, const Array& radii, const std::string& material,
               std::uint32_t group) {
                const PrimTag t = tag(s, material, group);
                const Rows c = rows(s, centres, 3, "disc centres"), n = rows(s, normals, 3, "disc normals");
                if (n.n != c.n) fail(s, "discs: one normal per centre");
                const auto r = positive(s, radii, c.n, "disc radii");
                for (py::ssize_t i = 0; i < c.n; ++i) {
                    const Vec3d nn = n.row3(i);
                    if (!(dot(nn, nn) > 0)) fail(s, "disc " + std::to_string(i) + ": zero normal");
                    const auto a = add_vertex(s, c.row3(i)), b = add_vertex(s, nn);
                    s.d.discs.push_back({a, b, r[std::size_t(i)], t});
                }
                s.changed();
            },
            py::arg("centres"), py::arg("normals"), py::arg("radii"), py::arg("material"), py::arg("group") = 0)
        .def(
            "spheres",
            [](S& s, const Array& centres, const Array& radii, const std::string& material, std::uint32_t group) {
                const PrimTag t = tag(s, material, group);
                const Rows c = rows(s, centres, 3, "sphere centres");
                const auto r = positive(s, radii, c.n, "sphere radii");
                for (py::ssize_t i = 0; i < c.n; ++i) s.d.spheres.push_back({add_vertex(s, c.row3(i)), r[std::size_t(i)], t});
                s.changed();
            },
            py::arg("centres"), py::arg("radii"), py::arg("material"), py::arg("group") = 0)
        .def(
            "cylinders",
            [](S& s, const Array& bases, const Array& tops, const Array& radii, bool capped, const std::string& material,
               std::uint32_t group) {
                const PrimTag t = tag(s, material, group);
                const Rows b = rows(s, bases, 3, "cylinder bases"), e = rows(s, tops, 3, "cylinder tops");
                if (b.n != e.n) fail(s, "cylinders: one top per base");
                const auto r = positive(s, radii, b.n, "cylinder radii");
                for (py::ssize_t i = 0; i < b.n; ++i) {
                    const Vec3d a = b.row3(i), z = e.row3(i);
                    if (a == z) fail(s, "cylinder " + std::to_string(i) + ": base and top coincide");
                    const auto ia = add_vertex(s, a), iz = add_vertex(s, z);
                    s.d.cylinders.push_back({ia, iz, r[std::size_t(i)], capped, t});
                }
                s.changed();
            },
            py::arg("bases"), py::arg("tops"), py::arg("radii"), py::arg("capped"), py::arg("material"), py::arg("group") = 0)
        .def(
            "plane",
            [](S& s, const Array& point, const Array& normal, const std::string& material, std::uint32_t group) {
                const PrimTag t = tag(s, material, group);
                const Rows p = rows(s, point, 3, "plane point"), n = rows(s, normal, 3, "plane normal");
                if (p.n != 1 || n.n != 1) fail(s, "plane: one point and one normal");
                if (!(dot(n.row3(0), n.row3(0)) > 0)) fail(s, "plane: zero normal");
                const auto in = add_vertex(s, n.row3(0)), ip = add_vertex(s, p.row3(0));
                s.d.planes.push_back({in, ip, t});
                s.changed();
            },
            py::arg("point"), py::arg("normal"), py::arg("material"), py::arg("group") = 0)
        .def(
            "dem",
            [](S& s, const Array& heights, const std::vector<double>& gt, const std::string& material, std::uint32_t group,
               const std::string& crs_wkt, double fill, double vertical_scale, const std::string& label) {
                const PrimTag t = tag(s, material, group);
                if (heights.ndim() != 2 || heights.shape(0) < 2 || heights.shape(1) < 2)
                    fail(s, "dem: heights must be a 2-D array of at least 2 x 2 samples (rows, columns)");
                if (gt.size() != 6) fail(s, "dem: the geotransform is GDAL's 6 numbers (x0, dx, 0, y0, 0, dy)");
                for (double g : gt)
                    if (!std::isfinite(g)) fail(s, "dem: the geotransform must be finite");
                if (gt[2] != 0 || gt[4] != 0) fail(s, "dem: a rotated geotransform is not supported (terms 2 and 4 must be 0)");
                if (!(gt[1] > 0) || gt[5] == 0) fail(s, "dem: pixel sizes: dx > 0 and dy != 0");
                if (!(vertical_scale > 0) || !std::isfinite(vertical_scale)) fail(s, "dem: vertical_scale must be > 0");
                auto r = std::make_shared<DemRaster>();
                r->rows = int(heights.shape(0));
                r->cols = int(heights.shape(1));
                r->x0 = gt[0], r->dx = gt[1], r->y0 = gt[3], r->dy = gt[5];
                r->heights.resize(std::size_t(heights.size()));
                for (py::ssize_t i = 0; i < heights.size(); ++i) {
                    const double h = heights.data()[i];
                    if (std::isinf(h)) fail(s, "dem: heights must be finite or NaN (NaN: no data)");
                    r->heights[std::size_t(i)] = float(h);
                    if (std::isnan(h)) ++r->nodata_cells;
                }
                r->crs_wkt = crs_wkt;
                r->driver = "array";
                r->georeferenced = true;
                DemDesc dd;
                dd.filename = label;
                dd.fill = fill;
                dd.vertical_scale = vertical_scale;
                dd.raster = std::move(r);
                dd.tag = t;
                s.d.dems.push_back(std::move(dd));
                s.changed();
            },
            py::arg("heights"), py::arg("geotransform"), py::arg("material"), py::arg("group") = 0,
            py::arg("crs_wkt") = std::string(), py::arg("fill") = std::nan(""), py::arg("vertical_scale") = 1.0,
            py::arg("label") = std::string("<array>"))
        .def(
            "clones",
            [](S& s, const std::string& prototype, const Array& matrices, std::uint32_t group) {
                if (group >= s.d.groups.size()) fail(s, "group " + std::to_string(group) + " does not exist");
                std::uint32_t target = kNone;
                for (std::uint32_t i = 0; i < s.d.groups.size(); ++i)
                    if (s.d.groups[i].is_definition && s.d.groups[i].name == prototype) target = i;
                if (target == kNone) fail(s, "clones: no definition named '" + prototype + "' (make it with Scene.define)");
                for (std::uint32_t g = group; g != kNone; g = s.d.groups[g].parent)
                    if (g == target) fail(s, "clones: the definition '" + prototype + "' cannot clone itself");
                if (!((matrices.ndim() == 3 && matrices.shape(1) == 4 && matrices.shape(2) == 4) ||
                      (matrices.ndim() == 2 && matrices.shape(0) == 4 && matrices.shape(1) == 4)))
                    fail(s, "clones: transforms must be an array of shape (N, 4, 4)");
                const py::ssize_t n = matrices.ndim() == 3 ? matrices.shape(0) : 1;
                for (py::ssize_t i = 0; i < n; ++i) {
                    CloneDesc cd;
                    cd.target = target;
                    cd.group = group;
                    cd.transform = transform_from(s, matrices.data() + 16 * i, "clones");
                    s.d.clones.push_back(cd);
                }
                s.changed();
            },
            py::arg("prototype"), py::arg("matrices"), py::arg("group") = 0)
        .def("counts",
             [](const S& s) {
                 py::dict out;
                 out["vertices"] = s.d.vertices.size();
                 out["triangles"] = s.d.triangles.size();
                 out["discs"] = s.d.discs.size();
                 out["spheres"] = s.d.spheres.size();
                 out["cylinders"] = s.d.cylinders.size();
                 out["ellipsoids"] = s.d.ellipsoids.size();
                 out["spheroids"] = s.d.spheroids.size();
                 out["planes"] = s.d.planes.size();
                 out["dems"] = s.d.dems.size();
                 out["groups"] = s.d.groups.size();
                 out["clones"] = s.d.clones.size();
                 out["materials"] = s.d.materials.size();
                 return out;
             })
        .def("material_names",
             [](const S& s) {
                 std::vector<std::string> out;
                 for (const auto& x : s.d.materials)
                     if (x.defined) out.push_back(x.name);
                 return out;
             })
        .def("group_names",
             [](const S& s) {
                 std::vector<std::string> out;
                 for (const auto& g : s.d.groups) out.push_back(g.name);
                 return out;
             })
        .def(
            "write",
            [](const S& s, const std::string& path, const std::string& matlib, bool relative, int precision) {
                io::WriteSceneOptions o;
                o.matlib = matlib;
                o.paths = relative ? io::PathStyle::relative : io::PathStyle::absolute;
                o.precision = precision;
#if ARARAT_HAVE_GDAL
                o.write_dem_raster = [](const DemRaster& r, const std::string& file) {
                    io::GeoRaster g;
                    g.cols = r.cols, g.rows = r.rows;
                    g.band_names = {"height"};
                    g.data = r.heights;
                    g.geotransform = {r.x0, r.dx, 0.0, r.y0, 0.0, r.dy};
                    g.crs_wkt = r.crs_wkt;
                    g.area_or_point = r.area_or_point;
                    io::write_geotiff(file, g);
                };
#endif
                return io::write_scene(s.d, path, o).files;
            },
            py::arg("path"), py::arg("matlib") = std::string(), py::arg("relative") = true, py::arg("precision") = 17,
            "writes the scene in the extended Wavefront dialect (io::write_scene); returns the files written")
        .def_property_readonly("files", [](const S& s) { return s.d.files; })
        .def_property_readonly("warnings", [](const S& s) { return s.d.warnings; })
        .def(
            "build",
            [](S& s, int threads) {
                const auto p = s.prepared(threads);
                py::dict out;
                out["build_seconds"] = p->build_seconds();
                out["stored_primitives"] = p->stored_primitives();
                out["instanced_primitives"] = p->instanced_primitives();
                out["memory_bytes"] = p->memory_bytes();
                return out;
            },
            py::arg("threads") = 0, "builds the scene for tracing now (else the first render does); kept until it changes")
        .def_property_readonly("is_built", [](const S& s) { return bool(s.built); })
        .def(
            "canopy",
            [](S& s, const std::optional<std::array<double, 4>>& tile, const std::vector<std::string>& ground,
               const std::vector<std::string>& leaves, int bins, int layers, const std::optional<std::array<double, 2>>& z) {
                tools::CanopyOptions o;
                o.tile = tile;
                o.ground_materials = ground;
                o.leaf_materials = leaves;
                o.angle_bins = bins;
                o.layers = layers;
                o.z_range = z;
                o.load_dem = s.dem_loader();
                return canopy_dict(tools::canopy_structure(s.d, o));
            },
            py::arg("tile") = std::nullopt, py::arg("ground_materials") = std::vector<std::string>{},
            py::arg("leaf_materials") = std::vector<std::string>{}, py::arg("angle_bins") = 18, py::arg("layers") = 20,
            py::arg("z_range") = std::nullopt, "the canopy structure (tools::canopy_structure, `ararat lai`)");
#if ARARAT_HAVE_VTK
    c.def(
         "export_vtk",
         [](S& s, const std::string& path, bool keep_instances, int segments) {
             tools::VtkExportOptions o;
             o.instances = keep_instances ? tools::VtkInstances::keep : tools::VtkInstances::expand;
             o.segments = segments;
             o.load_dem = s.dem_loader();
             const auto r = tools::export_scene_vtk(s.d, path, o);
             py::dict out;
             out["points"] = r.points;
             out["cells"] = r.cells;
             out["instances"] = r.instances;
             out["files"] = r.files;
             out["notes"] = r.notes;
             return out;
         },
         py::arg("path"), py::arg("keep_instances") = false, py::arg("segments") = 24)
        .def(
            "preview",
            [](S& s, const std::string& png, int width, int height, double vz, double va, bool perspective, bool legend) {
                tools::PreviewOptions o;
                o.width = width, o.height = height, o.view_zenith_deg = vz, o.view_azimuth_deg = va;
                o.perspective = perspective, o.legend = legend;
                o.load_dem = s.dem_loader();
                tools::PreviewSummary r;
                {
                    py::gil_scoped_release release;
                    r = tools::render_scene_preview(s.d, png, o);
                }
                py::dict out;
                out["cells"] = r.cells;
                out["materials"] = r.materials;
                out["notes"] = r.notes;
                return out;
            },
            py::arg("png"), py::arg("width") = 1024, py::arg("height") = 768, py::arg("view_zenith_deg") = 55.0,
            py::arg("view_azimuth_deg") = 200.0, py::arg("perspective") = false, py::arg("legend") = true);
    m.def("preview_available", [] {
        std::string why;
        const bool ok = tools::preview_available(&why);
        return py::make_tuple(ok, why);
    });
#endif
#if ARARAT_HAVE_GDAL
    m.def("crs_wkt_from_epsg", &io::crs_wkt_from_epsg, py::arg("epsg"), "the WKT of an EPSG code (GDAL)");
#endif
    m.attr("has_vtk") = bool(ARARAT_HAVE_VTK);
    m.attr("has_gdal") = bool(ARARAT_HAVE_GDAL);
}

}  // namespace ararat::python
