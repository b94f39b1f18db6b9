#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>

#include <string>

#include "swarmtrack/bmp_file.hpp"

namespace py = pybind11;

namespace swarmtrack::bindings {

void bind_bmp_file(py::module_& m) {
  m.def("read_grey_bmp", [](const std::string& path, int width, int height, int threshold) -> py::tuple {
        if (width <= 0 || height <= 0) throw py::value_error("read_grey_bmp: width and height must be positive");
        if (threshold < -1 || threshold > 255) throw py::value_error("read_grey_bmp: threshold must be -1 or in 0..255");
        py::array_t<std::uint8_t> out({height, width});
        BmpRead r;
        {
          std::uint8_t* data = out.mutable_data();
          py::gil_scoped_release release;
          r = read_grey_bmp(path, width, height, threshold, data);
        }
        if (r != BmpRead::taken) return py::make_tuple(to_string(r), py::none());
        return py::make_tuple(to_string(r), out);
      }, py::arg("path"), py::arg("width"), py::arg("height"), py::arg("threshold") = -1,
      "The tracking loop's BMP reader (bmp_file.hpp): (\"taken\", (H, W) uint8 grey image, or 0 / 255 above "
      "threshold) or (why not, None) for a file it leaves to the general reader: \"unreadable\", \"another BMP "
      "layout\", \"another size\", \"truncated\".");
}

}  // namespace swarmtrack::bindings
