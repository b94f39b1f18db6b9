#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <cmath>
#include <memory>
#include <sstream>
#include <string>
#include <tuple>
#include <vector>

#include "arrays.hpp"
#include "extractor.hpp"
#include "options.hpp"
#include "swarmtrack/body_model.hpp"
#include "swarmtrack/features.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {
namespace {

// A uint8 image array (H, W) or (H, W, 3), made C-contiguous (a view such as a crop is copied once);
// `who` names it in errors. Other dtypes are refused: the maps read the values as grey levels.
py::array_t<std::uint8_t> checked_image(const py::handle& obj, const std::string& who, bool allow_colour = true) {
  if (!py::isinstance<py::array>(obj)) throw py::value_error(who + ": expected a numpy uint8 array");
  py::array a = py::reinterpret_borrow<py::array>(obj);
  if (!a.dtype().is(py::dtype::of<std::uint8_t>()))
    throw py::value_error(who + ": expected dtype uint8, got " + py::str(a.dtype()).cast<std::string>());
  const bool ok_shape = a.ndim() == 2 || (allow_colour && a.ndim() == 3 && a.shape(2) == 3);
  if (!ok_shape) throw py::value_error(who + ": expected shape (H, W)" + std::string(allow_colour ? " or (H, W, 3)" : ""));
  return py::array_t<std::uint8_t, py::array::c_style>::ensure(a);
}

ImageView view_of(const py::array_t<std::uint8_t>& a) {
  return {a.data(), static_cast<int>(a.shape(1)), static_cast<int>(a.shape(0)),
          a.ndim() == 3 ? static_cast<int>(a.shape(2)) : 1};
}

py::array_t<std::uint8_t> map_array(const std::vector<std::uint8_t>& m, int w, int h) {
  py::array_t<std::uint8_t> out({h, w});
  std::copy(m.begin(), m.end(), out.mutable_data());
  return out;
}

void check_size(const Extractor& e, int c, const ImageView& v, const std::string& who) {
  const auto [w, h] = e.sizes[c];
  if ((w > 0 && v.width != w) || (h > 0 && v.height != h)) {
    std::ostringstream m;
    m << who << ": image is " << v.width << "x" << v.height << ", camera " << c << " is " << w << "x" << h;
    throw py::value_error(m.str());
  }
}

}  // namespace

