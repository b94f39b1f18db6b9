#include <pybind11/pybind11.h>

#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {
void bind_body_model(py::module_& m);
void bind_bmp_file(py::module_& m);
void bind_camera(py::module_& m);
void bind_features(py::module_& m);
void bind_frame_reader(py::module_& m);
void bind_likelihood(py::module_& m);
void bind_trackers(py::module_& m);
}  // namespace swarmtrack::bindings

PYBIND11_MODULE(_core, m) {
  m.doc() = "swarmtrack C++ core (pybind11 bindings)";
  m.def("hardware_threads", &swarmtrack::ThreadPool::hardware_threads);
  m.def("kernel_level", &swarmtrack::outline::kernel_level,
        "The instruction-set level of the likelihood kernels chosen for this CPU (x86-64-v2/v3/v4 or portable)");
  swarmtrack::bindings::bind_body_model(m);
  swarmtrack::bindings::bind_bmp_file(m);
  swarmtrack::bindings::bind_camera(m);
  swarmtrack::bindings::bind_features(m);
  swarmtrack::bindings::bind_frame_reader(m);
  swarmtrack::bindings::bind_likelihood(m);
  swarmtrack::bindings::bind_trackers(m);
}
