// Bindings of the job model (ararat/io/job.hpp) and the renderer (ararat/io/results.hpp).
// Rendering releases the GIL; results come back as numpy arrays with the JSON's fields.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "bind.hpp"

namespace py = pybind11;

namespace ararat::python {
namespace {

py::array_t<double> matrix(const std::vector<std::vector<double>>& rows, std::size_t cols) {
    py::array_t<double> a({rows.size(), cols});
    auto w = a.mutable_unchecked<2>();
    for (std::size_t i = 0; i < rows.size(); ++i)
        for (std::size_t j = 0; j < cols; ++j) w(py::ssize_t(i), py::ssize_t(j)) = rows[i][j];
    return a;
}

py::dict to_dict(const io::RunResult& r) {
    const std::size_t nb = r.bands_nm.size();
    py::dict d;
    d["ararat_version"] = r.version;
    d["sensor"] = r.sensor;
    d["bands_nm"] = py::array_t<double>(py::ssize_t(nb), r.bands_nm.data());
    d["band_names"] = r.band_names;
    std::vector<std::vector<double>> val, se, unc, unc_se, col, col_se, mul, mul_se;
    std::vector<double> zen, az;
    py::list views;
    for (const auto& v : r.views) {
        zen.push_back(v.zenith_deg);
        az.push_back(v.azimuth_deg);
        val.push_back(v.brf.value), se.push_back(v.brf.stderr);
        unc.push_back(v.single_uncollided.value), unc_se.push_back(v.single_uncollided.stderr);
        col.push_back(v.single_collided.value), col_se.push_back(v.single_collided.stderr);
        mul.push_back(v.multiple.value), mul_se.push_back(v.multiple.stderr);
        std::vector<std::vector<double>> bo, bs;
        for (const auto& e : v.by_order) bo.push_back(e.value), bs.push_back(e.stderr);
        py::dict vd;
        vd["zenith_deg"] = v.zenith_deg;
        vd["azimuth_deg"] = v.azimuth_deg;
        vd["rays"] = v.rays;
        vd["by_order"] = matrix(bo, nb);
        vd["by_order_stderr"] = matrix(bs, nb);
        if (!v.image.empty()) vd["image"] = v.image;
        views.append(vd);
    }
    const char* key = r.sensor == "perspective" ? "radiance" : "brf";
    d["view_zenith_deg"] = py::array_t<double>(py::ssize_t(zen.size()), zen.data());
    d["view_azimuth_deg"] = py::array_t<double>(py::ssize_t(az.size()), az.data());
    d[key] = matrix(val, nb);
    d["stderr"] = matrix(se, nb);
    d["single_uncollided"] = matrix(unc, nb);
    d["single_uncollided_stderr"] = matrix(unc_se, nb);
    d["single_collided"] = matrix(col, nb);
    d["single_collided_stderr"] = matrix(col_se, nb);
    d["multiple"] = matrix(mul, nb);
    d["multiple_stderr"] = matrix(mul_se, nb);
    d["views"] = views;
    if (r.albedo) {
        d["albedo"] = py::array_t<double>(py::ssize_t(nb), r.albedo->value.data());
        d["albedo_stderr"] = py::array_t<double>(py::ssize_t(nb), r.albedo->stderr.data());
    }
    if (r.image_width > 0) {
        const std::vector<py::ssize_t> shape{r.image_height, r.image_width, py::ssize_t(nb)};
        if (!r.image_radiance.empty()) {
            d["image"] = py::array_t<float>(shape, r.image_radiance.data());
            d["image_stderr"] = py::array_t<float>(shape, r.image_stderr.data());
        }
        if (!r.view_images.empty()) {  // brf sensor: one BRF map per view
            py::list maps, maps_se;
            for (const auto& im : r.view_images) {
                maps.append(py::array_t<float>(shape, im.radiance.data()));
                maps_se.append(py::array_t<float>(shape, im.stderr.data()));
            }
            d["view_images"] = maps;
            d["view_images_stderr"] = maps_se;
        }
    }
    py::dict st;
    st["rays_traced"] = r.stats.rays_traced;
    st["shadow_rays"] = r.stats.shadow_rays;
    st["camera_paths"] = r.stats.camera_paths;
    st["seconds"] = r.stats.seconds;
    st["build_seconds"] = r.stats.build_seconds;
    st["trace_seconds"] = r.stats.trace_seconds;
    st["trace_cpu_seconds"] = r.stats.trace_cpu_seconds;
    st["threads"] = r.stats.threads;
    st["scene_primitives"] = r.stats.scene_primitives;
    st["stored_primitives"] = r.stats.stored_primitives;
    st["memory_bytes"] = r.stats.memory_bytes;
    d["stats"] = st;
    d["warnings"] = r.warnings;
    d["json"] = io::results_to_json(r);
    return d;
}

}  // namespace

void bind_render(py::module_& m) {
    using J = io::JobSpec;
    py::class_<io::SpectrumSpec>(m, "SpectrumSpec", "A constant (value) or a spectrum file (file).")
        .def(py::init<>())
        .def_readwrite("value", &io::SpectrumSpec::value)
        .def_readwrite("file", &io::SpectrumSpec::file);
    py::class_<J> job(m, "Job",
                      "A job (docs/job.md): load one with load_job(path), or build one field by field:\n"
                      "  job = ararat.Job(); job.scene.objects = 'canopy.obj'; job.spectral.bands_nm = [650]");
    py::class_<J::Scene>(job, "Scene")
        .def_readwrite("objects", &J::Scene::objects)
        .def_readwrite("materials", &J::Scene::materials)
        .def_readwrite("periodic", &J::Scene::periodic)
        .def_readwrite("tile", &J::Scene::tile);
    py::class_<J::Spectral>(job, "Spectral")
        .def_readwrite("bands_nm", &J::Spectral::bands_nm)
        .def_readwrite("rsr", &J::Spectral::rsr);
    py::class_<J::Sun>(job, "Sun")
        .def_readwrite("zenith_deg", &J::Sun::zenith_deg)
        .def_readwrite("azimuth_deg", &J::Sun::azimuth_deg)
        .def_readwrite("irradiance", &J::Sun::irradiance)
        .def_readwrite("half_angle_deg", &J::Sun::half_angle_deg);
    py::class_<J::Sky>(job, "Sky").def_readwrite("radiance", &J::Sky::radiance);
    py::class_<J::Sensor>(job, "Sensor")
        .def_readwrite("type", &J::Sensor::type)
        .def_readwrite("view_zenith_deg", &J::Sensor::view_zenith_deg)
        .def_readwrite("view_azimuth_deg", &J::Sensor::view_azimuth_deg)
        .def_readwrite("target", &J::Sensor::target)
        .def_readwrite("reference_z", &J::Sensor::reference_z)
        .def_readwrite("position", &J::Sensor::position)
        .def_readwrite("look_at", &J::Sensor::look_at)
        .def_readwrite("fov_deg", &J::Sensor::fov_deg)
        .def_readwrite("pixels", &J::Sensor::pixels)
        .def_readwrite("samples_per_pixel", &J::Sensor::samples_per_pixel);
    py::class_<J::Sampling>(job, "Sampling")
        .def_readwrite("rays_per_view", &J::Sampling::rays_per_view)
        .def_readwrite("max_order", &J::Sampling::max_order)
        .def_readwrite("branching", &J::Sampling::branching)
        .def_readwrite("seed", &J::Sampling::seed)
        .def_readwrite("target_rel_error", &J::Sampling::target_rel_error)
        .def_readwrite("max_rays_per_view", &J::Sampling::max_rays_per_view)
        .def_readwrite("orders_tallied", &J::Sampling::orders_tallied);
    py::class_<J::Output>(job, "Output")
        .def_readwrite("json", &J::Output::json)
        .def_readwrite("image", &J::Output::image);
    job.def(py::init<>())
        .def_readwrite("source", &J::source)
        .def_readwrite("scene", &J::scene)
        .def_readwrite("spectral", &J::spectral)
        .def_readwrite("sun", &J::sun)
        .def_readwrite("sky", &J::sky)
        .def_readwrite("sensor", &J::sensor)
        .def_readwrite("sampling", &J::sampling)
        .def_readwrite("output", &J::output)
        .def("to_json", &io::job_to_json, "The resolved job as JSON text (as echoed in results).");

    m.def("load_job", &io::load_job, py::arg("path"), py::arg("set") = std::vector<std::string>{},
          "Loads and validates a job file; `set` holds 'key=value' overrides (like `ararat render --set`).\n"
          "Raises ararat.Error with 'file:line: message' for bad input.");
    m.def("parse_job", &io::parse_job, py::arg("toml_text"), py::arg("path"),
          py::arg("set") = std::vector<std::string>{},
          "Like load_job, from TOML text; `path` names it in messages and anchors relative paths.");
    m.def(
        "render",
        [](const J& j, int threads) {
            io::RunOptions o;
            o.threads = threads;
            io::RunResult r;
            {
                py::gil_scoped_release release;
                r = io::run_job(j, o);
            }
            return to_dict(r);
        },
        py::arg("job"), py::arg("threads") = 0,
        "Runs a job (and writes its outputs, if it names any). Returns a dict with the fields of the\n"
        "results JSON as numpy arrays: bands_nm, view_zenith_deg, view_azimuth_deg, brf (views x bands;\n"
        "'radiance' for a perspective sensor), stderr, single_uncollided, single_collided, multiple\n"
        "(each with *_stderr), views (per-view by_order), albedo (+ albedo_stderr) for an albedo\n"
        "sensor, image (+ image_stderr, height x width x bands) for a perspective sensor, view_images\n"
        "(+ view_images_stderr: one BRF map per view) for a brf sensor with output.image, stats, json.\n"
        "The GIL is released while tracing.");
}

}  // namespace ararat::python
