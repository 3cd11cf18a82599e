// bindings/common.hpp - shared machinery of the quavctl._core extension.
//
// * Issue / ParamError: the header's ValidationReport as Python strings
//   "<field> = <value> is outside the allowed range <range>", raised as
//   quavctl.ParamError (a ValueError subclass carrying the list in .issues).
// * validate_rel(S): one overload per parameter struct, issue names relative to S.
// * StructBinder<S>: binds every field of a struct through one generic accessor
//   (scalars, vectors, bools, enums, nested structs) with validation on set, and
//   adds __init__(**fields), __repr__, __eq__, copy(), pickling and validate().
#pragma once

#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <Eigen/Core>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <functional>
#include <map>
#include <memory>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "quavctl/quavctl.hpp"
#include "quavctl/sim/sim.hpp"
#include "quavctl/sim/flight_summary.hpp"

namespace quavctl_py {

namespace py = pybind11;

using Vec3 = Eigen::Vector3d;
using Vec4 = Eigen::Vector4d;
using Vec6 = Eigen::Matrix<double, 6, 1>;
using Vec12 = Eigen::Matrix<double, 12, 1>;
using Mat3 = Eigen::Matrix3d;

using VehicleParams = quavctl::VehicleParams<double>;
using AsmcParams = quavctl::AsmcParams<double>;
using ArsmcAxisParams = quavctl::ArsmcAxisParams<double>;
using ArsmcParams = quavctl::ArsmcParams<double>;
using SmcParams = quavctl::SmcParams<double>;
using BsmcParams = quavctl::BsmcParams<double>;
using TdParams = quavctl::TdParams<double>;
using PrintedForms = quavctl::PrintedForms;
using ActuatorLimits = quavctl::ActuatorLimits<double>;
using MixerParams = quavctl::MixerParams<double>;
using Rotor = quavctl::Rotor<double>;
using Px4Rotor = quavctl::Px4Rotor<double>;
using RotorLayout = quavctl::RotorLayout<double>;
using ControlAllocator = quavctl::ControlAllocator<double>;
using Thrusts = quavctl::RotorVector<double>;
using CascadeParams = quavctl::CascadeParams<double>;
using Reference = quavctl::Reference<double>;
using SineSeries = quavctl::sim::SineSeries<double>;
using Trajectory = quavctl::sim::Trajectory<double>;
using MassProfile = quavctl::sim::MassProfile<double>;
using Disturbance = quavctl::sim::Disturbance<double>;
using DivergenceLimits = quavctl::sim::DivergenceLimits<double>;
using MeasurementParams = quavctl::sim::MeasurementParams<double>;
using RigidBodyParams = quavctl::sim::RigidBodyParams<double>;
using SimConfig = quavctl::sim::SimConfig<double>;
using PidPositionParams = quavctl::PidPositionParams<double>;
using PidAttitudeParams = quavctl::PidAttitudeParams<double>;
using HoverThrustParams = quavctl::HoverThrustParams<double>;
using PidParams = quavctl::PidParams<double>;

/// Array input: any 1-D or 2-D float64 array (any strides) maps without a copy;
/// other dtypes and sequences are converted. A 1-D array arrives as (n, 1).
using ArrayIn = Eigen::Ref<const Eigen::MatrixXd, 0, Eigen::Stride<Eigen::Dynamic, Eigen::Dynamic>>;

// ---------------------------------------------------------------- issues

struct Issue {
  std::string field;  ///< dotted path relative to the struct that produced it
  std::string range;
  double value = 0.0;
};
using Issues = std::vector<Issue>;

/// Shortest text that reads back as the same double ("2.5", "-1", "0.0001", "nan").
inline std::string format_value(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  char buf[40];
  for (int prec = 1; prec <= 17; ++prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strtod(buf, nullptr) == v) break;
  }
  return buf;
}

inline std::string message(const Issue& is) {
  return is.field + " = " + format_value(is.value) + " is outside the allowed range " + is.range;
}

