#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "arrays.hpp"
#include "swarmtrack/camera.hpp"
#include "thread_pools.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {

using RowMatrix3d = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

void bind_camera(py::module_& m) {
  py::class_<Camera>(m, "Camera", "Bouguet/OpenCV plumb-bob camera; x_cam = R x_world + T (mm).")
      .def(py::init([](double fx, double fy, double cx, double cy, double alpha, const py::handle& dist,
                       const py::handle& R, const py::handle& T, int width, int height) {
             CameraParameters p;
             p.fx = fx, p.fy = fy, p.cx = cx, p.cy = cy, p.alpha = alpha;
             const Eigen::VectorXd d = checked_vector(dist, "dist", 5);
             for (int i = 0; i < 5; ++i) p.dist[i] = d[i];
             // A parameter, not a batch: any memory layout is fine.
             const Eigen::VectorXd r = checked_vector(py::module_::import("numpy").attr("ravel")(R), "R", 9);
             if (py::array(py::module_::import("numpy").attr("asarray")(R)).ndim() != 2)
               throw py::value_error("R: expected a 3x3 matrix");
             p.R = Eigen::Map<const Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>(r.data());
             p.T = checked_vector(T, "T", 3);
             p.width = width, p.height = height;
             return Camera(p);
           }),
           py::kw_only(), py::arg("fx"), py::arg("fy"), py::arg("cx"), py::arg("cy"), py::arg("alpha") = 0.0,
           py::arg("dist") = std::vector<double>(5, 0.0), py::arg("R"), py::arg("T"), py::arg("width") = 0,
           py::arg("height") = 0)
      .def_property_readonly("fx", [](const Camera& c) { return c.params().fx; })
      .def_property_readonly("fy", [](const Camera& c) { return c.params().fy; })
      .def_property_readonly("cx", [](const Camera& c) { return c.params().cx; })
      .def_property_readonly("cy", [](const Camera& c) { return c.params().cy; })
      .def_property_readonly("alpha", [](const Camera& c) { return c.params().alpha; })
      .def_property_readonly("dist", [](const Camera& c) { return c.params().dist; }, "k1 k2 p1 p2 k3")
      .def_property_readonly("R", [](const Camera& c) { return RowMatrix3d(c.params().R); })
      .def_property_readonly("T", [](const Camera& c) { return Eigen::Vector3d(c.params().T); })
      .def_property_readonly("width", [](const Camera& c) { return c.params().width; })
      .def_property_readonly("height", [](const Camera& c) { return c.params().height; })
      .def_property_readonly("K", [](const Camera& c) {
        const auto& p = c.params();
        RowMatrix3d K;
        K << p.fx, p.fx * p.alpha, p.cx, 0, p.fy, p.cy, 0, 0, 1;
        return K;
      }, "OpenCV camera matrix; K[0, 1] = fx * alpha")
      .def_property_readonly("centre", &Camera::centre_in_world, "camera centre in world coordinates, mm")
      .def("p_in_cam", [](const Camera& c, const py::handle& points) {
        const auto p = checked_matrix(points, "points", 3, false);
        py::array_t<double> out({p.shape(0), py::ssize_t{3}});
        auto o = out.mutable_unchecked<2>();
        const auto in = as_map(p);
        for (py::ssize_t i = 0; i < p.shape(0); ++i) {
          const Eigen::Vector3d x = c.p_in_cam(in.row(i).transpose());
          o(i, 0) = x.x(), o(i, 1) = x.y(), o(i, 2) = x.z();
        }
        return out;
      }, py::arg("points"), "(n, 3) world -> (n, 3) camera coordinates, mm")
      .def("project", [](const Camera& c, const py::handle& points, int threads) {
        const auto p = checked_matrix(points, "points", 3, true);
        py::array_t<double> uv({p.shape(0), py::ssize_t{2}});
        py::array_t<bool> in_front(p.shape(0));
        double* uv_ptr = uv.mutable_data();
        bool* front_ptr = in_front.mutable_data();
        {
          py::gil_scoped_release release;
          c.project_batch(as_map(p), uv_ptr, front_ptr, pool_for(threads));
        }
        return py::make_tuple(uv, in_front);
      }, py::arg("points"), py::arg("threads") = 0,
         "(n, 3) world mm -> ((n, 2) pixels, (n,) in front); points behind the camera get pixel -1e6")
      .def("__repr__", [](const Camera& c) {
        const auto& p = c.params();
        std::ostringstream s;
        s << "Camera(fx=" << p.fx << ", fy=" << p.fy << ", cx=" << p.cx << ", cy=" << p.cy << ", size=" << p.width
          << "x" << p.height << ", centre=[" << c.centre_in_world().transpose() << "] mm)";
        return s.str();
      });
}

}  // namespace swarmtrack::bindings
