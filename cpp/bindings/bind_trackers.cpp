#include <pybind11/eigen.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "options.hpp"
#include "swarmtrack/search/annealed_particle_filter.hpp"
#include "swarmtrack/search/annealed_pso.hpp"
#include "swarmtrack/search/particle_filter.hpp"
#include "swarmtrack/search/sequential_pso.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {
namespace {

// The fields every strategy has, reached through common(T&) -> CommonOptions&.
template <typename T, typename Common>
void common_fields(OptionsBinder<T>& b, Common common) {
  b.template field<std::uint64_t>("seed", [common](T& o) -> std::uint64_t& { return common(o).seed; })
      .template field<int>("budget", [common](T& o) -> int& { return common(o).budget; })
      .custom("dynamics",
              [common](T& o, const py::handle& v) {
                const std::string s = py::str(v);
                if (s == "first_order") common(o).dynamics = Dynamics::kFirstOrder;
                else if (s == "zero_order") common(o).dynamics = Dynamics::kZeroOrder;
                else if (s == "first_order_position") common(o).dynamics = Dynamics::kFirstOrderPosition;
                else if (s == "first_order_horizontal") common(o).dynamics = Dynamics::kFirstOrderHorizontal;
                else
                  throw py::value_error("dynamics must be 'first_order', 'zero_order', 'first_order_position' or "
                                        "'first_order_horizontal', got '" + s + "'");
              },
              [common](const T& o) {
                switch (common(const_cast<T&>(o)).dynamics) {
                  case Dynamics::kFirstOrder: return py::str("first_order");
                  case Dynamics::kZeroOrder: return py::str("zero_order");
                  case Dynamics::kFirstOrderHorizontal: return py::str("first_order_horizontal");
                  default: return py::str("first_order_position");
                }
              });
}

template <typename T, typename Swarm>
void swarm_fields(OptionsBinder<T>& b, Swarm swarm) {
  common_fields(b, [swarm](T& o) -> CommonOptions& { return swarm(o).common; });
  b.template field<int>("particles", [swarm](T& o) -> int& { return swarm(o).particles; })
      .template field<double>("p0_scale", [swarm](T& o) -> double& { return swarm(o).p0_scale; })
      .template field<double>("clamp_fraction", [swarm](T& o) -> double& { return swarm(o).clamp_fraction; })
      .template field<double>("root_first", [swarm](T& o) -> double& { return swarm(o).root_first; })
      .template field<double>("crossover_rate", [swarm](T& o) -> double& { return swarm(o).crossover_rate; })
      .template field<int>("neighbours", [swarm](T& o) -> int& { return swarm(o).neighbours; })
      .template field<double>("part_spread_rate", [swarm](T& o) -> double& { return swarm(o).part_spread_rate; })
      .template field<double>("part_spread_scale", [swarm](T& o) -> double& { return swarm(o).part_spread_scale; })
      .template field<bool>("early_stop", [swarm](T& o) -> bool& { return swarm(o).early_stop; })
      .template field<double>("stop_tolerance", [swarm](T& o) -> double& { return swarm(o).stop_tolerance; })
      .template field<int>("stop_patience", [swarm](T& o) -> int& { return swarm(o).stop_patience; })
      .template field<int>("min_iterations", [swarm](T& o) -> int& { return swarm(o).min_iterations; });
}

MotionPrior to_prior(const py::handle& obj) {
  MotionPrior p;
  if (!py::hasattr(obj, "max_abs_diff") || !py::hasattr(obj, "std"))
    throw py::value_error("motion_prior: expected an object with max_abs_diff and std (swarmtrack.datasets.MotionPrior)");
  p.max_abs_diff = checked_vector(obj.attr("max_abs_diff"), "motion_prior.max_abs_diff", kDof);
  p.std = checked_vector(obj.attr("std"), "motion_prior.std", kDof);
  p.validate();
  return p;
}

py::array_t<double> vector_array(const Eigen::VectorXd& v) {
  py::array_t<double> out(v.size());
  std::copy(v.data(), v.data() + v.size(), out.mutable_data());
  return out;
}

template <typename TrackerT, typename Options>
void bind_tracker(py::module_& m, const char* name, const char* doc) {
  py::class_<TrackerT, Tracker>(m, name, doc)
      .def(py::init([](std::shared_ptr<Likelihood> lik, const py::handle& prior, const Options& options) {
             return std::make_unique<TrackerT>(std::move(lik), to_prior(prior), options);
           }),
           py::arg("likelihood"), py::arg("motion_prior"), py::arg("options") = Options(),
           py::keep_alive<1, 2>())
      .def_property_readonly("options", &TrackerT::options);
}

}  // namespace

