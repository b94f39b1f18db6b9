#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <sstream>

#include "arrays.hpp"
#include "swarmtrack/likelihood.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {

void bind_likelihood(py::module_& m) {
  py::class_<LikelihoodOptions>(m, "LikelihoodOptions", "Sampling and terms of the likelihood (see likelihood.hpp).")
      .def(py::init([](double edge_step_px, double silhouette_grid_px, bool use_edges, bool use_silhouettes,
                       bool self_occlusion, int threads) {
             LikelihoodOptions o;
             o.edge_step_px = edge_step_px, o.silhouette_grid_px = silhouette_grid_px;
             o.use_edges = use_edges, o.use_silhouettes = use_silhouettes, o.self_occlusion = self_occlusion;
             o.threads = threads;
             o.validate();
             return o;
           }),
           py::kw_only(), py::arg("edge_step_px") = 5.0, py::arg("silhouette_grid_px") = 10.0,
           py::arg("use_edges") = true, py::arg("use_silhouettes") = true, py::arg("self_occlusion") = false,
           py::arg("threads") = 0)
      .def_readonly("edge_step_px", &LikelihoodOptions::edge_step_px)
      .def_readonly("silhouette_grid_px", &LikelihoodOptions::silhouette_grid_px)
      .def_readonly("use_edges", &LikelihoodOptions::use_edges)
      .def_readonly("use_silhouettes", &LikelihoodOptions::use_silhouettes)
      .def_readonly("self_occlusion", &LikelihoodOptions::self_occlusion)
      .def_readonly("threads", &LikelihoodOptions::threads)
      .def("__repr__", [](const LikelihoodOptions& o) {
        std::ostringstream s;
        s << "LikelihoodOptions(edge_step_px=" << o.edge_step_px << ", silhouette_grid_px=" << o.silhouette_grid_px
          << ", use_edges=" << (o.use_edges ? "True" : "False") << ", use_silhouettes="
          << (o.use_silhouettes ? "True" : "False") << ", self_occlusion=" << (o.self_occlusion ? "True" : "False")
          << ", threads=" << o.threads << ")";
        return s.str();
      });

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
        py::array_t<double> out({static_cast<py::ssize_t>(l.cameras()), py::ssize_t{4}});
        l.terms(q.data(), out.mutable_data());
        return out;
      }, py::arg("pose"), "(cameras, 4): w_e, w_s, edge sample count, silhouette sample count")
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
