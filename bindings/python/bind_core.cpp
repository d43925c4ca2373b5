// Bindings of ararat/core: the error classes, random streams (handy for tests and teaching).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "ararat/core/error.hpp"
#include "ararat/core/rng.hpp"
#include "bind.hpp"

namespace py = pybind11;

namespace ararat::python {
namespace {

/// Sets the Python error of class `name` of ararat._errors (the classes live in Python, with
/// their docstrings and attributes), carrying file, line and message.
void set_python_error(const char* name, const Error& e) {
    try {
        const py::object cls = py::module_::import("ararat._errors").attr(name);
        const py::object exc = cls(e.message(), e.file(), e.line());
        PyErr_SetObject(cls.ptr(), exc.ptr());
    } catch (py::error_already_set&) {  // the package is not importable: the text at least
        PyErr_SetString(PyExc_RuntimeError, e.what());
    }
}

}  // namespace

void bind_core(py::module_& m) {
    // ararat::Error and its subclasses become ararat.Error, ararat.ParseError, ... (most
    // derived first); "file:line: message" is their text.
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const ParseError& e) {
            set_python_error("ParseError", e);
        } catch (const JobError& e) {
            set_python_error("JobError", e);
        } catch (const IoError& e) {
            set_python_error("IoError", e);
        } catch (const GeometryError& e) {
            set_python_error("GeometryError", e);
        } catch (const Error& e) {
            set_python_error("Error", e);
        }
    });

    m.def(
        "uniform_stream",
        [](std::uint64_t seed, std::uint64_t pixel, std::uint32_t sample, std::uint32_t bounce,
           std::size_t n) {
            py::array_t<double> out(static_cast<py::ssize_t>(n));
            auto w = out.mutable_unchecked<1>();
            RngStream s(seed, pixel, sample, bounce);
            for (std::size_t i = 0; i < n; ++i) w(py::ssize_t(i)) = s.next_double();
            return out;
        },
        py::arg("seed"), py::arg("pixel"), py::arg("sample"), py::arg("bounce"), py::arg("n"),
        "n uniform numbers in [0, 1) from the counter-based stream keyed by\n"
        "(seed, pixel, sample, bounce): the same keys always give the same numbers.");
}

}  // namespace ararat::python
