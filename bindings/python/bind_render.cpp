// Bindings of the renderer (ararat/io/results.hpp): render() runs io::run_job on a thread of its
// own while the calling thread waits with the GIL released, waking every `poll` seconds to run
// Python's signal handlers (Ctrl-C) and the progress callback; the result's arrays are numpy
// views of the C++ result's memory (no copies).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <array>
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <thread>

#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "bind.hpp"
#include "scene_handle.hpp"

namespace py = pybind11;

namespace ararat::python {
namespace {

/// The C++ result with its per-view estimates gathered into contiguous views x bands blocks,
/// once, so that every array handed to Python is a view of memory this object owns.
struct NativeResult {
    enum Part { kValue, kStderr, kUns, kUnsSe, kUnc, kUncSe, kCol, kColSe, kMul, kMulSe, kParts };
    io::RunResult r;
    py::ssize_t nv = 0, nb = 0, orders = 0;
    std::vector<double> zenith, azimuth;
    std::vector<std::uint64_t> rays;
    std::array<std::vector<double>, kParts> parts;
    std::vector<double> by_order, by_order_se;  // views x orders x bands

    explicit NativeResult(io::RunResult&& res) : r(std::move(res)) {
        nv = py::ssize_t(r.views.size());
        nb = py::ssize_t(r.bands_nm.size());
        for (const auto& v : r.views) orders = std::max(orders, py::ssize_t(v.by_order.size()));
        for (auto& p : parts) p.assign(std::size_t(nv * nb), 0.0);
        by_order.assign(std::size_t(nv * orders * nb), 0.0);
        by_order_se.assign(by_order.size(), 0.0);
        auto put = [&](Part p, std::size_t v, const std::vector<double>& x) {
            for (std::size_t b = 0; b < x.size() && b < std::size_t(nb); ++b) parts[p][v * std::size_t(nb) + b] = x[b];
        };
        for (std::size_t v = 0; v < r.views.size(); ++v) {
            const io::ViewResult& w = r.views[v];
            zenith.push_back(w.zenith_deg);
            azimuth.push_back(w.azimuth_deg);
            rays.push_back(w.rays);
            put(kValue, v, w.brf.value), put(kStderr, v, w.brf.stderr);
            put(kUns, v, w.unscattered.value), put(kUnsSe, v, w.unscattered.stderr);
            put(kUnc, v, w.single_uncollided.value), put(kUncSe, v, w.single_uncollided.stderr);
            put(kCol, v, w.single_collided.value), put(kColSe, v, w.single_collided.stderr);
            put(kMul, v, w.multiple.value), put(kMulSe, v, w.multiple.stderr);
            for (std::size_t k = 0; k < w.by_order.size(); ++k)
                for (std::size_t b = 0; b < w.by_order[k].value.size() && b < std::size_t(nb); ++b) {
                    const std::size_t i = (v * std::size_t(orders) + k) * std::size_t(nb) + b;
                    by_order[i] = w.by_order[k].value[b];
                    by_order_se[i] = w.by_order[k].stderr[b];
                }
        }
    }
};

/// A read-only C-contiguous numpy view of `data` whose base is `owner` (which keeps it alive).
template <class T>
py::array view(const py::handle& owner, const std::vector<T>& data, std::vector<py::ssize_t> shape) {
    std::vector<py::ssize_t> strides(shape.size());
    py::ssize_t s = py::ssize_t(sizeof(T));
    for (std::size_t i = shape.size(); i-- > 0;) {
        strides[i] = s;
        s *= shape[i];
    }
    py::array a(py::dtype::of<T>(), std::move(shape), std::move(strides), data.data(), owner);
    py::detail::array_proxy(a.ptr())->flags &= ~py::detail::npy_api::NPY_ARRAY_WRITEABLE_;
    return a;
}

std::unique_ptr<NativeResult> render(const io::JobSpec& job, int threads, const py::object& progress,
                                     double poll_seconds, const std::string& command_line,
                                     const std::shared_ptr<NativeScene>& scene) {
    // a scene given: built now (or reused, if built before), with the GIL released
    const std::shared_ptr<const io::PreparedScene> prepared = scene ? scene->prepared(threads) : nullptr;
    io::RunOptions o;
    o.threads = threads;
    o.command_line = command_line;
    std::atomic<bool> cancel{false};
    std::atomic<double> fraction{0.0};
    o.progress = [&](double f) { fraction.store(f, std::memory_order_relaxed); };  // worker threads
    o.stop = &cancel;  // the render loop starts no chunk of paths once set
    std::mutex m;
    std::condition_variable cv;
    bool done = false;
    io::RunResult result;
    std::exception_ptr error;      // from run_job
    std::exception_ptr interrupt;  // a Python exception (KeyboardInterrupt, or raised by `progress`)
    std::thread worker([&] {
        try {
            result = prepared ? io::run_job(job, *prepared, o) : io::run_job(job, o);
        } catch (...) {
            error = std::current_exception();
        }
        {
            const std::lock_guard<std::mutex> lock(m);
            done = true;
        }
        cv.notify_all();
    });
    // Nothing below may throw before the join (a joinable std::thread would terminate).
    const auto period = std::chrono::duration<double>(poll_seconds);
    double shown = -1.0;
    for (;;) {
        bool finished = false;
        {
            py::gil_scoped_release release;
            std::unique_lock<std::mutex> lock(m);
            finished = cv.wait_for(lock, period, [&] { return done; });
        }
        if (finished) break;
        if (interrupt) continue;  // stopping: wait for the chunks in flight
        try {
            if (PyErr_CheckSignals() != 0) throw py::error_already_set();  // e.g. KeyboardInterrupt
            const double f = fraction.load(std::memory_order_relaxed);
            if (!progress.is_none() && f != shown) {
                progress(f);
                shown = f;
            }
        } catch (...) {
            interrupt = std::current_exception();
            cancel.store(true);
        }
    }
    {
        py::gil_scoped_release release;
        worker.join();
    }
    if (interrupt) std::rethrow_exception(interrupt);
    if (error) std::rethrow_exception(error);
    if (!progress.is_none()) progress(1.0);
    return std::make_unique<NativeResult>(std::move(result));
}

}  // namespace

void bind_render(py::module_& m) {
    using N = NativeResult;
    py::class_<N> c(m, "NativeResult",
                    "The C++ result of a render (io::RunResult); ararat.Result wraps it. Its arrays are\n"
                    "read-only numpy views of its own memory.");
    auto part = [&c](const char* name, N::Part p) {
        c.def_property_readonly(name, [p](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.parts[p], {n.nv, n.nb});
        });
    };
    part("value", N::kValue);
    part("stderr", N::kStderr);
    part("unscattered", N::kUns);
    part("unscattered_stderr", N::kUnsSe);
    part("single_uncollided", N::kUnc);
    part("single_uncollided_stderr", N::kUncSe);
    part("single_collided", N::kCol);
    part("single_collided_stderr", N::kColSe);
    part("multiple", N::kMul);
    part("multiple_stderr", N::kMulSe);
    c.def_property_readonly("by_order", [](const py::object& self) {
         const N& n = self.cast<const N&>();
         return view(self, n.by_order, {n.nv, n.orders, n.nb});
     })
        .def_property_readonly("by_order_stderr", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.by_order_se, {n.nv, n.orders, n.nb});
        })
        .def_property_readonly("bands_nm", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.r.bands_nm, {n.nb});
        })
        .def_property_readonly("e_total", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.r.e_total, {py::ssize_t(n.r.e_total.size())});
        })
        .def_property_readonly("view_zenith_deg", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.zenith, {n.nv});
        })
        .def_property_readonly("view_azimuth_deg", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.azimuth, {n.nv});
        })
        .def_property_readonly("rays", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            return view(self, n.rays, {n.nv});
        })
        .def_property_readonly("albedo", [](const py::object& self) -> py::object {
            const N& n = self.cast<const N&>();
            if (!n.r.albedo) return py::none();
            return view(self, n.r.albedo->value, {n.nb});
        })
        .def_property_readonly("albedo_stderr", [](const py::object& self) -> py::object {
            const N& n = self.cast<const N&>();
            if (!n.r.albedo) return py::none();
            return view(self, n.r.albedo->stderr, {n.nb});
        })
        .def_property_readonly("image", [](const py::object& self) -> py::object {
            const N& n = self.cast<const N&>();
            if (n.r.image_radiance.empty()) return py::none();
            return view(self, n.r.image_radiance, {n.r.image_height, n.r.image_width, n.nb});
        })
        .def_property_readonly("image_stderr", [](const py::object& self) -> py::object {
            const N& n = self.cast<const N&>();
            if (n.r.image_stderr.empty()) return py::none();
            return view(self, n.r.image_stderr, {n.r.image_height, n.r.image_width, n.nb});
        })
        .def_property_readonly("view_images", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            py::list out;
            for (const auto& im : n.r.view_images)
                out.append(view(self, im.radiance, {n.r.image_height, n.r.image_width, n.nb}));
            return out;
        })
        .def_property_readonly("view_images_stderr", [](const py::object& self) {
            const N& n = self.cast<const N&>();
            py::list out;
            for (const auto& im : n.r.view_images)
                out.append(view(self, im.stderr, {n.r.image_height, n.r.image_width, n.nb}));
            return out;
        })
        .def("data_address", [](const N& n, const std::string& what) {
            // where the C++ result keeps an array (tests check that numpy shares it)
            if (what == "image") return reinterpret_cast<std::uintptr_t>(n.r.image_radiance.data());
            if (what == "value") return reinterpret_cast<std::uintptr_t>(n.parts[N::kValue].data());
            if (what == "view_images" && !n.r.view_images.empty())
                return reinterpret_cast<std::uintptr_t>(n.r.view_images[0].radiance.data());
            throw py::value_error("data_address: 'image', 'value' or 'view_images'");
        })
        .def("to_json", [](const N& n) { return io::results_to_json(n.r); },
             "the results JSON text (docs/results.md)");

    m.def("render", &render, py::arg("job"), py::arg("threads") = 0, py::arg("progress") = py::none(),
          py::arg("poll_seconds") = 0.05, py::arg("command_line") = std::string(), py::arg("scene") = nullptr,
          "Runs a JobSpec (io::run_job, which writes the job's outputs) on a thread of its own; the\n"
          "caller waits with the GIL released, waking every poll_seconds to run Python's signal\n"
          "handlers and progress(fraction). A Python exception raised then (KeyboardInterrupt from\n"
          "Ctrl-C, or one raised by progress) stops the render after the chunks of paths in flight,\n"
          "before any output is written, and is re-raised. Returns a NativeResult. scene: a NativeScene\n"
          "to render instead of the job's scene files (built once and kept for later renders).");
}

}  // namespace ararat::python