inline std::vector<std::string> messages(const Issues& issues) {
  std::vector<std::string> out;
  out.reserve(issues.size());
  for (const Issue& is : issues) out.push_back(message(is));
  return out;
}

/// Issues of a report with `strip` + "." (and any leading '.') removed from each name.
inline Issues issues_of(const quavctl::ValidationReport& r, const std::string& strip = "") {
  Issues out;
  for (std::size_t i = 0; i < r.size(); ++i) {
    std::string f = r[i].field;
    if (!strip.empty() && f.compare(0, strip.size() + 1, strip + ".") == 0) f.erase(0, strip.size() + 1);
    while (!f.empty() && f[0] == '.') f.erase(0, 1);
    out.push_back({f, r[i].range ? r[i].range : "", r[i].value});
  }
  if (r.dropped()) out.push_back({"(" + std::to_string(r.dropped()) + " more issues)", "not reported", NAN});
  return out;
}

/// Prepend "<prefix>." to every issue name.
inline Issues prefixed(Issues issues, const std::string& prefix) {
  if (!prefix.empty())
    for (Issue& is : issues) is.field = prefix + "." + is.field;
  return issues;
}

inline void append(Issues& a, const Issues& b) { a.insert(a.end(), b.begin(), b.end()); }

/// C++ side of quavctl.ParamError (translated in module.cpp).
struct ParamError : std::exception {
  std::string text;
  std::vector<std::string> issues;
  ParamError(std::string t, std::vector<std::string> i) : text(std::move(t)), issues(std::move(i)) {}
  const char* what() const noexcept override { return text.c_str(); }
};

/// Raise ParamError for `issues` if any. With a `what` the message reads
/// "invalid <what>: msg1; msg2", otherwise "msg1; msg2".
inline void raise_if(const Issues& issues, const std::string& what = "") {
  if (issues.empty()) return;
  std::vector<std::string> msgs = messages(issues);
  std::string text = what.empty() ? "" : "invalid " + what + ": ";
  for (std::size_t i = 0; i < msgs.size(); ++i) text += (i ? "; " : "") + msgs[i];
  throw ParamError(text, msgs);
}

// ------------------------------------------ per-struct validation (relative names)

inline Issues validate_rel(const VehicleParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const AsmcParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const ArsmcAxisParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const ArsmcParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const SmcParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const BsmcParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const TdParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const ActuatorLimits& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const MixerParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const Rotor& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const RotorLayout& s) { return issues_of(s.validate(""), "layout"); }
inline Issues validate_rel(const CascadeParams& s) { return issues_of(s.validate()); }
inline Issues validate_rel(const SineSeries& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const Trajectory& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const Disturbance& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const DivergenceLimits& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const MeasurementParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const quavctl::sim::SummaryParams<double>& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const RigidBodyParams& s) { return issues_of(s.validate("")); }
/// MassProfile: the header names t[k], m[k]; Python sees them as rows of `points`.
inline Issues validate_rel(const MassProfile& s) {
  Issues out = issues_of(s.validate(""));
  for (Issue& is : out) {
    const bool t = is.field.rfind("t[", 0) == 0, m = is.field.rfind("m[", 0) == 0;
    if (t || m) is.field = "points[" + is.field.substr(2, is.field.size() - 3) + (t ? ", 0]" : ", 1]");
  }
  return out;
}
inline Issues validate_rel(const SimConfig& s) { return issues_of(s.validate()); }
inline Issues validate_rel(const PidPositionParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const PidAttitudeParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const HoverThrustParams& s) { return issues_of(s.validate("")); }
inline Issues validate_rel(const PidParams& s) { return issues_of(s.validate()); }

template <class S, class = void>
struct has_validate : std::false_type {};
template <class S>
struct has_validate<S, std::void_t<decltype(validate_rel(std::declval<const S&>()))>> : std::true_type {};

