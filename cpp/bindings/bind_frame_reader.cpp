#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <memory>
#include <string>
#include <vector>

#include "extractor.hpp"
#include "swarmtrack/frame_reader.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {

void bind_frame_reader(py::module_& m) {
  py::class_<FrameReader>(m, "FrameReader",
                          "BMP frames read and extracted one frame ahead on a C++ thread (frame_reader.hpp; "
                          "swarmtrack.read_ahead uses it).")
      .def(py::init([](const Extractor& e, const std::vector<std::vector<std::string>>& images, const py::object& masks,
                       int mask_threshold) {
             const int C = e.core.cameras();
             std::vector<std::vector<py::object>> mask_rows;
             if (!masks.is_none()) {
               for (const py::handle row : masks) mask_rows.push_back(row.cast<std::vector<py::object>>());
               if (mask_rows.size() != images.size())
                 throw py::value_error("masks: expected one list per frame (" + std::to_string(images.size()) +
                                       "), got " + std::to_string(mask_rows.size()));
             }
             std::vector<std::vector<FrameFiles>> frames(images.size());
             for (std::size_t k = 0; k < images.size(); ++k) {
               if (static_cast<int>(images[k].size()) != C ||
                   (!mask_rows.empty() && static_cast<int>(mask_rows[k].size()) != C))
                 throw py::value_error("frame " + std::to_string(k) + ": expected one path per camera (" +
                                       std::to_string(C) + ")");
               frames[k].resize(C);
               for (int c = 0; c < C; ++c) {
                 FrameFiles& f = frames[k][c];
                 f.image = images[k][c];
                 if (!mask_rows.empty() && !mask_rows[k][c].is_none()) f.mask = mask_rows[k][c].cast<std::string>();
                 std::tie(f.width, f.height) = e.sizes[c];
                 if (f.width <= 0 || f.height <= 0)
                   throw py::value_error("FrameReader: camera " + std::to_string(c) + " of the extractor has no size");
                 if (f.mask.empty() && !e.core.has_background(c))
                   throw py::value_error("camera " + std::to_string(c) + ": no background model learned and no mask given");
               }
             }
             return std::make_unique<FrameReader>(e.core, std::move(frames), mask_threshold);
           }),
           py::arg("extractor"), py::arg("images"), py::arg("masks") = py::none(), py::arg("mask_threshold") = 127,
           py::keep_alive<1, 2>(),
           "images[k][c]: frame k's image path of camera c; masks: None or masks[k][c] a path or None (the "
           "background model); grey values above mask_threshold are foreground. Frame 0 is read at once.")
      .def_property_readonly("frames", &FrameReader::frames)
      .def("next", [](FrameReader& r) {
        FrameReader::Frame f;
        {
          py::gil_scoped_release release;
          f = r.next();
        }
        py::object refused = py::none();
        if (f.refused_camera >= 0) refused = py::make_tuple(f.refused_camera, to_string(f.why));
        return py::make_tuple(f.observation, refused, f.seconds);
      }, "(observation, refused, seconds): the next frame's maps (waits for them); refused is None, or "
         "(camera, why) for a frame with a file the core's reader does not take, whose maps are then for the "
         "caller to extract into observation the general way; seconds: the reader's time on the frame.")
      .def("stepped", &FrameReader::stepped, "the tracker has the last frame (after its step, or just before it): the next may be read")
      .def("close", &FrameReader::close, py::call_guard<py::gil_scoped_release>(), "stop the thread (idempotent)");
}

}  // namespace swarmtrack::bindings
