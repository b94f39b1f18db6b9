// Boundary checks for array arguments: the GIL is held here, and nothing below the bindings sees
// a Python object. A wrong array gives ValueError naming the argument; it is never silently
// reinterpreted. Numeric dtypes other than float64 are converted explicitly.
#pragma once

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "swarmtrack/types.hpp"

namespace swarmtrack::bindings {

namespace py = pybind11;

// A C-contiguous float64 (n, cols) array (cols < 0: any); `finite` also rejects NaN and inf.
inline py::array_t<double> checked_matrix(const py::handle& obj, const char* name, long cols, bool finite) {
  py::array a = py::isinstance<py::array>(obj) ? py::reinterpret_borrow<py::array>(obj)
                                               : py::array(py::module_::import("numpy").attr("asarray")(obj));
  const char kind = a.dtype().kind();
  if (kind != 'f' && kind != 'i' && kind != 'u')
    throw py::value_error(std::string(name) + ": expected a numeric array, got dtype " +
                          py::str(a.dtype()).cast<std::string>());
  if (a.ndim() != 2 || (cols >= 0 && a.shape(1) != cols)) {
    std::string shape = "(";
    for (py::ssize_t d = 0; d < a.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(a.shape(d));
    shape += a.ndim() == 1 ? ",)" : ")";
    throw py::value_error(std::string(name) + ": expected shape (n, " + (cols >= 0 ? std::to_string(cols) : "k") +
                          "), got " + shape);
  }
  if (!(a.flags() & py::array::c_style))
    throw py::value_error(std::string(name) +
                          ": array is not C-contiguous; pass numpy.ascontiguousarray(" + name + ")");
  py::array_t<double> out = kind == 'f' && a.itemsize() == 8 ? py::array_t<double>(a)
                                                             : py::array_t<double>(a.attr("astype")("float64"));
  if (finite) {
    const double* p = out.data();
    for (py::ssize_t i = 0, n = out.size(); i < n; ++i)
      if (!std::isfinite(p[i]))
        throw py::value_error(std::string(name) + ": contains NaN or inf (row " +
                              std::to_string(i / out.shape(1)) + ", column " + std::to_string(i % out.shape(1)) + ")");
  }
  return out;
}

inline Eigen::Map<const RowMatrixXd> as_map(const py::array_t<double>& a) {
  return {a.data(), a.shape(0), a.shape(1)};
}

// A float64 vector of exactly `size` finite numbers.
inline Eigen::VectorXd checked_vector(const py::handle& obj, const char* name, long size) {
  py::array a = py::array(py::module_::import("numpy").attr("asarray")(obj, "float64"));
  if (a.ndim() != 1 || a.shape(0) != size)
    throw py::value_error(std::string(name) + ": expected " + std::to_string(size) + " numbers, got shape " +
                          py::str(py::tuple(a.attr("shape"))).cast<std::string>());
  Eigen::VectorXd v(size);
  auto r = a.unchecked<double, 1>();
  for (long i = 0; i < size; ++i) {
    if (!std::isfinite(r(i)))
      throw py::value_error(std::string(name) + "[" + std::to_string(i) + "] is NaN or inf");
    v[i] = r(i);
  }
  return v;
}

}  // namespace swarmtrack::bindings
