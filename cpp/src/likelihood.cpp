#include "swarmtrack/likelihood.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <stdexcept>
#include <string>

#include "swarmtrack/outline_kernels.hpp"
#include "swarmtrack/sample_cost.hpp"
#include "swarmtrack/sample_sums.hpp"
#include "swarmtrack/thread_pool.hpp"

namespace swarmtrack {

namespace {

struct NoSink {
  static constexpr bool kRecords = false;
  void edge(int, int, double, double, bool) {}
  void silhouette(int, int, double, double, bool) {}
  void camera(int, double, double, double, double, double, double) {}
};

struct RecordingSink {
  static constexpr bool kRecords = true;
  SamplePoints points;
  std::vector<double> terms;
  explicit RecordingSink(int cameras) : points(), terms(Likelihood::kTermColumns * cameras, 0.0) {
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
  void camera(int c, double we, double ws, double ne, double ns, double wf, double wk) {
    double* t = &terms[Likelihood::kTermColumns * c];
    t[0] = we, t[1] = ws, t[2] = ne, t[3] = ns, t[4] = wf, t[5] = wk;
  }
};

// Sample positions along a segment in 16.16 fixed point: F_k = F_0 + k dF, pixel = F_k >> 16 (the nearest
// pixel: F = floor((u + 0.5) 2^16)). Exact integer steps make every position reproducible (the NumPy
// reference does the same arithmetic) and cost two integer adds per sample.
constexpr double kFixedOne = 65536.0;
constexpr int kMaxImageSide = 32767;  // below 2^15, so positions inside an image fit 32 bits
struct FixedLine {
  std::int64_t u0, v0, du, dv;
};
// The cost at a fixed-point position; outside the image counts as v = 0.
inline std::uint32_t cost_at(const SampleCost& cost, const std::uint8_t* map, int w, int h, std::int64_t U,
                             std::int64_t V) {
  if (U < 0 || V < 0 || U >= (static_cast<std::int64_t>(w) << 16) || V >= (static_cast<std::int64_t>(h) << 16))
    return cost.outside();
  return cost.value[map[(V >> 16) * w + (U >> 16)]];
}
// Sum of the cost over n samples of a line that may leave the image.
inline std::uint64_t sum_line_checked(const SampleCost& cost, const std::uint8_t* map, int w, int h,
                                      const FixedLine& f, int n) {
  std::uint64_t sum = 0;
  std::int64_t U = f.u0, V = f.v0;
  for (int k = 0; k < n; ++k, U += f.du, V += f.dv) sum += cost_at(cost, map, w, h, U, V);
  return sum;
}
inline double fixed_u(const FixedLine& f, int k) { return (f.u0 + k * f.du) / kFixedOne - 0.5; }
inline double fixed_v(const FixedLine& f, int k) { return (f.v0 + k * f.dv) / kFixedOne - 0.5; }

// The kernels' lane of camera c's limb l (within the call of c's group of cameras).
inline int lane(int c, int l) { return c % outline::kCamerasPerCall * kLimbs + l; }

// One limb's outline as a quadrilateral, for the self-occlusion test.
struct LimbView {
  double a0u, a0v, a1u, a1v;  // bottom end (z = 0): the two contour points
  double b0u, b0v, b1u, b1v;  // top end (z = cone length)
  double mean_depth;
  bool ok;
};

LimbView limb_view(const outline::Lanes& L, int l) {
  return {L.u[0][0][l], L.v[0][0][l], L.u[0][1][l], L.v[0][1][l], L.u[1][0][l], L.v[1][0][l], L.u[1][1][l],
          L.v[1][1][l], 0.5 * (double{L.depth[0][l]} + L.depth[1][l]), L.ok[l] != 0};
}

// The kernels' input: each limb's world frame, lane by lane, the same for every camera of a call.
void limb_frames(const Workspace& ws, outline::Frames& F) {
  static_assert(outline::kLimbLanes == kLimbs, "one lane per limb and camera");
  for (int l = 0; l < kLimbs; ++l) {
    const RigidFrame& f = ws.limb[l];
    for (int r = 0; r < 3; ++r) {
      for (int c = 0; c < 3; ++c) F.R[3 * r + c][l] = f.R(r, c);
      F.t[r][l] = f.t[r];
    }
  }
  for (int i = 0; i < 12; ++i) {  // fixed-size copies, inlined (a library call each costs more)
    float* row = i < 9 ? F.R[i] : F.t[i - 9];
    for (int k = 1; k < outline::kCamerasPerCall; ++k) std::memcpy(row + k * kLimbs, row, kLimbs * sizeof(float));
    std::memset(row + outline::kLanes, 0, (outline::kLaneSlots - outline::kLanes) * sizeof(float));  // finite padding
  }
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

// One camera's sample sums and counts.
struct CameraSums {
  std::uint64_t edge_sum = 0, sil_sum = 0;
  long edge_n = 0, sil_n = 0;
};

// Eq. 1 and 2 for one camera: w_e and w_s, the mean cost ((1 - p)^2 by default) over its samples (0 for a
// term that is off or has none).
struct CameraTerms {
  double edge, silhouette;
};
CameraTerms camera_terms(const CameraSums& s, bool use_edges, bool use_silhouettes) {
  constexpr double scale = SampleCost::kScale;
  return {use_edges && s.edge_n ? static_cast<double>(s.edge_sum) / (scale * s.edge_n) : 0.0,
          use_silhouettes && s.sil_n ? static_cast<double>(s.sil_sum) / (scale * s.sil_n) : 0.0};
}

// The cost tables of the two terms.
struct TermCosts {
  const SampleCost &edge, &silhouette;
};

// The camera's sums when every sample counts and none is recorded (the search's case): the kernel lists
// the edge lines inside the image for the vector pass without looking at their samples, grid columns
// come from the grid kernel a camera at a time; lines that leave the image take the checked per-sample
// path. The camera's limbs are lanes base to base + kLimbs - 1.
CameraSums camera_sums(const outline::Lanes& L, int base, const FeatureMaps& maps, const TermCosts& costs,
                       bool use_edges, bool use_silhouettes) {
  const int W = maps.width, H = maps.height;
  CameraSums s;
  SampleSums edge_batch(maps.edge.data(), W, costs.edge), sil_batch(maps.silhouette.data(), W, costs.silhouette);
  static_assert(SampleSums::kCapacity >= outline::kListingRoom, "a fresh batch has room for the listing");
  const outline::CameraListing c = outline::list_camera(L, base, use_edges, edge_batch.free_slots());
  edge_batch.commit(c.edge_lines);
  // Limbs behind the camera or outside the lens model count as outside: two edge samples, one silhouette.
  const int unusable = __builtin_popcount(c.unusable);
  s.edge_sum = 2 * std::uint64_t{costs.edge.outside()} * unusable, s.edge_n = 2 * unusable + c.edge_samples;
  s.sil_sum = std::uint64_t{costs.silhouette.outside()} * unusable, s.sil_n = unusable;
  for (int side = 0; side < 2; ++side)
    for (std::uint32_t m = c.edge_outside[side]; m; m &= m - 1) {  // lines that leave the image
      const int l = base + __builtin_ctz(m);
      const FixedLine f{static_cast<std::int64_t>(L.edge_u0[side][l]), static_cast<std::int64_t>(L.edge_v0[side][l]),
                        static_cast<std::int64_t>(L.edge_du[side][l]), static_cast<std::int64_t>(L.edge_dv[side][l])};
      s.edge_sum += sum_line_checked(costs.edge, maps.edge.data(), W, H, f, static_cast<int>(L.edge_n[side][l]));
    }
  s.edge_sum += edge_batch.total();
  if (!use_silhouettes) return s;
  s.sil_n += c.sil_samples;
  for (std::uint32_t m = c.grid_outside; m; m &= m - 1) {
    // A grid crossing the image border (rare): its columns one chunk at a time, checked per sample.
    const int l = base + __builtin_ctz(m);
    const int nw = static_cast<int>(L.grid_nw[l]), na = static_cast<int>(L.grid_na[l]);
    constexpr int kChunk = 64;
    std::int32_t limb[kChunk], column[kChunk];
    float fixed[4][kChunk];
    for (int j0 = 0; j0 < nw; j0 += kChunk) {
      const int count = std::min(kChunk, nw - j0);
      for (int k = 0; k < count; ++k) limb[k] = l, column[k] = j0 + k;
      outline::columns(L, {count, limb, column, fixed[0], fixed[1], fixed[2], fixed[3]});
      for (int k = 0; k < count; ++k) {
        const FixedLine f{static_cast<std::int64_t>(fixed[0][k]), static_cast<std::int64_t>(fixed[1][k]),
                          static_cast<std::int64_t>(fixed[2][k]), static_cast<std::int64_t>(fixed[3][k])};
        s.sil_sum += sum_line_checked(costs.silhouette, maps.silhouette.data(), W, H, f, na);
      }
    }
  }
  if (c.grid_inside) {
    outline::GridCursor at{base, 0};
    while (at.lane < base + kLimbs) {
      if (sil_batch.room() < 8) sil_batch.flush();
      sil_batch.commit(outline::grid_lines(L, base + kLimbs, at, sil_batch.free_slots(), sil_batch.room()));
    }
  }
  s.sil_sum += sil_batch.total();
  return s;
}

}  // namespace

void LikelihoodOptions::validate() const {
  if (!(std::isfinite(edge_step_px) && edge_step_px >= 0.5))
    throw std::invalid_argument("edge_step_px must be >= 0.5, got " + std::to_string(edge_step_px));
  if (!(std::isfinite(silhouette_grid_px) && silhouette_grid_px >= 0.5))
    throw std::invalid_argument("silhouette_grid_px must be >= 0.5, got " + std::to_string(silhouette_grid_px));
  if (!use_edges && !use_silhouettes) throw std::invalid_argument("use_edges and use_silhouettes are both off");
  if (threads < 0) throw std::invalid_argument("threads must be >= 0");
  if (!(std::isfinite(foreground_weight) && foreground_weight >= 0))
    throw std::invalid_argument("foreground_weight must be finite and >= 0, got " + std::to_string(foreground_weight));
  if (!(std::isfinite(foreground_grid_px) && foreground_grid_px >= 1))
    throw std::invalid_argument("foreground_grid_px must be >= 1, got " + std::to_string(foreground_grid_px));
  if (foreground_points < 1)
    throw std::invalid_argument("foreground_points must be >= 1, got " + std::to_string(foreground_points));
  if (!(std::isfinite(keypoint_weight) && keypoint_weight >= 0))
    throw std::invalid_argument("keypoint_weight must be finite and >= 0, got " + std::to_string(keypoint_weight));
  if (!(std::isfinite(keypoint_sigma_px) && keypoint_sigma_px > 0))
    throw std::invalid_argument("keypoint_sigma_px must be finite and > 0, got " + std::to_string(keypoint_sigma_px));
  if (!(std::isfinite(floor_weight) && floor_weight >= 0))
    throw std::invalid_argument("floor_weight must be finite and >= 0, got " + std::to_string(floor_weight));
  if (!std::isfinite(floor_z)) throw std::invalid_argument("floor_z must be finite (mm)");
  if (!(std::isfinite(floor_scale_mm) && floor_scale_mm > 0))
    throw std::invalid_argument("floor_scale_mm must be finite and > 0, got " + std::to_string(floor_scale_mm));
  for (const auto& [name, exponent] : {std::pair{"edge_cost_exponent", edge_cost_exponent},
                                       std::pair{"silhouette_cost_exponent", silhouette_cost_exponent}})
    if (!(std::isfinite(exponent) && exponent > 0 && exponent <= 16))
      throw std::invalid_argument(std::string(name) + " must be in (0, 16], got " + std::to_string(exponent));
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
  edge_cost_ = SampleCost::power(options.edge_cost_exponent);
  silhouette_cost_ = SampleCost::power(options.silhouette_cost_exponent);
  if (cameras.empty()) throw std::invalid_argument("likelihood: need at least one camera");
  // Cameras in groups of kCamerasPerCall, one kernel call each; the lanes past a group's last camera stay
  // zero (their limbs count as unusable and are never read).
  const int n_cameras = static_cast<int>(cameras_.size());
  outline_.resize((n_cameras + outline::kCamerasPerCall - 1) / outline::kCamerasPerCall);
  for (int g = 0; g < static_cast<int>(outline_.size()); ++g) {
    const int in_group = std::min(outline::kCamerasPerCall, n_cameras - g * outline::kCamerasPerCall);
    outline_[g] = outline::Params{};
    outline_[g].lanes = (in_group * kLimbs + outline::kLaneGroup - 1) / outline::kLaneGroup * outline::kLaneGroup;
  }
  for (int c = 0; c < n_cameras; ++c) {
    const Camera& cam = cameras_[c];
    const CameraParameters& p = cam.params();
    outline::Params& o = outline_[c / outline::kCamerasPerCall];
    const double max_r2 = monotonic_distortion_r2(cam);
    for (int l = 0; l < kLimbs; ++l) {
      const int j = lane(c, l);
      o.fx[j] = p.fx, o.fy[j] = p.fy, o.cx[j] = p.cx, o.cy[j] = p.cy, o.alpha[j] = p.alpha;
      for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) o.R[3 * r + k][j] = p.R(r, k);
        o.T[r][j] = p.T[r];
      }
      o.k1[j] = p.dist[0], o.k2[j] = p.dist[1], o.p1[j] = p.dist[2], o.p2[j] = p.dist[3], o.k3[j] = p.dist[4];
      o.max_r2[j] = max_r2;
      o.inv_edge_step[j] = 1.0 / options_.edge_step_px, o.inv_grid_step[j] = 1.0 / options_.silhouette_grid_px;
      const LimbShape& s = model_.shape().limbs[l];
      o.length[j] = model_.cone_length(l);
      o.a0[j] = s.bottom_radius * s.x_scale, o.b0[j] = s.bottom_radius * s.y_scale;
      o.a1[j] = s.top_radius * s.x_scale, o.b1[j] = s.top_radius * s.y_scale;
    }  // image size and sample cap come with the observation
  }
  pool_ = ThreadPool::shared(options.threads);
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
    if (m.width > kMaxImageSide || m.height > kMaxImageSide)  // sample positions are 16.16 fixed point in 32 bits
      throw std::invalid_argument("set_observation: camera " + std::to_string(c) + ": maps are " +
                                  std::to_string(m.width) + "x" + std::to_string(m.height) + ", at most " +
                                  std::to_string(kMaxImageSide) + " pixels a side are supported");
    if ((p.width > 0 && p.width != m.width) || (p.height > 0 && p.height != m.height))
      throw std::invalid_argument("set_observation: camera " + std::to_string(c) + ": maps are " +
                                  std::to_string(m.width) + "x" + std::to_string(m.height) + ", camera is " +
                                  std::to_string(p.width) + "x" + std::to_string(p.height));
  }
  if (!obs->keypoints.empty()) {
    if (static_cast<int>(obs->keypoints.size()) != cameras())
      throw std::invalid_argument("set_observation: keypoints for " + std::to_string(obs->keypoints.size()) +
                                  " cameras, the likelihood has " + std::to_string(cameras()));
    for (int c = 0; c < cameras(); ++c)
      for (const Keypoint& k : obs->keypoints[c])
        if (k.joint < 0 || k.joint >= kJoints || !std::isfinite(k.u) || !std::isfinite(k.v) ||
            !(k.confidence > 0 && k.confidence <= 1))
          throw std::invalid_argument("set_observation: camera " + std::to_string(c) + ": a keypoint needs a joint in 0.." +
                                      std::to_string(kJoints - 1) + ", a finite pixel and a confidence in (0, 1]");
  }
  observation_ = std::move(obs);
  foreground_.clear();
  if (options_.foreground_weight > 0)
    for (const FeatureMaps& m : observation_->cameras)
      foreground_.push_back(foreground_points(m, options_.foreground_grid_px, options_.foreground_points));
  for (int c = 0; c < cameras(); ++c) {
    const FeatureMaps& m = observation_->cameras[c];
    outline::Params& o = outline_[c / outline::kCamerasPerCall];
    const double cap = std::ceil(2 * std::sqrt(double(m.width) * m.width + double(m.height) * m.height) /
                                 std::min(options_.edge_step_px, options_.silhouette_grid_px));
    for (int l = 0; l < kLimbs; ++l) {
      const int j = lane(c, l);
      o.width[j] = m.width, o.height[j] = m.height, o.cap[j] = cap;
    }
  }
}

