#include "swarmtrack/likelihood.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "swarmtrack/limb_geometry.hpp"
#include "swarmtrack/sample_sums.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {
namespace {


// (1 - v / 255)^2 = (255 - v)^2 / 65025: summed as exact integers (any order gives the same sum),
// divided once per camera.
struct SquaredMissTable {
  std::uint32_t value[256];
  SquaredMissTable() {
    for (int v = 0; v < 256; ++v) value[v] = static_cast<std::uint32_t>((255 - v) * (255 - v));
  }
};
const SquaredMissTable kMiss;
constexpr std::uint32_t kMissOutside = 255 * 255;  // p = 0
constexpr double kMissScale = 255.0 * 255.0;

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

// Sample positions along a segment in 16.16 fixed point: F_k = F_0 + k dF, pixel = F_k >> 16 (the nearest
// pixel: F = floor((u + 0.5) 2^16)). Exact integer steps make every position reproducible (the NumPy
// reference does the same arithmetic) and cost two integer adds per sample.
constexpr double kFixedOne = 65536.0;
struct FixedLine {
  std::int64_t u0, v0, du, dv;
};
inline FixedLine fixed_line(double u, double v, double su, double sv) {
  // First sample at the centre of the first step: (u, v) + (su, sv) / 2.
  return {static_cast<std::int64_t>(std::floor((u + 0.5 * su + 0.5) * kFixedOne)),
          static_cast<std::int64_t>(std::floor((v + 0.5 * sv + 0.5) * kFixedOne)),
          static_cast<std::int64_t>(std::floor(su * kFixedOne + 0.5)),
          static_cast<std::int64_t>(std::floor(sv * kFixedOne + 0.5))};
}
// (255 - v)^2 at a fixed-point position; outside the image counts as v = 0.
inline std::uint32_t miss_at(const std::uint8_t* map, int w, int h, std::int64_t U, std::int64_t V) {
  if (U < 0 || V < 0 || U >= (static_cast<std::int64_t>(w) << 16) || V >= (static_cast<std::int64_t>(h) << 16))
    return kMissOutside;
  return kMiss.value[map[(V >> 16) * w + (U >> 16)]];
}
// Sum of (255 - v)^2 over n samples of a line that may leave the image.
inline std::uint64_t sum_line_checked(const std::uint8_t* map, int w, int h, const FixedLine& f, int n) {
  std::uint64_t sum = 0;
  std::int64_t U = f.u0, V = f.v0;
  for (int k = 0; k < n; ++k, U += f.du, V += f.dv) sum += miss_at(map, w, h, U, V);
  return sum;
}
inline double fixed_u(const FixedLine& f, int k) { return (f.u0 + k * f.du) / kFixedOne - 0.5; }
inline double fixed_v(const FixedLine& f, int k) { return (f.v0 + k * f.dv) / kFixedOne - 0.5; }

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
  for (const Camera& c : cameras_) projectors_.emplace_back(model_, c, monotonic_distortion_r2(c));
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
  caps_.clear();
  for (const FeatureMaps& m : observation_->cameras)
    caps_.push_back(static_cast<int>(std::ceil(2 * std::sqrt(double(m.width) * m.width + double(m.height) * m.height) /
                                               std::min(options_.edge_step_px, options_.silhouette_grid_px))));
}

void Likelihood::require_observation() const {
  if (!observation_) throw std::invalid_argument("likelihood: call set_observation first");
}