/// Issues of `s` that name `field` (the field itself, an element or a sub-field).
template <class S>
Issues issues_naming(const S& s, const std::string& field) {
  Issues out;
  for (Issue& is : validate_rel(s)) {
    const std::string& f = is.field;
    if (f == field || (f.size() > field.size() && f.compare(0, field.size(), field) == 0 &&
                       (f[field.size()] == '[' || f[field.size()] == '.')))
      out.push_back(is);
  }
  return out;
}

// ---------------------------------------------------------------- numpy helpers

/// A fresh float64 array holding m: shape (n,) for a vector, (rows, cols) otherwise.
template <class Derived>
py::array_t<double> to_numpy(const Eigen::MatrixBase<Derived>& m, bool readonly = false) {
  py::array_t<double> a;
  if (Derived::ColsAtCompileTime == 1) {
    a = py::array_t<double>(py::ssize_t(m.rows()));
    auto w = a.mutable_unchecked<1>();
    for (py::ssize_t i = 0; i < m.rows(); ++i) w(i) = m(i, 0);
  } else {
    a = py::array_t<double>({py::ssize_t(m.rows()), py::ssize_t(m.cols())});
    auto w = a.mutable_unchecked<2>();
    for (py::ssize_t i = 0; i < m.rows(); ++i)
      for (py::ssize_t j = 0; j < m.cols(); ++j) w(i, j) = m(i, j);
  }
  if (readonly) a.attr("setflags")(py::arg("write") = false);
  return a;
}

inline std::string shape_text(const ArrayIn& a) {
  if (a.cols() == 1) return "(" + std::to_string(a.rows()) + ",)";
  return "(" + std::to_string(a.rows()) + ", " + std::to_string(a.cols()) + ")";
}

/// A fixed-size vector from an array argument; ValueError naming `name` on a wrong shape.
template <int N>
Eigen::Matrix<double, N, 1> vec_arg(const ArrayIn& a, const char* name) {
  if (a.cols() != 1 || a.rows() != N)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(N) + ",), got shape " +
                          shape_text(a));
  return a.col(0);
}

/// A fixed-size R x C matrix from an array argument; ValueError naming `name` on a wrong shape.
template <int R, int C>
Eigen::Matrix<double, R, C> mat_arg(const ArrayIn& a, const char* name) {
  if (a.rows() != R || a.cols() != C)
    throw py::value_error(std::string(name) + " must have shape (" + std::to_string(R) + ", " + std::to_string(C) +
                          "), got shape " + shape_text(a));
  return a;
}

/// Sequence / array value of a vector field; ValueError naming the field otherwise.
template <int N>
Eigen::Matrix<double, N, 1> vec_value(const py::handle& v, const std::string& name) {
  py::array_t<double, py::array::forcecast> a;
  try {
    a = py::array_t<double, py::array::forcecast>::ensure(v);
  } catch (const py::error_already_set&) {
  }
  if (!a) {
    PyErr_Clear();
    throw py::value_error(name + " must be a sequence of " + std::to_string(N) + " numbers");
  }
  if (a.ndim() != 1 || a.shape(0) != N) {
    std::string shp = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shp += (d ? ", " : "") + std::to_string(a.shape(d));
    shp += a.ndim() == 1 ? ",)" : ")";
    throw py::value_error(name + " must be a sequence of " + std::to_string(N) + " numbers, got shape " + shp);
  }
  Eigen::Matrix<double, N, 1> out;
  for (int i = 0; i < N; ++i) out[i] = a.at(i);
  return out;
}

// ------------------------------------------------------------------ StructBinder

template <class T>
struct is_eigen_vector : std::false_type {};
template <int N>
struct is_eigen_vector<Eigen::Matrix<double, N, 1>> : std::true_type {};
/// A vector of fixed capacity and run-time size (quavctl::RotorVector: per-rotor values).
template <class T>
struct is_bounded_vector : std::false_type {};
template <int MaxN>
struct is_bounded_vector<Eigen::Matrix<double, Eigen::Dynamic, 1, Eigen::ColMajor, MaxN, 1>> : std::true_type {};
template <class T>
struct is_eigen_matrix : std::false_type {};
template <int R, int C>
struct is_eigen_matrix<Eigen::Matrix<double, R, C>> : std::bool_constant<(C > 1)> {};