void bind_features(py::module_& m) {
  {
    OptionsBinder<FeatureOptions> b(m, "FeatureOptions", "Options of the edge and silhouette maps (see features.hpp).");
    b.field<double>("edge_threshold", [](FeatureOptions& o) -> double& { return o.edge_threshold; })
        .field<int>("blur_ksize", [](FeatureOptions& o) -> int& { return o.blur_ksize; })
        .field<double>("blur_sigma", [](FeatureOptions& o) -> double& { return o.blur_sigma; })
        .field<bool>("mask_edges_with_silhouette", [](FeatureOptions& o) -> bool& { return o.mask_edges_with_silhouette; })
        .field<int>("mask_dilation_px", [](FeatureOptions& o) -> int& { return o.mask_dilation_px; })
        .field<int>("gmm_components", [](FeatureOptions& o) -> int& { return o.gmm_components; })
        .field<int>("gmm_iterations", [](FeatureOptions& o) -> int& { return o.gmm_iterations; })
        .field<double>("min_std", [](FeatureOptions& o) -> double& { return o.min_std; })
        .field<double>("foreground_odds", [](FeatureOptions& o) -> double& { return o.foreground_odds; });
    b.finish([](const FeatureOptions& o) { o.validate(); });
  }

  py::class_<Observation, std::shared_ptr<Observation>>(m, "Observation", "One frame's feature maps, all cameras.")
      .def(py::init<>(), "an empty observation, for FeatureExtractor.extract(..., out=...) to fill")
      .def(py::init([](const py::list& edges, const py::list& silhouettes) {
             if (edges.size() != silhouettes.size() || edges.empty())
               throw py::value_error("Observation: need one edge and one silhouette map per camera");
             auto obs = std::make_shared<Observation>();
             for (std::size_t c = 0; c < edges.size(); ++c) {
               const auto e = checked_image(edges[c], "edge_maps[" + std::to_string(c) + "]", false);
               const auto s = checked_image(silhouettes[c], "silhouette_maps[" + std::to_string(c) + "]", false);
               if (e.shape(0) != s.shape(0) || e.shape(1) != s.shape(1))
                 throw py::value_error("Observation: camera " + std::to_string(c) + ": map sizes differ");
               FeatureMaps f;
               f.width = static_cast<int>(e.shape(1)), f.height = static_cast<int>(e.shape(0));
               f.edge.assign(e.data(), e.data() + e.size());
               f.silhouette.assign(s.data(), s.data() + s.size());
               obs->cameras.push_back(std::move(f));
             }
             return obs;
           }),
           py::arg("edge_maps"), py::arg("silhouette_maps"),
           "From ready-made uint8 maps (255 = edge / foreground), one (H, W) array per camera.")
      .def_property_readonly("cameras", [](const Observation& o) { return o.cameras.size(); })
      .def("set_keypoints", [](Observation& o, const py::handle& per_camera) {
        std::vector<std::vector<Keypoint>> all;
        if (!per_camera.is_none()) {
          const py::list cams(py::reinterpret_borrow<py::object>(per_camera));
          if (cams.size() != o.cameras.size())
            throw py::value_error("set_keypoints: keypoints: expected one array per camera (" +
                                  std::to_string(o.cameras.size()) + "), got " + std::to_string(cams.size()));
          for (std::size_t c = 0; c < cams.size(); ++c) {
            const std::string name = "keypoints[" + std::to_string(c) + "]";
            const auto a = checked_matrix(cams[c], name.c_str(), 4, true);
            std::vector<Keypoint> ks;
            for (py::ssize_t i = 0; i < a.shape(0); ++i) {
              const double joint = a.at(i, 0), confidence = a.at(i, 3);
              if (joint != std::floor(joint) || joint < 0 || joint >= kJoints)
                throw py::value_error(name + ": row " + std::to_string(i) + ": the joint must be an index in 0.." +
                                      std::to_string(kJoints - 1) + " (swarmtrack.body.JOINT_NAMES)");
              if (!(confidence > 0 && confidence <= 1))
                throw py::value_error(name + ": row " + std::to_string(i) + ": the confidence must be in (0, 1]");
              ks.push_back({static_cast<int>(joint), a.at(i, 1), a.at(i, 2), confidence});
            }
            all.push_back(std::move(ks));
          }
        }
        o.keypoints = std::move(all);
      }, py::arg("keypoints"),
         "2D keypoints per camera, for the likelihood's keypoint term: a list of one (k, 4) array per camera, rows "
         "(joint index, u, v, confidence in (0, 1]); None removes them. FeatureExtractor.extract clears them.")
      .def_property_readonly("keypoints", [](const Observation& o) -> py::object {
        if (o.keypoints.empty()) return py::none();
        py::list cams;
        for (const auto& ks : o.keypoints) {
          py::array_t<double> a({static_cast<py::ssize_t>(ks.size()), py::ssize_t{4}});
          for (std::size_t i = 0; i < ks.size(); ++i) {
            double* row = a.mutable_data(static_cast<py::ssize_t>(i), 0);
            row[0] = ks[i].joint, row[1] = ks[i].u, row[2] = ks[i].v, row[3] = ks[i].confidence;
          }
          cams.append(a);
        }
        return cams;
      }, "the keypoints set_keypoints gave (one (k, 4) array per camera), or None")
      .def("edge_map", [](const Observation& o, int c) {
        const auto& f = o.cameras.at(c);
        return map_array(f.edge, f.width, f.height);
      }, py::arg("camera"), "(H, W) uint8 edge distance map (255 on an edge)")
      .def("silhouette_map", [](const Observation& o, int c) {
        const auto& f = o.cameras.at(c);
        return map_array(f.silhouette, f.width, f.height);
      }, py::arg("camera"), "(H, W) uint8 foreground map (255 foreground, 0 background)");

  py::class_<Extractor>(m, "FeatureExtractor", "Builds Observations from images; learns one background model per camera.")
      .def(py::init([](const std::vector<std::pair<int, int>>& sizes, const FeatureOptions& options, int threads) {
             return new Extractor{FeatureExtractor(static_cast<int>(sizes.size()), options, threads), sizes};
           }),
           py::arg("sizes"), py::arg("options") = FeatureOptions(), py::arg("threads") = 0,
           "sizes: (width, height) per camera, (0, 0) for any")
      .def_property_readonly("options", [](const Extractor& e) { return e.core.options(); })
      .def("learn_background", [](Extractor& e, int c, const py::handle& frames) {
        if (c < 0 || c >= e.core.cameras()) throw py::value_error("camera " + std::to_string(c) + " out of range");
        const std::string who = "background frames of camera " + std::to_string(c);
        if (!py::isinstance<py::array>(frames)) throw py::value_error(who + ": expected a uint8 array (k, H, W[, 3])");
        py::array a = py::reinterpret_borrow<py::array>(frames);
        if (a.ndim() < 3 || a.ndim() > 4 || a.shape(0) == 0)
          throw py::value_error(who + ": expected a non-empty array (k, H, W[, 3])");
        std::vector<py::array_t<std::uint8_t>> held;
        std::vector<ImageView> views;
        for (py::ssize_t i = 0; i < a.shape(0); ++i) {
          held.push_back(checked_image(a[py::int_(i)], who));
          views.push_back(view_of(held.back()));
          check_size(e, c, views.back(), who);
        }
        py::gil_scoped_release release;
        e.core.learn_background(c, views);
      }, py::arg("camera"), py::arg("frames"))
      .def("views", [](const Extractor& e, const std::vector<int>& cameras, int threads) {
        std::vector<std::pair<int, int>> sizes;
        for (int c : cameras) {
          if (c < 0 || c >= e.core.cameras())
            throw py::value_error("cameras: " + std::to_string(c) + " out of range 0.." +
                                  std::to_string(e.core.cameras() - 1));
          sizes.push_back(e.sizes[c]);
        }
        return new Extractor{e.core.views(cameras, threads), sizes};
      }, py::arg("cameras"), py::arg("threads") = -1,
           "an extractor of these cameras (indices, in this order) sharing this one's learned background "
           "models; threads: of its pool (-1: this one's, 0: one per core)")
      .def("has_background", [](const Extractor& e, int c) { return e.core.has_background(c); })
      .def("background_model", [](const Extractor& e, int c) {
        const BackgroundModel& b = e.core.background(c);
        const py::ssize_t K = b.components(), C = b.channels(), H = b.height(), W = b.width();
        auto as = [&](const std::vector<float>& v, std::vector<py::ssize_t> shape) {
          py::array_t<float> out(shape);
          std::copy(v.begin(), v.end(), out.mutable_data());
          return out;
        };
        return py::dict(py::arg("means") = as(b.means(), {K, C, H, W}), py::arg("stds") = as(b.stds(), {K, C, H, W}),
                        py::arg("weights") = as(b.weights(), {K, H, W}));
      }, py::arg("camera"), "per-pixel mixture: means, stds (K, C, H, W), weights (K, H, W)")
      .def("extract", [](const Extractor& e, const py::list& images, const py::object& masks,
                         std::shared_ptr<Observation> out) {
        const int C = e.core.cameras();
        if (static_cast<int>(images.size()) != C)
          throw py::value_error("images: expected " + std::to_string(C) + " images (one per camera), got " +
                                std::to_string(images.size()));
        std::vector<py::array_t<std::uint8_t>> held;
        std::vector<ImageView> views;
        std::vector<const std::uint8_t*> mask_ptrs(C, nullptr);
        for (int c = 0; c < C; ++c) {
          const std::string who = "images[" + std::to_string(c) + "] (camera " + std::to_string(c) + ")";
          held.push_back(checked_image(images[c], who));
          views.push_back(view_of(held.back()));
          check_size(e, c, views.back(), who);
        }
        if (!masks.is_none()) {
          const py::list ml = masks.cast<py::list>();
          if (static_cast<int>(ml.size()) != C) throw py::value_error("masks: expected one entry per camera");
          for (int c = 0; c < C; ++c) {
            if (ml[c].is_none()) continue;
            const std::string who = "masks[" + std::to_string(c) + "] (camera " + std::to_string(c) + ")";
            held.push_back(checked_image(ml[c], who, false));
            if (held.back().shape(0) != views[c].height || held.back().shape(1) != views[c].width)
              throw py::value_error(who + ": mask size differs from the image");
            mask_ptrs[c] = held.back().data();
          }
        }
        for (int c = 0; c < C; ++c)
          if (!mask_ptrs[c] && !e.core.has_background(c))
            throw py::value_error("camera " + std::to_string(c) + ": no background model learned and no mask given");
        std::shared_ptr<Observation> obs = out ? out : std::make_shared<Observation>();
        {
          py::gil_scoped_release release;
          e.core.extract(views, mask_ptrs, *obs);
        }
        return obs;
      }, py::arg("images"), py::arg("masks") = py::none(), py::arg("out") = py::none(),
         "images: one uint8 (H, W) or (H, W, 3) RGB array per camera; masks: None or per camera a uint8 mask "
         "(non-zero = foreground) or None to use the learned background model; out: an Observation to "
         "overwrite and return (reusing its memory; it must not be the one a likelihood is evaluating)")
      .def("extract_files", [](const Extractor& e, const std::vector<std::string>& images, const py::object& masks,
                               int mask_threshold, std::shared_ptr<Observation> out) -> py::object {
        const int C = e.core.cameras();
        if (static_cast<int>(images.size()) != C)
          throw py::value_error("images: expected " + std::to_string(C) + " paths (one per camera), got " +
                                std::to_string(images.size()));
        if (mask_threshold < 0 || mask_threshold > 255) throw py::value_error("mask_threshold: must be in 0..255");
        std::vector<FrameFiles> files(C);
        for (int c = 0; c < C; ++c) {
          files[c].image = images[c];
          std::tie(files[c].width, files[c].height) = e.sizes[c];
          if (files[c].width <= 0 || files[c].height <= 0) return py::none();  // any size: the general path
        }
        if (!masks.is_none()) {
          const py::list ml = masks.cast<py::list>();
          if (static_cast<int>(ml.size()) != C) throw py::value_error("masks: expected one entry per camera");
          for (int c = 0; c < C; ++c)
            if (!ml[c].is_none()) files[c].mask = ml[c].cast<std::string>();
        }
        for (int c = 0; c < C; ++c)
          if (files[c].mask.empty() && !e.core.has_background(c))
            throw py::value_error("camera " + std::to_string(c) + ": no background model learned and no mask given");
        std::shared_ptr<Observation> obs = out ? out : std::make_shared<Observation>();
        int refused;
        {
          py::gil_scoped_release release;
          refused = e.core.extract_files(files, mask_threshold, *obs);
        }
        return refused < 0 ? py::cast(obs) : py::none();
      }, py::arg("images"), py::arg("masks") = py::none(), py::arg("mask_threshold") = 127, py::arg("out") = py::none(),
         "extract() on BMP files, read straight into the maps' memory on the pool (the tracking loop's fast "
         "path): images, one path per camera; masks: None or per camera a mask's path (grey values above "
         "mask_threshold are foreground) or None for the background model. The same maps as extract() on the "
         "files' contents. None, with out unspecified, when a file is not one the core's reader takes "
         "(swarmtrack._core.read_grey_bmp says why): read that frame the general way, which reports what is wrong.");
}

}  // namespace swarmtrack::bindings
