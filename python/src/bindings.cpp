// SPDX-License-Identifier: Apache-2.0
// The `_rarm` extension module: rarm::Error as the Python exception rarm.Error, and the module's parts.
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "bindings.h"
#include "rarm/cpu.h"
#include "rarm/error.h"
#include "rarm/version.h"

namespace py = pybind11;

namespace rarm::python {
namespace {

// rarm.Error(RuntimeError) with a `code` attribute: the ErrorCode's name ("io", "shape", ...), or None for
// an Error raised from Python. Lives as long as the interpreter (the module holds it).
void bind_error(py::module_& module) {
  py::dict attributes;
  attributes["code"] = py::none();
  attributes["__doc__"] = "Raised for every rarm failure. `code` names its kind: \"io\", \"format\", "
                          "\"shape\", \"config\", \"argument\" or \"internal\".";
  static PyObject* error_type = PyErr_NewException("rarm.Error", PyExc_RuntimeError, attributes.ptr());
  if (error_type == nullptr) throw py::error_already_set();
  module.add_object("Error", py::handle(error_type));
  py::register_exception_translator([](std::exception_ptr thrown) {
    try {
      if (thrown) std::rethrow_exception(thrown);
    } catch (const Error& e) {
      py::object exception = py::reinterpret_borrow<py::object>(error_type)(e.what());
      exception.attr("code") = error_code_name(e.code());
      PyErr_SetObject(error_type, exception.ptr());
    }
  });
}

}  // namespace
}  // namespace rarm::python

PYBIND11_MODULE(_rarm, module) {
  module.doc() = "rarm's C++ runtime; use it through the `rarm` package.";
  module.attr("__version__") = RARM_VERSION_STRING;
  module.def("active_isa", &rarm::active_isa,
             "The kernel set in use (generic, avx2, avx512, avx512bf16): the best this CPU runs, or $RARM_ISA.");
  module.def("supported_isas", &rarm::supported_isas, "Every kernel set this CPU can run, slowest first.");
  rarm::python::bind_error(module);
  rarm::python::bind_model(module);
  rarm::python::bind_reference(module);
  rarm::python::bind_session(module);
  rarm::python::bind_gate(module);  // after bind_session: it returns Steps
}
