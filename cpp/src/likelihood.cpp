#include "swarmtrack/likelihood.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {

using Eigen::Vector3d;

// (1 - v / 255)^2 for every map value v.
struct SquaredMissTable {
  float value[256];
  SquaredMissTable() {
    for (int v = 0; v < 256; ++v) {
      const double p = v / 255.0;
      value[v] = static_cast<float>((1 - p) * (1 - p));
    }
  }
};
const SquaredMissTable kMiss;

// One limb as seen by one camera: contour end points in pixels, axis depths, visibility.
struct LimbView {
  double a0u, a0v, a1u, a1v;  // bottom end (z = 0): the two contour points
  double b0u, b0v, b1u, b1v;  // top end (z = cone length)
  double depth_a, depth_b, mean_depth;
  bool ok;
};

struct NoSink {
  static constexpr bool kRecords = false;
  void edge(int, int, double, double, bool) {}
  void silhouette(int, int, double, double, bool) {}
  void camera(int, double, double, double, double) {}
};

struct RecordingSink {
  static constexpr bool kRecords = true;
  SamplePoints points;
  std::vector<double> terms;
  explicit RecordingSink(int cameras) : points(), terms(4 * cameras, 0.0) {
    points.edge.resize(cameras), points.silhouette.resize(cameras);
    points.edge_used.resize(cameras), points.silhouette_used.resize(cameras);
  }
  void edge(int c, int l, double u, double v, bool used) {
    points.edge[c][l].push_back(u), points.edge[c][l].push_back(v), points.edge_used[c][l].push_back(used);
  }
  void silhouette(int c, int l, double u, double v, bool used) {
    points.silhouette[c][l].push_back(u), points.silhouette[c][l].push_back(v);
    points.silhouette_used[c][l].push_back(used);
  }
  void camera(int c, double we, double ws, double ne, double ns) {
    terms[4 * c] = we, terms[4 * c + 1] = ws, terms[4 * c + 2] = ne, terms[4 * c + 3] = ns;
  }
};

inline float miss_at(const std::uint8_t* map, int w, int h, double u, double v) {
  if (u >= -0.5 && v >= -0.5 && u < w - 0.5 && v < h - 0.5)
    return kMiss.value[map[static_cast<int>(v + 0.5) * w + static_cast<int>(u + 0.5)]];
  return 1.f;  // outside the image: no edge, background
}

// Pixel of a world point, false when behind the camera or where the lens model folds back.
inline bool project_checked(const Camera& cam, double max_r2, const Vector3d& world, double& u, double& v) {
  const Vector3d c = cam.p_in_cam(world);
  if (!(c.z() >= Camera::kMinDepth)) return false;
  const double x = c.x() / c.z(), y = c.y() / c.z();
  if (x * x + y * y > max_r2) return false;
  cam.distort_and_map(x, y, u, v);
  return true;
}

inline bool inside_quad(const LimbView& q, double u, double v) {
  // Vertices in loop order A0, B0, B1, A1; inside when all edge cross products share a sign.
  const double xs[4] = {q.a0u, q.b0u, q.b1u, q.a1u}, ys[4] = {q.a0v, q.b0v, q.b1v, q.a1v};
  int pos = 0, neg = 0;
  for (int i = 0; i < 4; ++i) {
    const int j = (i + 1) & 3;
    const double cross = (xs[j] - xs[i]) * (v - ys[i]) - (ys[j] - ys[i]) * (u - xs[i]);
    pos += cross > 0, neg += cross < 0;
  }
  return pos == 4 || neg == 4;
}

int capped_count(double length, double step, int cap) {
  const double n = std::ceil(length / step);
  return n < 1 ? 1 : (n > cap ? cap : static_cast<int>(n));
}

}  // namespace

void LikelihoodOptions::validate() const {
  if (!(std::isfinite(edge_step_px) && edge_step_px >= 0.5))
    throw std::invalid_argument("edge_step_px must be >= 0.5, got " + std::to_string(edge_step_px));
  if (!(std::isfinite(silhouette_grid_px) && silhouette_grid_px >= 0.5))
    throw std::invalid_argument("silhouette_grid_px must be >= 0.5, got " + std::to_string(silhouette_grid_px));
  if (!use_edges && !use_silhouettes) throw std::invalid_argument("use_edges and use_silhouettes are both off");
  if (threads < 0) throw std::invalid_argument("threads must be >= 0");
}

double monotonic_distortion_r2(const Camera& camera) {
  const auto& k = camera.params().dist;
  // d/dr [r (1 + k1 r^2 + k2 r^4 + k3 r^6)] = 1 + 3 k1 r^2 + 5 k2 r^4 + 7 k3 r^6; first zero in r^2.
  const double limit = 100.0;  // |x|, |y| up to 10: far beyond any real lens's field of view
  double prev = 0;
  for (int i = 1; i <= 100000; ++i) {
    const double r2 = limit * i / 100000;
    if (1 + r2 * (3 * k[0] + r2 * (5 * k[1] + r2 * 7 * k[4])) <= 0) return prev;
    prev = r2;
  }
  return limit;
}

