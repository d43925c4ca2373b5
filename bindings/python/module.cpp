// The `ararat._ararat` extension module: one bind_<module>() per library module.
#include <pybind11/pybind11.h>

#include "ararat/core/version.hpp"
#include "bind.hpp"

namespace py = pybind11;

PYBIND11_MODULE(_ararat, m) {
    m.doc() = "libararat: Monte Carlo radiometric ray tracing for remote sensing (C++ core).";
    m.attr("__version__") = ararat::kVersion;
    ararat::python::bind_core(m);
    ararat::python::bind_job(m);
    ararat::python::bind_scene(m);
    ararat::python::bind_render(m);
}
