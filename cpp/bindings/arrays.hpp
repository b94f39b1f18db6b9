// Boundary checks for array arguments: the GIL is held here, and nothing below the bindings sees
// a Python object. Any array-like of the right shape is accepted (lists, transposed views, slices,
// any integer or float dtype) and converted once to a C-contiguous float64 array; a wrong shape, a
// non-numeric value or (where asked) NaN/inf gives ValueError naming the argument.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "swarmtrack/types.hpp"

namespace swarmtrack::bindings {

namespace py = pybind11;

// obj as an ndarray of integers or floats (bool, complex, strings and objects are refused).
inline py::array numeric_array(const py::handle& obj, const std::string& name) {
  py::array a;
  if (py::isinstance<py::array>(obj)) {
    a = py::reinterpret_borrow<py::array>(obj);
  } else {
    try {
      a = py::array(py::module_::import("numpy").attr("asarray")(obj));
    } catch (py::error_already_set& e) {  // ragged lists, objects numpy cannot read
      throw py::value_error(name + ": not an array of numbers (" + py::str(e.value()).cast<std::string>() + ")");
    }
  }
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(name + ": expected a numeric array, got dtype " + py::str(a.dtype()).cast<std::string>());
  return a;
}

inline std::string shape_text(const py::array& a) {
  std::string shape = "(";
  for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
  return shape + (a.ndim() == 1 ? ",)" : ")");
}

// The first NaN or inf of a C-contiguous float64 array, as ValueError naming the argument.
inline void require_finite(const py::array_t<double>& a, const std::string& name) {
  const double* p = a.data();
  const py::ssize_t cols = a.ndim() == 2 ? a.shape(1) : a.size();
  for (py::ssize_t i = 0, n = a.size(); i < n; ++i)
    if (!std::isfinite(p[i]))
      throw py::value_error(a.ndim() == 2 ? name + ": contains NaN or inf (row " + std::to_string(i / cols) +
                                                ", column " + std::to_string(i % cols) + ")"
                                          : name + "[" + std::to_string(i) + "] is NaN or inf");
}

using DoubleArray = py::array_t<double, py::array::c_style | py::array::forcecast>;

// A C-contiguous float64 (n, cols) array (cols < 0: any); `finite` also rejects NaN and inf.
inline DoubleArray checked_matrix(const py::handle& obj, const char* name, long cols, bool finite) {
  const py::array a = numeric_array(obj, name);
  if (a.ndim() != 2 || (cols >= 0 && a.shape(1) != cols))
    throw py::value_error(std::string(name) + ": expected shape (n, " + (cols >= 0 ? std::to_string(cols) : "k") +
                          "), got " + shape_text(a));
  DoubleArray out = DoubleArray::ensure(a);  // a copy only when a is not already C-contiguous float64
  if (!out) throw py::error_already_set();
  if (finite) require_finite(out, name);
  return out;
}

inline Eigen::Map<const RowMatrixXd> as_map(const DoubleArray& a) {
  return {a.data(), a.shape(0), a.shape(1)};
}

// A float64 vector of exactly `size` numbers, finite unless `finite` is false.
inline Eigen::VectorXd checked_vector(const py::handle& obj, const char* name, long size, bool finite = true) {
  const py::array a = numeric_array(obj, name);
  if (a.ndim() != 1 || a.shape(0) != size)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(size) + " numbers, got shape " +
                          shape_text(a));
  const DoubleArray d = DoubleArray::ensure(a);
  if (!d) throw py::error_already_set();
  if (finite) require_finite(d, name);
  return Eigen::Map<const Eigen::VectorXd>(d.data(), size);
}

}  // namespace swarmtrack::bindings
