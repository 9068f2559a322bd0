// SPDX-License-Identifier: Apache-2.0
// rarm.Reference and rarm.read_frames.
#include <pybind11/functional.h>
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>
#include <pybind11/stl/filesystem.h>

#include <cstring>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frames.h"
#include "rarm/model.h"
#include "rarm/reference.h"
#include "rarm/video.h"
#include "rarm/experimental/colour_match.h"
#include "rarm/experimental/focus.h"
#include "rarm/experimental/rebase.h"
#include "rarm/experimental/view_align.h"

namespace py = pybind11;

namespace rarm::python {

std::shared_ptr<const Model> model_or_default(const std::shared_ptr<Model>& model) {
  if (model) return model;
  const std::string path = Model::default_path();
  py::gil_scoped_release release;
  return Model::load(path);
}

namespace {

// `progress` is called from rarm's threads while the GIL is released, so the callback takes the GIL. It
// holds a plain handle: the caller's argument keeps the Python callable alive for the whole call, and copies
// of the std::function then touch no reference count without the GIL.
// The frame transforms beyond the paper, as Python names them; they apply in this order.
struct TransformFlags {
  bool align_view, match_colour, rebase_changes, focus;
};

ReferenceOptions reference_options(int frame_stride, int window_step, std::optional<double> slack,
                                   const std::optional<std::string>& slack_unit, const TransformFlags& flags,
                                   int threads, const py::object& progress) {
  ReferenceOptions options;
  if (flags.align_view) options.transforms.push_back(view_alignment());
  if (flags.match_colour) options.transforms.push_back(colour_matching());
  if (flags.rebase_changes) options.transforms.push_back(change_rebasing());
  if (flags.focus) options.transforms.push_back(rarm::focus());
  options.frame_stride = frame_stride;
  options.window_step = window_step;
  options.slack = slack;
  if (slack_unit) options.slack_unit = parse_slack_unit(*slack_unit);
  options.n_threads = threads;
  if (!progress.is_none()) {
    options.progress = [callback = py::handle(progress)](int64_t done, int64_t total) {
      py::gil_scoped_acquire acquire;
      callback(done, total);
    };
  }
  return options;
}

std::shared_ptr<Reference> mutable_ptr(std::shared_ptr<const Reference> reference) {
  // pybind11 holds no pointers to const; Reference has no mutating method, so Python cannot change one.
  return std::const_pointer_cast<Reference>(std::move(reference));
}

// Every frame of a video or image folder as one (N, H, W, 3) RGB array.
py::array_t<uint8_t> read_frames_array(const std::filesystem::path& path, bool accept_damaged) {
  std::vector<Image> images;
  {
    py::gil_scoped_release release;
    images = read_frames(path.string(), ReadOptions{accept_damaged});
  }
  const Image& first = images.front();
  py::array_t<uint8_t> frames({static_cast<py::ssize_t>(images.size()),
                               static_cast<py::ssize_t>(first.height),
                               static_cast<py::ssize_t>(first.width), py::ssize_t{3}});
  uint8_t* out = frames.mutable_data();
  for (const Image& image : images) {
    std::memcpy(out, image.rgb.data(), image.rgb.size());
    out += image.rgb.size();
  }
  return frames;
}

constexpr const char* kOptionsDoc =
    "Options: frame_stride (frames between a clip's frames; 0 = the model's), window_step (reference clips "
    "start every window_step frames), slack (the gate's Δ; None = the model's), slack_unit (\"score\", "
    "\"spread\" or \"step\": per clip, times its self-score's drop to its adjacent clips, beyond the paper; "
    "None = the model's), threads, progress (called as progress(done, total): frames encoded, then clips "
    "calibrated). Frame transforms, beyond the paper, off by default, applied by every session on the reference "
    "in this order: align_view (see every frame of an episode through the perspective map under which its first "
    "frame best correlates with the reference's over what the demonstration keeps still, where that clearly "
    "improves the correlation), match_colour (the per-channel gain and offset that take an episode's first "
    "frame's colours to the reference's first frame's, fitted over what the demonstration keeps still; none where "
    "that changes no level by 1), rebase_changes (every frame becomes the reference's first "
    "frame plus what changed since the episode's first frame), focus (crop every frame, the reference's too, to "
    "the square in which the demonstration moves). With any, push_encoded is refused. model=None loads "
    "Model.default().";

}  // namespace

void bind_reference(py::module_& module) {
  module.def("read_frames", &read_frames_array, py::arg("path"), py::kw_only(),
             py::arg("accept_damaged") = false,
             "Every frame of a video file or a folder of images (.png, .jpg, .jpeg, .bmp, .ppm, sorted by "
             "name) as one uint8 (N, H, W, 3) RGB array. A video that decodes fewer frames than its container "
             "declares (truncated or damaged) raises IOError naming the frame, unless accept_damaged=True.");

  py::class_<Reference, std::shared_ptr<Reference>>(
      module, "Reference",
      "One successful demonstration, encoded and calibrated once; share it among every session rewarded "
      "against it. Immutable.")
      .def_static(
          "from_frames",
          [](const py::object& frames, const std::shared_ptr<Model>& model, bool bgr, int frame_stride,
             int window_step, std::optional<double> slack, const std::optional<std::string>& slack_unit,
             bool align_view, bool match_colour, bool rebase_changes, bool focus, int threads,
             const py::object& progress) {
            const ReferenceOptions options =
                reference_options(frame_stride, window_step, slack, slack_unit,
                                  {align_view, match_colour, rebase_changes, focus}, threads, progress);
            const BorrowedFrames borrowed = borrow_frames(frames, bgr);
            std::shared_ptr<const Model> chosen = model_or_default(model);
            py::gil_scoped_release release;
            return mutable_ptr(Reference::from_frames(std::move(chosen), borrowed.views, options));
          },
          py::arg("frames"), py::arg("model") = nullptr, py::kw_only(), py::arg("bgr") = false,
          py::arg("frame_stride") = 0, py::arg("window_step") = 1, py::arg("slack") = std::nullopt,
          py::arg("slack_unit") = std::nullopt, py::arg("align_view") = false, py::arg("match_colour") = false,
          py::arg("rebase_changes") = false, py::arg("focus") = false, py::arg("threads") = 1,
          py::arg("progress") = py::none(),
          (std::string("Encodes a demonstration given as an (N, H, W, 3) uint8 array or a sequence of "
                       "(H, W, 3) frames, RGB (bgr=True: BGR). ") +
           kOptionsDoc)
              .c_str())
      .def_static(
          "from_file",
          [](const std::filesystem::path& path, const std::shared_ptr<Model>& model, int frame_stride,
             int window_step, std::optional<double> slack, const std::optional<std::string>& slack_unit,
             bool align_view, bool match_colour, bool rebase_changes, bool focus, int threads,
             const py::object& progress, bool accept_damaged) {
            const ReferenceOptions options =
                reference_options(frame_stride, window_step, slack, slack_unit,
                                  {align_view, match_colour, rebase_changes, focus}, threads, progress);
            std::shared_ptr<const Model> chosen = model_or_default(model);
            py::gil_scoped_release release;
            return mutable_ptr(
                Reference::from_file(std::move(chosen), path.string(), options, ReadOptions{accept_damaged}));
          },
          py::arg("path"), py::arg("model") = nullptr, py::kw_only(), py::arg("frame_stride") = 0,
          py::arg("window_step") = 1, py::arg("slack") = std::nullopt, py::arg("slack_unit") = std::nullopt,
          py::arg("align_view") = false, py::arg("match_colour") = false, py::arg("rebase_changes") = false,
          py::arg("focus") = false, py::arg("threads") = 1, py::arg("progress") = py::none(),
          py::arg("accept_damaged") = false,
          (std::string("Reads a video file or a folder of images (see read_frames; accept_damaged as there) "
                       "and encodes it. ") +
           kOptionsDoc).c_str())
      .def_property_readonly("model",
                             [](const Reference& r) { return std::const_pointer_cast<Model>(r.model_ptr()); })
      .def_property_readonly("frame_count", &Reference::frame_count, "N")
      .def_property_readonly("clip_count", &Reference::clip_count, "M")
      .def_property_readonly("frame_stride", &Reference::frame_stride)
      .def_property_readonly(
          "clip_starts",
          [](const Reference& r) {
            std::vector<int> starts;
            for (int j = 0; j < r.clip_count(); ++j) starts.push_back(r.clip_start(j));
            return take_as_array(std::move(starts), {r.clip_count()});
          },
          "First frame of each reference clip, int32 (M,).")
      .def_property_readonly(
          "progress_labels",
          [](py::object self) {
            const auto& r = self.cast<const Reference&>();
            return readonly_view(r.progress_labels(), {r.clip_count()}, self);
          },
          "π_j = j/(M−1), float32 (M,).")
      .def_property_readonly(
          "self_max",
          [](py::object self) {
            const auto& r = self.cast<const Reference&>();
            return readonly_view(r.self_max(), {r.clip_count()}, self);
          },
          "m_j = max_k g(r_j, r_k), float32 (M,).")
      .def_property_readonly(
          "thresholds",
          [](py::object self) {
            const auto& r = self.cast<const Reference&>();
            return readonly_view(r.thresholds(), {r.clip_count()}, self);
          },
          "δ_j = m_j − slack, float32 (M,).")
      .def_property_readonly(
          "self_scores",
          [](py::object self) {
            const auto& r = self.cast<const Reference&>();
            return readonly_view(r.self_scores(), {r.clip_count(), r.clip_count()}, self);
          },
          "g(r_i, r_j), float32 (M, M), row = query clip.")
      .def_property_readonly(
          "transforms",
          [](const Reference& r) {
            std::vector<std::string> names;
            for (const PreparedTransform& p : r.transforms()) names.emplace_back(p.transform->name());
            return names;
          },
          "The names of the reference's frame transforms, in the order sessions apply them.")
      .def_property_readonly(
          "still_share",
          [](const Reference& r) -> std::optional<double> {
            const ViewTemplate* view = reference_view(r);
            return view ? std::optional<double>(view->still_share()) : std::nullopt;
          },
          "With align_view: the share of the view that no frame changes by more than 3 grey levels, what "
          "alignment compares; None without.")
      .def_property_readonly(
          "focus",
          [](const Reference& r) {
            const FocusWindow w = reference_focus(r);
            return py::make_tuple(w.left, w.top, w.side);
          },
          "(left, top, side) of the square every frame is cropped to, in units of the frame's width and height; "
          "(0, 0, 1), the whole frame, unless made with focus=True.")
      .def_property_readonly("calibration", &Reference::calibration, py::return_value_policy::reference_internal,
                             "What the gate takes from the self-scores (a GateCalibration, e.g. for "
                             "ProgressGate.from_calibration).")
      .def_property_readonly("slack", &Reference::slack, "Δ in score units.")
      .def_property_readonly("score_spread", &Reference::score_spread,
                             "Standard deviation of the off-diagonal self-comparison scores (0 if M = 1).")
      .def("__repr__", [](const Reference& r) {
        return "rarm.Reference(" + std::to_string(r.frame_count()) + " frames, " +
               std::to_string(r.clip_count()) + " clips, stride " + std::to_string(r.frame_stride()) + ")";
      });
}

}  // namespace rarm::python
