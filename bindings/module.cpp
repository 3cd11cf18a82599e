// bindings/module.cpp - the quavctl._core extension: module setup, ParamError, and the
// generic struct helpers (__repr__, __eq__, keyword construction) used by StructBinder.
#include "common.hpp"
#include "quavctl/fast_pow.hpp"
#include "quavctl/version.hpp"

namespace quavctl_py {

namespace {
PyObject* param_error_type = nullptr;  // owned by the module (never released: lives as long as the process)
}

py::str struct_repr(const py::object& self) {
  std::string out = py::type::of(self).attr("__name__").cast<std::string>() + "(";
  const py::object ndarray = py::module_::import("numpy").attr("ndarray");
  const py::object enum_cls = py::module_::import("enum").attr("Enum");
  bool first = true;
  for (const py::handle& name : self.attr("_fields")) {
    py::object v = self.attr(name);
    std::string text;
    if (py::isinstance(v, ndarray)) text = py::repr(v.attr("tolist")()).cast<std::string>();
    else if (py::isinstance(v, enum_cls))
      text = py::type::of(v).attr("__name__").cast<std::string>() + "." + v.attr("name").cast<std::string>();
    else text = py::repr(v).cast<std::string>();
    out += (first ? "" : ", ") + name.cast<std::string>() + "=" + text;
    first = false;
  }
  return py::str(out + ")");
}

bool struct_eq(const py::object& self, const py::object& other) {
  if (!py::type::of(self).is(py::type::of(other))) return false;
  const py::object array_equal = py::module_::import("numpy").attr("array_equal");
  const py::object ndarray = py::module_::import("numpy").attr("ndarray");
  for (const py::handle& name : self.attr("_fields")) {
    py::object a = self.attr(name), b = other.attr(name);
    const bool same = py::isinstance(a, ndarray) ? array_equal(a, b).cast<bool>() : a.equal(b);
    if (!same) return false;
  }
  return true;
}

void apply_fields(py::object& obj, const py::dict& kw) {
  const py::tuple fields = obj.attr("_fields");
  for (const auto& [k, v] : kw) {
    if (!fields.contains(k))
      throw py::type_error(py::type::of(obj).attr("__name__").cast<std::string>() +
                           "() got an unexpected keyword argument '" + py::str(k).cast<std::string>() +
                           "'; fields are " + py::repr(fields).cast<std::string>());
    py::setattr(obj, k, v);
  }
}

}  // namespace quavctl_py

PYBIND11_MODULE(_core, m) {
  using namespace quavctl_py;
  m.doc() =
      "quavctl._core: Python bindings of the quavctl flight-control library (double precision) and its "
      "closed-loop simulator.";
  m.attr("__version__") = QUAVCTL_VERSION_STRING;
  // the math policy this extension was built with (fast_pow.hpp; CMake QUAVCTL_PYTHON_MATH_FAST)
  m.attr("math_policy") = quavctl::kMathFast ? "fast" : "exact";

  param_error_type = PyErr_NewExceptionWithDoc(
      "quavctl._core.ParamError",
      "Invalid parameters (a ValueError). str(e) lists every issue; e.issues is the list of messages "
      "\"<field> = <value> is outside the allowed range <range>\".",
      PyExc_ValueError, nullptr);
  if (!param_error_type) throw py::error_already_set();
  m.attr("ParamError") = py::handle(param_error_type);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const ParamError& e) {
      py::object exc = py::reinterpret_borrow<py::object>(param_error_type)(e.text);
      exc.attr("issues") = e.issues;
      PyErr_SetObject(param_error_type, exc.ptr());
    }
  });

  bind_params(m);
  bind_controllers(m);
  bind_pid(m);
  bind_sim(m);
  bind_axis_run(m);
  bind_io(m);
  bind_autopilot(m);
}
