// Bindings of the job model (ararat/io/job.hpp): the C++ JobSpec behind ararat.Job (job.py).
// Every field is read and written through the job loader's own functions (set_job_field,
// reset_job_field, job_fields_json), so Python gets the checks and messages of job files.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "ararat/io/job.hpp"
#include "ararat/io/results.hpp"
#include "bind.hpp"

namespace py = pybind11;

namespace ararat::python {

void bind_job(py::module_& m) {
    using io::JobSpec;
    py::class_<JobSpec>(m, "JobSpec",
                        "The C++ job (io::JobSpec). Use ararat.Job, which wraps it with the job file's names.")
        .def(py::init<>())
        .def("copy", [](const JobSpec& j) { return JobSpec(j); })
        .def_readonly("source", &JobSpec::source, "the job file it was read from ('' if none)")
        .def_readonly("warnings", &JobSpec::warnings, "the loader's warnings ('file:line: message')")
        .def("fields_json", &io::job_fields_json, "every field as JSON (io::job_fields_json)")
        .def("set", &io::set_job_field, py::arg("key"), py::arg("toml_value"), py::arg("base_dir") = std::string(),
             "sets one field from the TOML text of its value, with the loader's checks (io::set_job_field)")
        .def("reset", &io::reset_job_field, py::arg("key"), "puts a field back to its default")
        .def("validate", &io::validate_job, py::arg("scene_file_required") = true,
             "the checks of a whole job (io::validate_job); scene_file_required=False when the scene is\n"
             "given in memory")
        .def("to_json", &io::job_to_json, "the job as echoed in results (io::job_to_json)");
    m.def("load_job", &io::load_job, py::arg("path"), py::arg("set") = std::vector<std::string>{},
          "io::load_job: reads and checks a job file; `set` holds 'key=value' overrides (--set).");
    m.def("parse_job", &io::parse_job, py::arg("toml_text"), py::arg("path"),
          py::arg("set") = std::vector<std::string>{},
          "io::parse_job: the same from TOML text; `path` names it in messages and anchors relative paths.");
    m.def("write_text_atomic", &io::write_text_atomic, py::arg("path"), py::arg("text"),
          "writes text to a temporary file and renames it (parent folders created)");
}

}  // namespace ararat::python