void Likelihood::require_observation() const {
  if (!observation_) throw std::invalid_argument("likelihood: call set_observation first");
}

double Likelihood::foreground_term(const outline::Lanes& L, int base, int c) const {
  if (foreground_.empty() || foreground_[c].n == 0) return 0.0;
  const ForegroundPoints& p = foreground_[c];
  return options_.foreground_weight * static_cast<double>(p.n - coverage::covered(L, base, p.view())) / p.n;
}

double Likelihood::keypoint_term(const Workspace& ws, int c) const {
  if (options_.keypoint_weight == 0 || observation_->keypoints.empty()) return 0.0;
  const std::vector<Keypoint>& keypoints = observation_->keypoints[c];
  double cost = 0, weight = 0;
  const double scale = -0.5 / (options_.keypoint_sigma_px * options_.keypoint_sigma_px);
  for (const Keypoint& k : keypoints) {
    double u, v;
    const bool in_front = cameras_[c].project(ws.joints[k.joint], u, v);
    const double d2 = (u - k.u) * (u - k.u) + (v - k.v) * (v - k.v);
    cost += k.confidence * (in_front ? 1.0 - std::exp(scale * d2) : 1.0);
    weight += k.confidence;
  }
  return weight > 0 ? options_.keypoint_weight * cost / weight : 0.0;
}