template <typename Sink>
double Likelihood::evaluate_with(const Workspace& ws, Sink& sink) const {
  const bool occlusion = options_.self_occlusion;
  double total = 0;
  for (int c = 0; c < cameras(); ++c) {
    const FeatureMaps& maps = observation_->cameras[c];
    const int W = maps.width, H = maps.height;
    const int cap = caps_[c];
    LimbView views[kLimbs];
    projectors_[c].project(ws, views);

    auto hidden = [&](int l, double u, double v, double depth) {
      for (int m = 0; m < kLimbs; ++m)
        if (m != l && !model_.adjacent(l, m) && views[m].ok && views[m].mean_depth < depth &&
            inside_quad(views[m], u, v))
          return true;
      return false;
    };
    const std::uint8_t* edge_map = maps.edge.data();
    const std::uint8_t* sil_map = maps.silhouette.data();
    // A segment whose two ends are inside the image (with a margin for the fixed-point steps) needs no
    // per-sample bounds check.
    auto in_image = [&](double u, double v) {
      constexpr double margin = 0.01;
      return u >= -0.5 + margin && v >= -0.5 + margin && u < W - 0.5 - margin && v < H - 0.5 - margin;
    };
    std::uint64_t edge_sum = 0, sil_sum = 0;
    long edge_n = 0, sil_n = 0;
    SampleSums edge_batch(edge_map, W), sil_batch(sil_map, W);  // lines inside the image, summed in batches
    // Adds the n samples of line f of limb l (edge line or silhouette column, both running from the limb's
    // bottom end to its top end) to sum and count; only self-occlusion and recording need each position.
    auto add_line = [&](bool edge, int l, const FixedLine& f, int n, bool checked, std::uint64_t& sum, long& count) {
      const std::uint8_t* map = edge ? edge_map : sil_map;
      if (!occlusion && !Sink::kRecords) {
        count += n;
        if (checked) {
          sum += sum_line_checked(map, W, H, f, n);
        } else {  // inside the image (widths below 2^15): 32-bit positions suffice
          (edge ? edge_batch : sil_batch)
              .add_line(static_cast<std::int32_t>(f.u0), static_cast<std::int32_t>(f.v0),
                        static_cast<std::int32_t>(f.du), static_cast<std::int32_t>(f.dv), n);
        }
        return;
      }
      const LimbView& lv = views[l];
      for (int k = 0; k < n; ++k) {
        const double u = fixed_u(f, k), v = fixed_v(f, k);
        const bool skip = occlusion && hidden(l, u, v, lv.depth_a + (k + 0.5) / n * (lv.depth_b - lv.depth_a));
        if (Sink::kRecords) edge ? sink.edge(c, l, u, v, !skip) : sink.silhouette(c, l, u, v, !skip);
        if (skip) continue;
        sum += miss_at(map, W, H, f.u0 + k * f.du, f.v0 + k * f.dv);
        ++count;
      }
    };
    for (int l = 0; l < kLimbs; ++l) {
      const LimbView& lv = views[l];
      if (!lv.ok) {  // behind the camera or outside the lens model: counts as outside
        edge_sum += 2 * kMissOutside, edge_n += 2, sil_sum += kMissOutside, sil_n += 1;
        continue;
      }
      const bool a0_in = in_image(lv.a0u, lv.a0v), a1_in = in_image(lv.a1u, lv.a1v);
      const bool b0_in = in_image(lv.b0u, lv.b0v), b1_in = in_image(lv.b1u, lv.b1v);
      if (options_.use_edges) {
        const double lines[2][4] = {{lv.a0u, lv.a0v, lv.b0u, lv.b0v}, {lv.a1u, lv.a1v, lv.b1u, lv.b1v}};
        const bool checked[2] = {!(a0_in && b0_in), !(a1_in && b1_in)};
        for (int side = 0; side < 2; ++side) {
          const double* ln = lines[side];
          const double du = ln[2] - ln[0], dv = ln[3] - ln[1];
          const int n = capped_count(std::sqrt(du * du + dv * dv), options_.edge_step_px, cap);
          add_line(true, l, fixed_line(ln[0], ln[1], du / n, dv / n), n, checked[side], edge_sum, edge_n);
        }
      }
      if (options_.use_silhouettes) {
        const double mu = 0.5 * (lv.b0u + lv.b1u - lv.a0u - lv.a1u), mv = 0.5 * (lv.b0v + lv.b1v - lv.a0v - lv.a1v);
        const double wa = std::sqrt((lv.a0u - lv.a1u) * (lv.a0u - lv.a1u) + (lv.a0v - lv.a1v) * (lv.a0v - lv.a1v));
        const double wb = std::sqrt((lv.b0u - lv.b1u) * (lv.b0u - lv.b1u) + (lv.b0v - lv.b1v) * (lv.b0v - lv.b1v));
        const int na = capped_count(std::sqrt(mu * mu + mv * mv), options_.silhouette_grid_px, cap);
        const int nw = capped_count(0.5 * (wa + wb), options_.silhouette_grid_px, cap);
        const bool checked = !(a0_in && a1_in && b0_in && b1_in);
        // The grid's column j runs along the limb at s = (j + 0.5) / nw across it, from the bottom edge
        // (A0 -> A1) to the top edge (B0 -> B1), with na samples at t = (i + 0.5) / na: long lines, few setups.
        for (int j = 0; j < nw; ++j) {
          const double s = (j + 0.5) / nw;
          const double bu = lv.a0u + s * (lv.a1u - lv.a0u), bv = lv.a0v + s * (lv.a1v - lv.a0v);
          const double tu = lv.b0u + s * (lv.b1u - lv.b0u), tv = lv.b0v + s * (lv.b1v - lv.b0v);
          add_line(false, l, fixed_line(bu, bv, (tu - bu) / na, (tv - bv) / na), na, checked, sil_sum, sil_n);
        }
      }
    }
    edge_sum += edge_batch.total(), sil_sum += sil_batch.total();
    const double we = options_.use_edges && edge_n ? static_cast<double>(edge_sum) / (kMissScale * edge_n) : 0.0;
    const double wsil = options_.use_silhouettes && sil_n ? static_cast<double>(sil_sum) / (kMissScale * sil_n) : 0.0;
    sink.camera(c, we, wsil, static_cast<double>(edge_n), static_cast<double>(sil_n));
    total += we + wsil;
  }
  return -total;
}

double Likelihood::evaluate_one(const double* q, Workspace& ws) const {
  require_observation();
  forward_kinematics(model_, q, ws);
  NoSink sink;
  return evaluate_with(ws, sink);
}

double Likelihood::evaluate_posed(const Workspace& ws) const {
  require_observation();
  NoSink sink;
  return evaluate_with(ws, sink);
}

void Likelihood::evaluate(const Eigen::Ref<const RowMatrixXd>& poses, double* out) const {
  require_observation();
  pool_->run(static_cast<std::size_t>(poses.rows()), [&](std::size_t begin, std::size_t end, int) {
    Workspace ws;
    NoSink sink;
    for (std::size_t i = begin; i < end; ++i) {
      forward_kinematics(model_, poses.row(static_cast<Eigen::Index>(i)).data(), ws);
      out[i] = evaluate_with(ws, sink);
    }
  }, 8);
}

void Likelihood::terms(const double* q, double* out) const {
  require_observation();
  Workspace ws;
  forward_kinematics(model_, q, ws);
  RecordingSink sink(cameras());
  evaluate_with(ws, sink);
  std::copy(sink.terms.begin(), sink.terms.end(), out);
}

SamplePoints Likelihood::sample_points(const double* q) const {
  require_observation();
  Workspace ws;
  forward_kinematics(model_, q, ws);
  RecordingSink sink(cameras());
  evaluate_with(ws, sink);
  return std::move(sink.points);
}

}  // namespace swarmtrack