template <class M>
bool all_finite_value(const M& v) {
  if constexpr (std::is_floating_point_v<M>) return std::isfinite(v);
  else if constexpr (is_eigen_vector<M>::value || is_eigen_matrix<M>::value || is_bounded_vector<M>::value)
    return v.allFinite();
  else return true;
}

/// Assign `value` to the field `name` of `s` (reached through `get`). For a struct
/// with validate_rel: re-validate, and on an issue naming the field (or a non-finite
/// number) restore the old value and raise ParamError with the messages.
template <class S, class M, class Get>
void assign_checked(S& s, Get&& get, const std::string& name, const M& value) {
  M& ref = get(s);
  const M old = ref;
  ref = value;
  if constexpr (has_validate<S>::value) {
    Issues bad = issues_naming(s, name);
    if (bad.empty() && !all_finite_value(value)) bad.push_back({name, "finite", NAN});
    if (!bad.empty()) {
      get(s) = old;
      raise_if(bad);
    }
  }
}

/// Generic __repr__ / __eq__ / __init__(**fields) over the class attribute `_fields`.
py::str struct_repr(const py::object& self);
bool struct_eq(const py::object& self, const py::object& other);
void apply_fields(py::object& obj, const py::dict& kw);

template <class S>
class StructBinder {
 public:
  using Setter = std::function<void(S&, const py::handle&)>;

  StructBinder(py::module_& m, const char* name, const char* doc)
      : cls_(m, name, doc), unchecked_(std::make_shared<std::map<std::string, Setter>>()) {}

  py::class_<S>& cls() { return cls_; }

  /// Bind field `name`, reached through `get(S&) -> M&`. Arrays are returned as
  /// read-only snapshots (assign the whole field to change it); nested structs by
  /// reference, so `outer.inner.x = v` changes `outer`.
  template <class Get>
  StructBinder& field(const char* name, Get get, const char* doc, bool readonly = false) {
    using M = std::remove_reference_t<decltype(get(std::declval<S&>()))>;
    // Type-erase the accessor so the pybind11 wrappers below are instantiated once per
    // (struct, field type), not once per field: this halves the compile time.
    return field_impl<M>(name, std::function<M&(S&)>(get), doc, readonly);
  }

  /// Register a name bound by hand (custom property) so repr/eq/pickle see it.
  StructBinder& extra_field(const char* name) {
    names_.emplace_back(name);
    return *this;
  }

  /// _fields, __repr__, __eq__, copy; with `params`: __init__(**fields), pickling,
  /// validate() and _set_unchecked().
  void finish(bool params = true, bool kw_init = true) {
    py::tuple f(names_.size());
    for (std::size_t i = 0; i < names_.size(); ++i) f[i] = py::str(names_[i]);
    cls_.attr("_fields") = f;
    cls_.def("__repr__", [](const py::object& self) { return struct_repr(self); });
    cls_.def(
        "__eq__", [](const py::object& self, const py::object& o) { return struct_eq(self, o); }, py::arg("other"));
    cls_.def(
        "copy", [](const S& s) { return S(s); }, "A deep copy.");
    cls_.def("__copy__", [](const S& s) { return S(s); });
    cls_.def(
        "__deepcopy__", [](const S& s, const py::dict&) { return S(s); }, py::arg("memo"));
    if (!params) return;
    if (kw_init)
      cls_.def(py::init([](const py::kwargs& kw) {
                 py::object o = py::cast(S{});
                 apply_fields(o, kw);
                 return o.cast<S>();
               }),
               "Defaults of the C++ struct; keyword arguments set fields by name (each is validated).");
    cls_.def(py::pickle(
        [](const py::object& self) {
          py::dict d;
          for (const py::handle& n : self.attr("_fields")) d[n] = self.attr(n);
          return d;
        },
        [](const py::dict& d) {
          py::object o = py::cast(S{});
          apply_fields(o, d);
          return o.cast<S>();
        }));
    if constexpr (has_validate<S>::value)
      cls_.def(
          "validate", [](const S& s) { return messages(validate_rel(s)); },
          "Every violated constraint as \"<field> = <value> is outside the allowed range <range>\" "
          "(empty when valid).");
    auto unchecked = unchecked_;
    cls_.def(
        "_set_unchecked",
        [unchecked](S& s, const std::string& name, const py::object& value) {
          auto it = unchecked->find(name);
          if (it == unchecked->end()) throw py::attribute_error("no settable field '" + name + "'");
          it->second(s, value);
        },
        py::arg("name"), py::arg("value"),
        "Assign a field without validation (for testing the checks of controllers and the simulator).");
  }