double Likelihood::floor_term(const Workspace& ws) const {
  if (options_.floor_weight == 0) return 0.0;
  double cost = 0;
  for (int j : {kLeftAnkle, kRightAnkle}) {
    const double below = std::max(0.0, options_.floor_z - ws.joints[j].z()) / options_.floor_scale_mm;
    cost += below * below;
  }
  return options_.floor_weight * cost;
}

template <typename Sink>
double Likelihood::evaluate_with(const Workspace& ws, Sink& sink) const {
  const bool occlusion = options_.self_occlusion;
  outline::Frames frames;
  limb_frames(ws, frames);
  double total = 0;
  outline::Lanes L;
  for (int c = 0; c < cameras(); ++c) {
    if (c % outline::kCamerasPerCall == 0) outline::outline(outline_[c / outline::kCamerasPerCall], frames, L);
    const int base = lane(c, 0);  // limb l of this camera is lane base + l
    const FeatureMaps& maps = observation_->cameras[c];
    const int W = maps.width, H = maps.height;
    if (!occlusion && !Sink::kRecords) {
      const CameraTerms w = camera_terms(camera_sums(L, base, maps, {edge_cost_, silhouette_cost_}, options_.use_edges,
                                                     options_.use_silhouettes),
                                         options_.use_edges, options_.use_silhouettes);
      total += w.edge + w.silhouette + foreground_term(L, base, c) + keypoint_term(ws, c);
      continue;
    }

    LimbView views[kLimbs];  // only self-occlusion needs the outlines as quadrilaterals
    if (occlusion)
      for (int l = 0; l < kLimbs; ++l) views[l] = limb_view(L, base + l);
    auto hidden = [&](int l, double u, double v, double depth) {
      for (int m = 0; m < kLimbs; ++m)
        if (m != l && !model_.adjacent(l, m) && views[m].ok && views[m].mean_depth < depth &&
            inside_quad(views[m], u, v))
          return true;
      return false;
    };
    const std::uint8_t* edge_map = maps.edge.data();
    const std::uint8_t* sil_map = maps.silhouette.data();
    CameraSums sums;
    // Adds the n samples of line f of limb l (edge line or silhouette column, both running from the limb's
    // bottom end to its top end) to sum and count, position by position (self-occlusion and recording
    // need each one).
    auto add_line = [&](bool edge, int l, const FixedLine& f, int n, std::uint64_t& sum, long& count) {
      const std::uint8_t* map = edge ? edge_map : sil_map;
      const SampleCost& cost = edge ? edge_cost_ : silhouette_cost_;
      const double depth_a = L.depth[0][base + l], depth_b = L.depth[1][base + l];
      for (int k = 0; k < n; ++k) {
        const double u = fixed_u(f, k), v = fixed_v(f, k);
        const bool skip = occlusion && hidden(l, u, v, depth_a + (k + 0.5) / n * (depth_b - depth_a));
        if (Sink::kRecords) edge ? sink.edge(c, l, u, v, !skip) : sink.silhouette(c, l, u, v, !skip);
        if (skip) continue;
        sum += cost_at(cost, map, W, H, f.u0 + k * f.du, f.v0 + k * f.dv);
        ++count;
      }
    };
    // Silhouette grid columns are set up by the vector kernel in chunks of kChunk.
    constexpr int kChunk = 128;
    std::int32_t column_lane[kChunk], column_j[kChunk];
    float fixed[4][kChunk];
    int pending = 0;
    auto add_columns = [&] {
      outline::columns(L, {pending, column_lane, column_j, fixed[0], fixed[1], fixed[2], fixed[3]});
      for (int k = 0; k < pending; ++k) {
        const int j = column_lane[k];
        const FixedLine f{static_cast<std::int64_t>(fixed[0][k]), static_cast<std::int64_t>(fixed[1][k]),
                          static_cast<std::int64_t>(fixed[2][k]), static_cast<std::int64_t>(fixed[3][k])};
        add_line(false, j - base, f, static_cast<int>(L.grid_na[j]), sums.sil_sum, sums.sil_n);
      }
      pending = 0;
    };
    for (int l = 0; l < kLimbs; ++l) {
      const int j = base + l;
      if (L.ok[j] == 0.0) {  // behind the camera or outside the lens model: counts as outside
        sums.edge_sum += 2 * edge_cost_.outside(), sums.edge_n += 2;
        sums.sil_sum += silhouette_cost_.outside(), sums.sil_n += 1;
        continue;
      }
      if (options_.use_edges)
        for (int side = 0; side < 2; ++side) {
          const FixedLine f{static_cast<std::int64_t>(L.edge_u0[side][j]), static_cast<std::int64_t>(L.edge_v0[side][j]),
                            static_cast<std::int64_t>(L.edge_du[side][j]), static_cast<std::int64_t>(L.edge_dv[side][j])};
          add_line(true, l, f, static_cast<int>(L.edge_n[side][j]), sums.edge_sum, sums.edge_n);
        }
      if (options_.use_silhouettes)
        for (int k = 0, nw = static_cast<int>(L.grid_nw[j]); k < nw; ++k) {
          column_lane[pending] = j, column_j[pending] = k;
          if (++pending == kChunk) add_columns();
        }
    }
    if (pending) add_columns();
    const CameraTerms w = camera_terms(sums, options_.use_edges, options_.use_silhouettes);
    const double wf = foreground_term(L, base, c), wk = keypoint_term(ws, c);
    sink.camera(c, w.edge, w.silhouette, static_cast<double>(sums.edge_n), static_cast<double>(sums.sil_n), wf, wk);
    total += w.edge + w.silhouette + wf + wk;
  }
  return -(total + floor_term(ws));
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
    Workspace ws[kPoseLanes];  // the kinematics of kPoseLanes poses at a time, in vector lanes
    const double* q[kPoseLanes];
    NoSink sink;
    for (std::size_t b = begin; b < end; b += kPoseLanes) {
      const int count = static_cast<int>(std::min<std::size_t>(kPoseLanes, end - b));
      for (int k = 0; k < count; ++k) q[k] = poses.row(static_cast<Eigen::Index>(b + k)).data();
      forward_kinematics_lanes(model_, q, count, ws);
      for (int k = 0; k < count; ++k) out[b + k] = evaluate_with(ws[k], sink);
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
