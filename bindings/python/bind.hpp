#pragma once
// Declarations of the per-module binding functions (one bind_<module>.cpp each).
#include <pybind11/pybind11.h>

namespace ararat::python {
void bind_core(pybind11::module_& m);
void bind_job(pybind11::module_& m);
void bind_render(pybind11::module_& m);
void bind_scene(pybind11::module_& m);
}  // namespace ararat::python