 private:
  template <class M>
  StructBinder& field_impl(const char* name, std::function<M&(S&)> get, const char* doc, bool readonly) {
    const std::string nm = name;
    names_.push_back(nm);
    py::cpp_function getter;
    if constexpr (is_eigen_vector<M>::value || is_eigen_matrix<M>::value || is_bounded_vector<M>::value) {
      getter = py::cpp_function([get](S& s) { return to_numpy(get(s), true); });
    } else if constexpr (std::is_class_v<M>) {
      getter = py::cpp_function([get](S& s) -> M& { return get(s); }, py::return_value_policy::reference_internal);
    } else {
      getter = py::cpp_function([get](S& s) -> M { return get(s); });
    }
    if (readonly) {
      cls_.def_property_readonly(name, getter, doc);
      return *this;
    }
    py::cpp_function setter;
    if constexpr (is_eigen_vector<M>::value) {
      constexpr int N = M::RowsAtCompileTime;
      setter = py::cpp_function(
          [get, nm](S& s, py::array_t<double, py::array::forcecast> v) {
            assign_checked<S, M>(s, get, nm, vec_value<N>(v, nm));
          },
          py::is_method(cls_), py::arg("value"));
      (*unchecked_)[nm] = [get, nm](S& s, const py::handle& v) { get(s) = vec_value<N>(v, nm); };
    } else if constexpr (is_bounded_vector<M>::value) {
      auto conv = [nm](const py::handle& h) {
        const auto a = py::array_t<double, py::array::forcecast>::ensure(h);
        if (!a || a.ndim() != 1 || a.shape(0) > M::MaxRowsAtCompileTime)
          throw py::value_error(nm + ": expected a 1-D array of at most " + std::to_string(M::MaxRowsAtCompileTime) +
                                " values");
        M out(a.shape(0));
        for (py::ssize_t i = 0; i < a.shape(0); ++i) out[i] = a.at(i);
        return out;
      };
      setter = py::cpp_function([get, nm, conv](S& s, const py::object& v) { assign_checked<S, M>(s, get, nm, conv(v)); },
                                py::is_method(cls_), py::arg("value"));
      (*unchecked_)[nm] = [get, conv](S& s, const py::handle& v) { get(s) = conv(v); };
    } else {
      setter = py::cpp_function([get, nm](S& s, const M& v) { assign_checked<S, M>(s, get, nm, v); },
                                py::is_method(cls_), py::arg("value"));
      (*unchecked_)[nm] = [get](S& s, const py::handle& v) { get(s) = v.cast<M>(); };
    }
    cls_.def_property(name, getter, setter, doc);
    return *this;
  }

  py::class_<S> cls_;
  std::vector<std::string> names_;
  std::shared_ptr<std::map<std::string, Setter>> unchecked_;
};

// ------------------------------------------------ registration (one per source file)

void bind_params(py::module_& m);
void bind_controllers(py::module_& m);
void bind_pid(py::module_& m);
void bind_sim(py::module_& m);
void bind_axis_run(py::module_& m);
void bind_io(py::module_& m);
void bind_autopilot(py::module_& m);

}  // namespace quavctl_py
