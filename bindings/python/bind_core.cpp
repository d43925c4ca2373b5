// Bindings of ararat/core: errors, random streams and sampling warps (handy for tests/teaching).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include "ararat/core/error.hpp"
#include "ararat/core/rng.hpp"
#include "ararat/core/sampling.hpp"
#include "bind.hpp"

namespace py = pybind11;

namespace ararat::python {

void bind_core(py::module_& m) {
    // Loader errors become Python exceptions whose text is "file:line: message".
    static py::exception<Error> error_type(m, "Error", PyExc_RuntimeError);
    py::register_exception_translator([](std::exception_ptr p) {
        try {
            if (p) std::rethrow_exception(p);
        } catch (const Error& e) {
            py::set_error(error_type, e.what());
        }
    });

    m.def(
        "uniform_stream",
        [](std::uint64_t seed, std::uint64_t pixel, std::uint32_t sample, std::uint32_t bounce,
           std::size_t n) {
            py::array_t<double> out(n);
            auto w = out.mutable_unchecked<1>();
            RngStream s(seed, pixel, sample, bounce);
            for (std::size_t i = 0; i < n; ++i) w(i) = s.next_double();
            return out;
        },
        py::arg("seed"), py::arg("pixel"), py::arg("sample"), py::arg("bounce"), py::arg("n"),
        "n uniform numbers in [0, 1) from the counter-based stream keyed by\n"
        "(seed, pixel, sample, bounce): the same keys always give the same numbers.");
}

}  // namespace ararat::python