Likelihood::Likelihood(const BodyModel& model, const std::vector<Camera>& cameras, const LikelihoodOptions& options)
    : model_(model), cameras_(cameras), options_(options) {
  options.validate();
  if (cameras.empty()) throw std::invalid_argument("likelihood: need at least one camera");
  for (const Camera& c : cameras_) {
    centres_.push_back(c.centre_in_world());
    max_r2_.push_back(monotonic_distortion_r2(c));
  }
  pool_ = std::make_unique<ThreadPool>(options.threads);
}

Likelihood::~Likelihood() = default;

int Likelihood::threads() const { return pool_->size(); }

void Likelihood::set_observation(std::shared_ptr<const Observation> obs) {
  if (!obs) throw std::invalid_argument("set_observation: observation is empty");
  if (static_cast<int>(obs->cameras.size()) != cameras())
    throw std::invalid_argument("set_observation: observation has " + std::to_string(obs->cameras.size()) +
                                " cameras, the likelihood " + std::to_string(cameras()));
  for (int c = 0; c < cameras(); ++c) {
    const FeatureMaps& m = obs->cameras[c];
    const auto& p = cameras_[c].params();
    const std::size_t P = static_cast<std::size_t>(m.width) * m.height;
    if (m.width <= 0 || m.height <= 0 || m.edge.size() != P || m.silhouette.size() != P)
      throw std::invalid_argument("set_observation: camera " + std::to_string(c) + ": malformed feature maps");
    if ((p.width > 0 && p.width != m.width) || (p.height > 0 && p.height != m.height))
      throw std::invalid_argument("set_observation: camera " + std::to_string(c) + ": maps are " +
                                  std::to_string(m.width) + "x" + std::to_string(m.height) + ", camera is " +
                                  std::to_string(p.width) + "x" + std::to_string(p.height));
  }
  observation_ = std::move(obs);
}

void Likelihood::require_observation() const {
  if (!observation_) throw std::invalid_argument("likelihood: call set_observation first");
}

