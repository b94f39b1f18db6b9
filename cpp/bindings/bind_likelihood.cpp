#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>


#include "arrays.hpp"
#include "options.hpp"
#include "swarmtrack/likelihood.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {

void bind_likelihood(py::module_& m) {
  {
    OptionsBinder<LikelihoodOptions> b(m, "LikelihoodOptions", "Sampling and terms of the likelihood (see likelihood.hpp).");
    b.field<double>("edge_step_px", [](LikelihoodOptions& o) -> double& { return o.edge_step_px; })
        .field<double>("silhouette_grid_px", [](LikelihoodOptions& o) -> double& { return o.silhouette_grid_px; })
        .field<bool>("use_edges", [](LikelihoodOptions& o) -> bool& { return o.use_edges; })
        .field<bool>("use_silhouettes", [](LikelihoodOptions& o) -> bool& { return o.use_silhouettes; })
        .field<bool>("self_occlusion", [](LikelihoodOptions& o) -> bool& { return o.self_occlusion; })
        .field<double>("edge_cost_exponent", [](LikelihoodOptions& o) -> double& { return o.edge_cost_exponent; })
        .field<double>("silhouette_cost_exponent",
                       [](LikelihoodOptions& o) -> double& { return o.silhouette_cost_exponent; })
        .field<double>("foreground_weight", [](LikelihoodOptions& o) -> double& { return o.foreground_weight; })
        .field<double>("foreground_grid_px", [](LikelihoodOptions& o) -> double& { return o.foreground_grid_px; })
        .field<int>("foreground_points", [](LikelihoodOptions& o) -> int& { return o.foreground_points; })
        .field<double>("keypoint_weight", [](LikelihoodOptions& o) -> double& { return o.keypoint_weight; })
        .field<double>("keypoint_sigma_px", [](LikelihoodOptions& o) -> double& { return o.keypoint_sigma_px; })
        .field<double>("floor_weight", [](LikelihoodOptions& o) -> double& { return o.floor_weight; })
        .field<double>("floor_z", [](LikelihoodOptions& o) -> double& { return o.floor_z; })
        .field<double>("floor_scale_mm", [](LikelihoodOptions& o) -> double& { return o.floor_scale_mm; })
        .field<int>("threads", [](LikelihoodOptions& o) -> int& { return o.threads; });
    b.finish([](const LikelihoodOptions& o) { o.validate(); });
  }

  py::class_<Likelihood, std::shared_ptr<Likelihood>>(m, "Likelihood", "Edge + silhouette log-likelihood (Eq. 1-3).")
      .def(py::init<const BodyModel&, const std::vector<Camera>&, const LikelihoodOptions&>(), py::arg("body"),
           py::arg("cameras"), py::arg("options") = LikelihoodOptions())
      .def_property_readonly("options", &Likelihood::options)
      .def_property_readonly("threads", &Likelihood::threads)
      .def_property_readonly("cameras", &Likelihood::cameras)
      .def("set_observation", [](Likelihood& l, std::shared_ptr<Observation> obs) { l.set_observation(obs); },
           py::arg("observation"))
      .def("evaluate", [](const Likelihood& l, const py::handle& poses) {
        const auto q = checked_matrix(poses, "poses", kDof, true);
        py::array_t<double> out(q.shape(0));
        double* dst = out.mutable_data();
        {
          py::gil_scoped_release release;
          l.evaluate(as_map(q), dst);
        }
        return out;
      }, py::arg("poses"), "(n, 31) -> (n,) log-likelihoods -sum_c (w_e + w_s)")
      .def("terms", [](const Likelihood& l, const py::handle& pose) {
        const Eigen::VectorXd q = checked_vector(pose, "pose", kDof);
        py::array_t<double> out({static_cast<py::ssize_t>(l.cameras()), py::ssize_t{Likelihood::kTermColumns}});
        l.terms(q.data(), out.mutable_data());
        return out;
      }, py::arg("pose"), "(cameras, 6): w_e, w_s, edge sample count, silhouette sample count, w_f (the foreground term), "
         "w_k (the keypoint term)")
      .def("sample_points", [](const Likelihood& l, const py::handle& pose) {
        const Eigen::VectorXd q = checked_vector(pose, "pose", kDof);
        const SamplePoints s = l.sample_points(q.data());
        auto convert = [](const auto& per_camera, const auto& used) {
          py::list cams;
          for (std::size_t c = 0; c < per_camera.size(); ++c) {
            py::list limbs;
            for (int k = 0; k < kLimbs; ++k) {
              const auto& v = per_camera[c][k];
              py::array_t<double> pts({static_cast<py::ssize_t>(v.size() / 2), py::ssize_t{2}});
              std::copy(v.begin(), v.end(), pts.mutable_data());
              py::array_t<bool> flags(static_cast<py::ssize_t>(used[c][k].size()));
              for (std::size_t i = 0; i < used[c][k].size(); ++i) flags.mutable_data()[i] = used[c][k][i];
              limbs.append(py::make_tuple(pts, flags));
            }
            cams.append(limbs);
          }
          return cams;
        };
        return py::dict(py::arg("edge") = convert(s.edge, s.edge_used),
                        py::arg("silhouette") = convert(s.silhouette, s.silhouette_used));
      }, py::arg("pose"),
         "{'edge'|'silhouette': [camera][limb] -> ((k, 2) pixels, (k,) counted)} for one pose");
}

}  // namespace swarmtrack::bindings
