#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.hpp"
#include "swarmtrack/body_model.hpp"
#include "swarmtrack/pose_diagnostics.hpp"
#include "thread_pools.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {
namespace {

BodyModel make_model(const py::handle& limbs, const py::handle& lengths, const py::handle& motion_std,
                     const py::handle& lower, const py::handle& upper, double tolerance_mm,
                     const std::optional<std::vector<int>>& periodic_dofs) {
  const auto limb_table = checked_matrix(limbs, "limbs", 4, true);
  if (limb_table.shape(0) != kLimbs) throw py::value_error("limbs: expected shape (10, 4)");
  BodyShape shape;
  auto l = limb_table.unchecked<2>();
  for (int i = 0; i < kLimbs; ++i) shape.limbs[i] = {l(i, 0), l(i, 1), l(i, 2), l(i, 3)};
  const Eigen::VectorXd len = checked_vector(lengths, "lengths", kLengths);
  for (int k = 0; k < kLengths; ++k) shape.lengths[k] = len[k];
  PoseParameters params;
  params.motion_std = checked_vector(motion_std, "motion_std", kDof);
  params.lower = checked_vector(lower, "lower", kDof);
  params.upper = checked_vector(upper, "upper", kDof);
  return BodyModel(shape, params, tolerance_mm, periodic_dofs);
}

py::array_t<double> limb_table(const BodyModel& m) {
  py::array_t<double> out({kLimbs, 4});
  auto o = out.mutable_unchecked<2>();
  for (int i = 0; i < kLimbs; ++i) {
    const LimbShape& s = m.shape().limbs[i];
    o(i, 0) = s.bottom_radius, o(i, 1) = s.top_radius, o(i, 2) = s.x_scale, o(i, 3) = s.y_scale;
  }
  return out;
}

template <typename Vec>
py::array_t<double> to_array(const Vec& v) {
  py::array_t<double> out(static_cast<py::ssize_t>(v.size()));
  for (py::ssize_t i = 0; i < out.size(); ++i) out.mutable_data()[i] = v[i];
  return out;
}

// Run fn(poses_map, out_ptr) with the GIL released; out has shape (n, tail...).
template <typename T, typename Fn>
py::array_t<T> batch(const py::handle& poses, std::vector<py::ssize_t> tail, Fn fn) {
  const auto q = checked_matrix(poses, "poses", kDof, true);
  std::vector<py::ssize_t> shape{q.shape(0)};
  shape.insert(shape.end(), tail.begin(), tail.end());
  py::array_t<T> out(shape);
  T* dst = out.mutable_data();
  {
    py::gil_scoped_release release;
    fn(as_map(q), dst);
  }
  return out;
}

}  // namespace

