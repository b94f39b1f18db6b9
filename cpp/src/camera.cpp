#include "swarmtrack/camera.hpp"

#include <Eigen/LU>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {

Camera::Camera(const CameraParameters& params) : p_(params) {
  const double scalars[] = {p_.fx, p_.fy, p_.cx, p_.cy, p_.alpha};
  bool finite = p_.R.allFinite() && p_.T.allFinite();
  for (double x : scalars) finite = finite && std::isfinite(x);
  for (double x : p_.dist) finite = finite && std::isfinite(x);
  if (!finite) throw std::invalid_argument("camera: parameters must be finite (found NaN or inf)");
  if (!(p_.fx > 0 && p_.fy > 0)) {
    std::ostringstream m;
    m << "camera: focal lengths must be positive, got fx = " << p_.fx << ", fy = " << p_.fy;
    throw std::invalid_argument(m.str());
  }
  const double orth = (p_.R * p_.R.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  const double det = p_.R.determinant();
  if (orth > 1e-4 || std::abs(det - 1) > 1e-4) {
    std::ostringstream m;
    m << "camera: R is not a rotation matrix (max |R R^T - I| = " << orth << ", det = " << det << ")";
    throw std::invalid_argument(m.str());
  }
  if (p_.width < 0 || p_.height < 0) throw std::invalid_argument("camera: image size must be >= 0");
}

void Camera::project_batch(const Eigen::Ref<const RowMatrixXd>& points, double* uv, bool* in_front,
                           ThreadPool& pool) const {
  pool.run(static_cast<std::size_t>(points.rows()), [&](std::size_t begin, std::size_t end, int) {
    for (std::size_t i = begin; i < end; ++i) {
      const auto row = points.row(static_cast<Eigen::Index>(i));
      in_front[i] = project(Eigen::Vector3d(row[0], row[1], row[2]), uv[2 * i], uv[2 * i + 1]);
    }
  }, 4096);
}

}  // namespace swarmtrack