template <typename Sink>
double Likelihood::evaluate_with(const double* q, Workspace& ws, Sink& sink) const {
  forward_kinematics(model_, q, ws);
  const BodyShape& shape = model_.shape();
  const bool occlusion = options_.self_occlusion;
  double total = 0;
  for (int c = 0; c < cameras(); ++c) {
    const Camera& cam = cameras_[c];
    const FeatureMaps& maps = observation_->cameras[c];
    const int W = maps.width, H = maps.height;
    const int cap = static_cast<int>(std::ceil(2 * std::hypot(W, H) / std::min(options_.edge_step_px,
                                                                                 options_.silhouette_grid_px)));
    const Vector3d& eye = centres_[c];
    LimbView views[kLimbs];
    for (int l = 0; l < kLimbs; ++l) {
      const RigidFrame& f = ws.limb[l];
      const LimbShape& s = shape.limbs[l];
      LimbView& lv = views[l];
      const double z[2] = {0.0, model_.cone_length(l)}, r[2] = {s.bottom_radius, s.top_radius};
      double* out[2][4] = {{&lv.a0u, &lv.a0v, &lv.a1u, &lv.a1v}, {&lv.b0u, &lv.b0v, &lv.b1u, &lv.b1v}};
      double depth[2];
      lv.ok = true;
      for (int e = 0; e < 2; ++e) {
        const Vector3d centre = f.t + z[e] * f.R.col(2);
        const Vector3d view = centre - eye;
        // Tangency of the viewing ray on the end ellipse (a cos t, b sin t): (cos t, sin t) ~ (dy a, -dx b).
        const double a = r[e] * s.x_scale, b = r[e] * s.y_scale;
        const double dx = f.R.col(0).dot(view), dy = f.R.col(1).dot(view);
        double ct = dy * a, st = -dx * b;
        const double norm = std::hypot(ct, st);
        if (norm > 0) ct /= norm, st /= norm; else ct = 1, st = 0;
        const Vector3d offset = (a * ct) * f.R.col(0) + (b * st) * f.R.col(1);
        lv.ok = lv.ok && project_checked(cam, max_r2_[c], centre + offset, *out[e][0], *out[e][1]) &&
                project_checked(cam, max_r2_[c], centre - offset, *out[e][2], *out[e][3]);
        depth[e] = cam.p_in_cam(centre).z();
      }
      lv.depth_a = depth[0], lv.depth_b = depth[1], lv.mean_depth = 0.5 * (depth[0] + depth[1]);
    }

    auto hidden = [&](int l, double u, double v, double depth) {
      if (!occlusion) return false;
      for (int m = 0; m < kLimbs; ++m)
        if (m != l && !model_.adjacent(l, m) && views[m].ok && views[m].mean_depth < depth &&
            inside_quad(views[m], u, v))
          return true;
      return false;
    };

    double edge_sum = 0, sil_sum = 0;
    long edge_n = 0, sil_n = 0;
    for (int l = 0; l < kLimbs; ++l) {
      const LimbView& lv = views[l];
      if (!lv.ok) {  // behind the camera or outside the lens model: counts as outside
        edge_sum += 2, edge_n += 2, sil_sum += 1, sil_n += 1;
        continue;
      }
      if (options_.use_edges) {
        const double lines[2][4] = {{lv.a0u, lv.a0v, lv.b0u, lv.b0v}, {lv.a1u, lv.a1v, lv.b1u, lv.b1v}};
        for (const auto& ln : lines) {
          const double du = ln[2] - ln[0], dv = ln[3] - ln[1];
          const int n = capped_count(std::hypot(du, dv), options_.edge_step_px, cap);
          const double su = du / n, sv = dv / n;
          for (int k = 0; k < n; ++k) {
            const double t = (k + 0.5) / n;
            const double u = ln[0] + (k + 0.5) * su, v = ln[1] + (k + 0.5) * sv;
            const bool skip = hidden(l, u, v, lv.depth_a + t * (lv.depth_b - lv.depth_a));
            if (Sink::kRecords) sink.edge(c, l, u, v, !skip);
            if (skip) continue;
            edge_sum += miss_at(maps.edge.data(), W, H, u, v);
            ++edge_n;
          }
        }
      }
      if (options_.use_silhouettes) {
        const double len = std::hypot(0.5 * (lv.b0u + lv.b1u - lv.a0u - lv.a1u), 0.5 * (lv.b0v + lv.b1v - lv.a0v - lv.a1v));
        const double width = 0.5 * (std::hypot(lv.a0u - lv.a1u, lv.a0v - lv.a1v) + std::hypot(lv.b0u - lv.b1u, lv.b0v - lv.b1v));
        const int na = capped_count(len, options_.silhouette_grid_px, cap);
        const int nw = capped_count(width, options_.silhouette_grid_px, cap);
        for (int i = 0; i < na; ++i) {
          const double t = (i + 0.5) / na;
          const double lu = lv.a0u + t * (lv.b0u - lv.a0u), lvv = lv.a0v + t * (lv.b0v - lv.a0v);
          const double ru = lv.a1u + t * (lv.b1u - lv.a1u), rv = lv.a1v + t * (lv.b1v - lv.a1v);
          const double depth = lv.depth_a + t * (lv.depth_b - lv.depth_a);
          for (int j = 0; j < nw; ++j) {
            const double s = (j + 0.5) / nw;
            const double u = lu + s * (ru - lu), v = lvv + s * (rv - lvv);
            const bool skip = hidden(l, u, v, depth);
            if (Sink::kRecords) sink.silhouette(c, l, u, v, !skip);
            if (skip) continue;
            sil_sum += miss_at(maps.silhouette.data(), W, H, u, v);
            ++sil_n;
          }
        }
      }
    }
    const double we = options_.use_edges && edge_n ? edge_sum / edge_n : 0.0;
    const double wsil = options_.use_silhouettes && sil_n ? sil_sum / sil_n : 0.0;
    sink.camera(c, we, wsil, static_cast<double>(edge_n), static_cast<double>(sil_n));
    total += we + wsil;
  }
  return -total;
}

double Likelihood::evaluate_one(const double* q, Workspace& ws) const {
  require_observation();
  NoSink sink;
  return evaluate_with(q, ws, sink);
}

void Likelihood::evaluate(const Eigen::Ref<const RowMatrixXd>& poses, double* out) const {
  require_observation();
  pool_->run(static_cast<std::size_t>(poses.rows()), [&](std::size_t begin, std::size_t end, int) {
    Workspace ws;
    NoSink sink;
    for (std::size_t i = begin; i < end; ++i) out[i] = evaluate_with(poses.row(static_cast<Eigen::Index>(i)).data(), ws, sink);
  }, 8);
}

void Likelihood::terms(const double* q, double* out) const {
  require_observation();
  Workspace ws;
  RecordingSink sink(cameras());
  evaluate_with(q, ws, sink);
  std::copy(sink.terms.begin(), sink.terms.end(), out);
}

SamplePoints Likelihood::sample_points(const double* q) const {
  require_observation();
  Workspace ws;
  RecordingSink sink(cameras());
  evaluate_with(q, ws, sink);
  return std::move(sink.points);
}

}  // namespace swarmtrack