void bind_trackers(py::module_& m) {
  {
    OptionsBinder<PfOptions> b(m, "PfOptions", "PF (Condensation) options: budget = particles.");
    common_fields(b, [](PfOptions& o) -> CommonOptions& { return o.common; });
    b.field<int>("max_redraws", [](PfOptions& o) -> int& { return o.common.max_redraws; })
        .field<bool>("reflect_at_limits", [](PfOptions& o) -> bool& { return o.common.reflect_at_limits; })
        .field<double>("noise_scale", [](PfOptions& o) -> double& { return o.noise_scale; })
        .field<double>("beta", [](PfOptions& o) -> double& { return o.beta; })
        .field<double>("survival_rate", [](PfOptions& o) -> double& { return o.survival_rate; })
        .field<double>("crossover_rate", [](PfOptions& o) -> double& { return o.crossover_rate; });
    b.finish([](const PfOptions& o) { o.validate(); });
  }
  {
    OptionsBinder<ApfOptions> b(m, "ApfOptions", "APF options: budget = layers x particles per layer.");
    common_fields(b, [](ApfOptions& o) -> CommonOptions& { return o.common; });
    b.field<int>("max_redraws", [](ApfOptions& o) -> int& { return o.common.max_redraws; })
        .field<bool>("reflect_at_limits", [](ApfOptions& o) -> bool& { return o.common.reflect_at_limits; })
        .field<int>("layers", [](ApfOptions& o) -> int& { return o.layers; })
        .field<double>("survival_rate", [](ApfOptions& o) -> double& { return o.survival_rate; })
        .field<double>("covariance_decay", [](ApfOptions& o) -> double& { return o.covariance_decay; })
        .field<double>("p0_scale", [](ApfOptions& o) -> double& { return o.p0_scale; })
        .field<bool>("crossover", [](ApfOptions& o) -> bool& { return o.crossover; })
        .field<double>("crossover_rate", [](ApfOptions& o) -> double& { return o.crossover_rate; });
    b.finish([](const ApfOptions& o) { o.validate(); });
  }
  {
    OptionsBinder<PsoOptions> b(m, "PsoOptions", "PSOPF options: max iterations = budget / particles.");
    swarm_fields(b, [](PsoOptions& o) -> SwarmOptions& { return o.swarm; });
    b.field<double>("chi", [](PsoOptions& o) -> double& { return o.chi; })
        .field<double>("c1", [](PsoOptions& o) -> double& { return o.c1; })
        .field<double>("c2", [](PsoOptions& o) -> double& { return o.c2; });
    b.finish([](const PsoOptions& o) { o.validate(); });
  }
  {
    OptionsBinder<ApsoOptions> b(m, "ApsoOptions", "APSOPF options: max iterations M = budget / particles.");
    swarm_fields(b, [](ApsoOptions& o) -> SwarmOptions& { return o.swarm; });
    b.field<double>("alpha0", [](ApsoOptions& o) -> double& { return o.alpha0; })
        .field<double>("beta0", [](ApsoOptions& o) -> double& { return o.beta0; });
    b.finish([](const ApsoOptions& o) { o.validate(); });
  }

  py::class_<Estimate>(m, "Estimate", "One frame's result of a tracker.")
      .def_readonly("frame", &Estimate::frame)
      .def_readonly("particles", &Estimate::particles, "(N, 31) particles, or personal bests for the PSO variants")
      .def_property_readonly("weights", [](const Estimate& e) { return vector_array(e.weights); })
      .def_property_readonly("log_likelihoods", [](const Estimate& e) { return vector_array(e.log_likelihoods); })
      .def_property_readonly("mean_pose", [](const Estimate& e) { return vector_array(e.mean_pose); })
      .def_property_readonly("best_pose", [](const Estimate& e) { return vector_array(e.best_pose); })
      .def_property_readonly("shift", [](const Estimate& e) { return vector_array(e.shift); },
                             "(31,) the motion model's predicted change of the pose this frame (zero-order: zeros)")
      .def_readonly("best_log_likelihood", &Estimate::best_log_likelihood)
      .def_readonly("evaluations", &Estimate::evaluations, "likelihood values the search used (its budget)")
      .def_readonly("computed_evaluations", &Estimate::computed_evaluations,
                    "of which computed; the rest were exact copies (a PSO particle replaced by a valid one)")
      .def_readonly("iterations", &Estimate::iterations)
      .def_readonly("betas", &Estimate::betas)
      .def_readonly("survival_rates", &Estimate::survival_rates)
      .def_readonly("best_per_iteration", &Estimate::best_per_iteration)
      .def_readonly("ess", &Estimate::ess)
      .def_readonly("seconds", &Estimate::seconds)
      .def_readonly("likelihood_seconds", &Estimate::likelihood_seconds)
      .def("__repr__", [](const Estimate& e) {
        return "Estimate(frame=" + std::to_string(e.frame) + ", evaluations=" + std::to_string(e.evaluations) +
               ", iterations=" + std::to_string(e.iterations) + ", best_log_likelihood=" +
               std::to_string(e.best_log_likelihood) + ")";
      });

  py::class_<Tracker>(m, "Tracker", "A search strategy over the shared likelihood (PF, APF, PSOPF, APSOPF).")
      .def_property_readonly("name", &Tracker::name)
      .def_property_readonly("frame", &Tracker::frame)
      .def_property_readonly("particle_count", &Tracker::particle_count)
      .def("initialise", [](Tracker& t, const py::handle& poses) {
        py::array a = numeric_array(poses, "pose");
        if (a.ndim() == 1) a = a.attr("reshape")(1, -1);
        const auto q = checked_matrix(a, "pose", kDof, true);
        t.initialise(as_map(q));
      }, py::arg("pose"), "one start pose (31,) or particles (N, 31)")
      .def("step", [](Tracker& t, std::shared_ptr<Observation> obs) {
        py::gil_scoped_release release;
        return t.step(obs);
      }, py::arg("observation"), "track one frame: sets the likelihood's observation and searches");

  bind_tracker<ParticleFilter, PfOptions>(m, "PF", "Condensation particle filter (Isard & Blake 1998).");
  bind_tracker<AnnealedParticleFilter, ApfOptions>(m, "APF", "Annealed particle filter (Deutscher & Reid 2005).");
  bind_tracker<SequentialPSO, PsoOptions>(m, "PSOPF", "Sequential PSO particle filter (Zhang et al. 2008).");
  bind_tracker<AnnealedPSO, ApsoOptions>(m, "APSOPF", "Annealed PSO particle filter (Zhang et al. 2010).");
  m.def("apf_beta_for_survival", [](const Eigen::VectorXd& l, double rate) {
    return AnnealedParticleFilter::beta_for_survival(l, rate);
  }, py::arg("log_likelihoods"), py::arg("rate"));
  m.def("philox4x32_10", [](std::array<std::uint32_t, 4> c, std::uint32_t k0, std::uint32_t k1) {
    return philox4x32_10(c, k0, k1);
  }, py::arg("counter"), py::arg("k0"), py::arg("k1"), "the raw counter-based generator, for cross-checks");
  m.def("philox_normals", [](std::array<std::uint32_t, 4> c, std::uint32_t k0, std::uint32_t k1, int blocks) {
    if (blocks < 1 || blocks > kMaxNormalBlocks)
      throw std::invalid_argument("blocks must be in [1, " + std::to_string(kMaxNormalBlocks) + "]");
    std::vector<double> z(4 * static_cast<std::size_t>(blocks));
    philox_normals(k0, k1, c[0], c[1], c[2], c[3], blocks, z.data());
    return z;
  }, py::arg("counter"), py::arg("k0"), py::arg("k1"), py::arg("blocks"),
     "the standard normals of blocks 0 .. blocks - 1 (block index in counter[3]'s low 16 bits), for cross-checks");
}

}  // namespace swarmtrack::bindings
