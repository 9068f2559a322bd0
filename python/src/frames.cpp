// SPDX-License-Identifier: Apache-2.0
#include "frames.h"

#include <pybind11/numpy.h>

#include <climits>
#include <cstdint>
#include <string>

#include "rarm/error.h"

namespace py = pybind11;

namespace rarm::python {
namespace {

[[noreturn]] void reject(const std::string& label, const std::string& why) {
  throw Error(ErrorCode::kShape, label + ": " + why);
}

std::string triple(const py::ssize_t* values) {
  return "(" + std::to_string(values[0]) + ", " + std::to_string(values[1]) + ", " +
         std::to_string(values[2]) + ")";
}

std::string shape_of(const py::array& array) { return py::str(array.attr("shape")); }

void check_dtype(const py::array& array, const std::string& label) {
  const py::dtype dtype = array.dtype();
  if (dtype.kind() == 'u' && dtype.itemsize() == 1) return;
  const std::string name = py::str(dtype.attr("name"));
  if (dtype.kind() == 'f') {
    // Rejected rather than converted: a silent scale-and-clamp would hide frames that are not in [0, 1].
    reject(label, "dtype " + name + "; rarm takes uint8 frames (0..255). For values in [0, 1] convert " +
                      "with (frame * 255).round().astype(numpy.uint8)");
  }
  reject(label, "dtype " + name + "; rarm takes uint8 frames");
}

py::array as_array(py::handle object, const std::string& label) {
  if (!py::isinstance<py::array>(object)) {
    reject(label,
           std::string("expected an (H, W, 3) uint8 numpy array, got ") + Py_TYPE(object.ptr())->tp_name);
  }
  auto array = py::reinterpret_borrow<py::array>(object);
  check_dtype(array, label);
  return array;
}

// A view of the H×W×3 frame at `data` with numpy's `shape` and `strides` (bytes) of its three axes.
FrameView view_of(const uint8_t* data, const py::ssize_t* shape, const py::ssize_t* strides, bool bgr,
                  const std::string& label) {
  const py::ssize_t height = shape[0], width = shape[1], channels = shape[2];
  if (channels != 3) {
    reject(label, "shape " + triple(shape) + " has " + std::to_string(channels) +
                      " channels; expected 3 (RGB, or BGR with bgr=True)");
  }
  if (height == 0 || width == 0) reject(label, "empty frame, shape " + triple(shape));
  if (height > INT_MAX || width > INT_MAX) reject(label, "frame too large, shape " + triple(shape));
  const std::string copy_hint = "; rarm reads frames in place: pass numpy.ascontiguousarray(frame)";
  if (strides[2] == -1) {
    reject(label, "channels are reversed (a view like frame[..., ::-1]); pass the original frame with "
                  "bgr=True instead");
  }
  // numpy gives axes of length 1 arbitrary strides, so only the strides of longer axes mean anything.
  if (strides[2] != 1 || (width > 1 && strides[1] != 3)) {
    reject(label, "pixels are not packed 3-byte triples (strides " + triple(strides) +
                      " bytes, need (row stride, 3, 1))" + copy_hint);
  }
  if (height > 1 && strides[0] < 0) {
    reject(label, "rows run bottom-up (negative row stride, as in frame[::-1])" + copy_hint);
  }
  if (height > 1 && strides[0] < 3 * width) {
    reject(label, "rows overlap (row stride " + std::to_string(strides[0]) + " bytes < 3·width = " +
                      std::to_string(3 * width) + ")" + copy_hint);
  }
  FrameView view;
  view.data = data;
  view.width = static_cast<int>(width);
  view.height = static_cast<int>(height);
  view.row_stride = static_cast<size_t>(height > 1 ? strides[0] : 3 * width);
  view.format = bgr ? PixelFormat::kBGR : PixelFormat::kRGB;
  return view;
}

FrameView view_of_frame(const py::array& frame, bool bgr, const std::string& label) {
  if (frame.ndim() != 3) reject(label, "shape " + shape_of(frame) + "; expected (H, W, 3)");
  return view_of(static_cast<const uint8_t*>(frame.data()), frame.shape(), frame.strides(), bgr, label);
}

}  // namespace

BorrowedFrames borrow_frame(py::handle frame, bool bgr) {
  const py::array array = as_array(frame, "frame");
  return BorrowedFrames{{array}, {view_of_frame(array, bgr, "frame")}};
}

BorrowedFrames borrow_frames(py::handle frames, bool bgr) {
  BorrowedFrames borrowed;
  if (py::isinstance<py::array>(frames)) {
    const auto array = py::reinterpret_borrow<py::array>(frames);
    check_dtype(array, "frames");
    if (array.ndim() != 4) {
      reject("frames", "shape " + shape_of(array) +
                           "; expected (N, H, W, 3) or a sequence of (H, W, 3) frames");
    }
    const auto* first = static_cast<const uint8_t*>(array.data());
    for (py::ssize_t i = 0; i < array.shape(0); ++i) {
      borrowed.views.push_back(view_of(first + i * array.strides(0), array.shape() + 1,
                                       array.strides() + 1, bgr, "frame " + std::to_string(i)));
    }
    borrowed.owners.push_back(array);
    return borrowed;
  }
  if (!py::isinstance<py::iterable>(frames)) {
    reject("frames", std::string("expected an (N, H, W, 3) uint8 array or a sequence of frames, got ") +
                         Py_TYPE(frames.ptr())->tp_name);
  }
  for (py::handle item : py::reinterpret_borrow<py::iterable>(frames)) {
    const std::string label = "frame " + std::to_string(borrowed.views.size());
    py::array array = as_array(item, label);
    borrowed.views.push_back(view_of_frame(array, bgr, label));
    borrowed.owners.push_back(std::move(array));
  }
  return borrowed;
}

}  // namespace rarm::python