void bind_body_model(py::module_& m) {
  py::class_<BodyModel>(m, "BodyModel", "The Brown 31-DOF body model (immutable).")
      .def(py::init(&make_model), py::arg("limbs"), py::arg("lengths"), py::arg("motion_std"), py::arg("lower"),
           py::arg("upper"), py::kw_only(), py::arg("self_intersection_tolerance_mm") = 0.0,
           py::arg("periodic_dofs") = py::none(),
           "limbs (10, 4): bottom radius, top radius, x scale, y scale; lengths (18,) mm; "
           "motion_std, lower, upper (31,) as in PoseParameters.txt; self_intersection_tolerance_mm: how deep "
           "limbs may interpenetrate and the pose still be valid (0: not at all); periodic_dofs: the DOFs that "
           "are angles turning freely (limits kept but not tested, differences and means taken the short way "
           "round); None: the heading q2 when its limits span a whole turn.")
      .def_property_readonly("periodic_dofs", &BodyModel::periodic_dofs, "the periodic DOFs, in order")
      .def_property_readonly("periodic", [](const BodyModel& b) {
        py::array_t<bool> out(kDof);
        for (int d = 0; d < kDof; ++d) out.mutable_data()[d] = b.periodic(d);
        return out;
      }, "(31,) bool: which DOFs are periodic")
      .def_property_readonly("self_intersection_tolerance_mm", &BodyModel::self_intersection_tolerance)
      .def_property_readonly("limbs", &limb_table)
      .def_property_readonly("lengths", [](const BodyModel& b) { return to_array(b.shape().lengths); })
      .def_property_readonly("motion_std", [](const BodyModel& b) { return to_array(b.pose_parameters().motion_std); })
      .def_property_readonly("lower", [](const BodyModel& b) { return to_array(b.pose_parameters().lower); })
      .def_property_readonly("upper", [](const BodyModel& b) { return to_array(b.pose_parameters().upper); })
      .def_property_readonly("cone_lengths", [](const BodyModel& b) {
        std::array<double, kLimbs> c{};
        for (int i = 0; i < kLimbs; ++i) c[i] = b.cone_length(i);
        return to_array(c);
      }, "signed cone length of each limb along its local z (mm; the arms run along -z)")
      .def_property_readonly("tested_pairs", &BodyModel::tested_pairs,
                             "the non-adjacent limb pairs of the self-intersection test")
      .def_property_readonly_static("default_pose_vector", [](py::object) { return to_array(BodyModel::default_pose()); })
      .def("limb_frames", [](const BodyModel& b, const py::handle& poses, int threads) {
        return batch<double>(poses, {kLimbs, 4, 4}, [&](const auto& q, double* out) {
          batch_limb_frames(b, q, out, pool_for(threads));
        });
      }, py::arg("poses"), py::arg("threads") = 0, "(n, 31) -> (n, 10, 4, 4) world_from_limb, mm")
      .def("joint_centres", [](const BodyModel& b, const py::handle& poses, int threads) {
        return batch<double>(poses, {kJoints, 3}, [&](const auto& q, double* out) {
          batch_joint_centres(b, q, out, pool_for(threads));
        });
      }, py::arg("poses"), py::arg("threads") = 0, "(n, 31) -> (n, 16, 3) in the order of joint_names")
      .def("markers", [](const BodyModel& b, const py::handle& poses, int threads) {
        return batch<double>(poses, {kMarkers, 3}, [&](const auto& q, double* out) {
          batch_markers(b, q, out, pool_for(threads));
        });
      }, py::arg("poses"), py::arg("threads") = 0, "(n, 31) -> (n, 15, 3) HumanEva markers, mm")
      .def("within_limits", [](const BodyModel& b, const py::handle& poses) {
        return batch<bool>(poses, {}, [&](const auto& q, bool* out) {
          for (Eigen::Index i = 0; i < q.rows(); ++i) out[i] = within_limits(b, q.row(i).data());
        });
      }, py::arg("poses"))
      .def("self_intersecting", [](const BodyModel& b, const py::handle& poses, int threads) {
        return batch<bool>(poses, {}, [&](const auto& q, bool* out) {
          batch_self_intersecting(b, q, out, pool_for(threads));
        });
      }, py::arg("poses"), py::arg("threads") = 0, "(n, 31) -> (n,) some non-adjacent limbs intersect")
      .def("is_valid", [](const BodyModel& b, const py::handle& poses, int threads) {
        return batch<bool>(poses, {}, [&](const auto& q, bool* out) {
          batch_is_valid(b, q, out, pool_for(threads));
        });
      }, py::arg("poses"), py::arg("threads") = 0, "(n, 31) -> (n,) within joint limits and not self-intersecting")
      .def("pair_depths", [](const BodyModel& b, const py::handle& poses) {
        const auto n_pairs = static_cast<py::ssize_t>(b.tested_pairs().size());
        return batch<double>(poses, {n_pairs}, [&](const auto& q, double* out) {
          Workspace ws;
          for (Eigen::Index i = 0; i < q.rows(); ++i) {
            forward_kinematics(b, q.row(i).data(), ws);
            pair_depths(b, ws, out + i * n_pairs);
          }
        });
      }, py::arg("poses"),
         "(n, 31) -> (n, len(tested_pairs)) mm: the sum of the pair's inscribed radii at the axes' closest points "
         "less their distance (positive: interpenetrating; the test rejects depths above the tolerance)")
      .def("hard_prior_failure", [](const BodyModel& b, const py::handle& pose) {
        const Eigen::VectorXd q = checked_vector(pose, "pose", kDof, false);
        return describe_hard_prior_failure(b, q.data());
      }, py::arg("pose"), "why one pose (31,) fails the hard prior, in one line; '' when it is valid")
      .def("limit_violations", [](const BodyModel& b, const py::handle& pose) {
        const Eigen::VectorXd q = checked_vector(pose, "pose", kDof, false);
        py::list out;
        for (const LimitViolation& v : limit_violations(b, q.data()))
          out.append(py::make_tuple(v.dof, v.value, v.lower, v.upper));
        return out;
      }, py::arg("pose"), "[(dof, value, lower, upper)] of each DOF of one pose (31,) outside its limits")
      .def("limb_penetrations", [](const BodyModel& b, const py::handle& pose) {
        const Eigen::VectorXd q = checked_vector(pose, "pose", kDof, true);
        Workspace ws;
        forward_kinematics(b, q.data(), ws);
        py::list out;
        for (const LimbPenetration& p : limb_penetrations(b, ws)) out.append(py::make_tuple(p.a, p.b, p.depth_mm));
        return out;
      }, py::arg("pose"), "[(limb a, limb b, depth mm)] of the pairs of one pose (31,) the self-intersection "
                          "test rejects, deepest first");

  m.def("default_shape", [] {
    const BodyModel b = BodyModel::default_model();
    return py::make_tuple(limb_table(b), to_array(b.shape().lengths));
  }, "(limbs (10, 4), lengths (18,)) of the built-in adult subject");
  m.def("default_pose_parameters", [] {
    const PoseParameters p = PoseParameters::default_limits();
    return py::make_tuple(to_array(p.motion_std), to_array(p.lower), to_array(p.upper));
  }, "(motion_std, lower, upper) defaults allowing normal human motion");
  m.attr("limb_names") = limb_names();
  m.attr("joint_names") = joint_names();
  m.attr("dof_names") = dof_names();
}

}  // namespace swarmtrack::bindings
