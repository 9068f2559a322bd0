// SPDX-License-Identifier: Apache-2.0
// rarm.calibrate_gate, rarm.GateCalibration, rarm.ProgressGate and rarm.tracking_window: the reward rule on
// score rows from any comparator, as RewardSession applies it to the model's.
#include <string>
#include <vector>

#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include "arrays.h"
#include "bindings.h"
#include "rarm/error.h"
#include "rarm/progress_gate.h"

namespace py = pybind11;

namespace rarm::python {
namespace {

std::string shape_of(const FloatArray& values) {
  std::string shape;
  for (py::ssize_t d = 0; d < values.ndim(); ++d) shape += (d ? ", " : "") + std::to_string(values.shape(d));
  return "(" + shape + ")";
}

std::vector<float> vector_of_length(const FloatArray& values, py::ssize_t length, const char* what) {
  if (values.ndim() != 1 || values.shape(0) != length) {
    throw Error(ErrorCode::kShape, std::string(what) + " must be a 1-D array of " + std::to_string(length) +
                                       " values, got shape " + shape_of(values));
  }
  return to_vector(values);
}

GateCalibration calibrate(const FloatArray& self_scores, double slack, const std::string& unit) {
  if (self_scores.ndim() != 2 || self_scores.shape(0) != self_scores.shape(1)) {
    throw Error(ErrorCode::kShape, "self_scores must be a square (M, M) array, got shape " + shape_of(self_scores));
  }
  return calibrate_gate(to_vector(self_scores), static_cast<int>(self_scores.shape(0)), slack,
                        parse_slack_unit(unit));
}

ProgressGate make_gate(const FloatArray& labels, const FloatArray& thresholds, const std::string& mode,
                       int window) {
  if (labels.ndim() != 1) {
    throw Error(ErrorCode::kShape, "progress_labels must be a 1-D array, got shape " + shape_of(labels));
  }
  std::vector<float> label_values = to_vector(labels);
  std::vector<float> threshold_values = vector_of_length(thresholds, labels.size(), "thresholds");
  return ProgressGate(std::move(label_values), std::move(threshold_values), parse_reward_mode(mode), window);
}

ProgressGate gate_from_calibration(const GateCalibration& calibration, const std::string& mode, double track_pace,
                                   int score_every, int window_step) {
  GateOptions options;
  options.track_pace = track_pace;
  return ProgressGate(calibration, parse_reward_mode(mode), options, score_every, window_step);
}

Step score(ProgressGate& gate, const FloatArray& row) {
  const std::vector<float> values = vector_of_length(row, gate.clip_count(), "row");
  Step step;
  gate.score(values.data(), step);
  return step;
}

Step skip(const ProgressGate& gate) {
  Step step;
  gate.skip(step);
  return step;
}

// A read-only view of one of the calibration's per-clip vectors, kept alive by the calibration `self`.
template <std::vector<float> GateCalibration::*field>
py::array_t<float> per_clip(py::object self) {
  const std::vector<float>& values = self.cast<const GateCalibration&>().*field;
  return readonly_view(values, {static_cast<py::ssize_t>(values.size())}, self);
}

}  // namespace

void bind_gate(py::module_& module) {
  py::class_<GateCalibration>(module, "GateCalibration",
                              "What the confidence gate takes from a reference's self-comparison scores.")
      .def_property_readonly("progress_labels", &per_clip<&GateCalibration::progress_labels>,
                             "π_j = j/(M−1), float32 (M,).")
      .def_property_readonly("self_max", &per_clip<&GateCalibration::self_max>,
                             "m_j = max_k g(r_j, r_k), float32 (M,).")
      .def_property_readonly("thresholds", &per_clip<&GateCalibration::thresholds>, "δ_j = m_j − Δ_j, float32 (M,).")
      .def_readonly("slack", &GateCalibration::slack, "Δ in score units (in step units, the mean over the clips).")
      .def_readonly("score_spread", &GateCalibration::score_spread,
                    "Standard deviation of the off-diagonal self-scores (0 if M = 1).");
  module.def("calibrate_gate", &calibrate, py::arg("self_scores"), py::arg("slack"), py::kw_only(),
             py::arg("slack_unit") = "score",
             "Calibrates the gate from the (M, M) self-scores g(r_j, r_k) of any comparator (row = query clip j) "
             "with slack `slack` in slack_unit: \"score\", \"spread\" or \"step\" (per clip, times its self-score's "
             "drop to its adjacent clips; beyond the paper), as a Reference does for the model.");
  module.def("tracking_window", &tracking_window, py::arg("track_pace"), py::arg("score_every"),
             py::arg("window_step"),
             "Reference clips a tracked match may move between two scored steps: the `window` of a ProgressGate "
             "that follows RewardSession's track_pace.");
  py::class_<ProgressGate>(module, "ProgressGate",
                           "The reward rule on score rows: best match (or tracked match), confidence gate, "
                           "monotone progress, reward by mode. Replays stored rows (Step.scores) under another "
                           "mode or gate, or rewards the rows of a comparator of your own.")
      .def(py::init(&make_gate), py::arg("progress_labels"), py::arg("thresholds"), py::kw_only(),
           py::arg("mode") = "binary", py::arg("window") = 0,
           "One progress label and one threshold per reference clip (e.g. from calibrate_gate); mode as "
           "RewardSession's; window from tracking_window (0: the paper's rule).")
      .def_static("from_calibration", &gate_from_calibration, py::arg("calibration"), py::kw_only(),
                  py::arg("mode") = "binary", py::arg("track_pace") = 0.0, py::arg("score_every") = 1,
                  py::arg("window_step") = 1,
                  "The gate of a RewardSession with these options on a reference calibrated as `calibration` "
                  "whose clips start every window_step frames, scoring every score_every frames.")
      .def("score", &score, py::arg("row"),
           "The Step of a scored frame whose scores against the reference clips are `row` (M,); its "
           "frame_index is 0 and its scores empty (the gate counts no frames and keeps no rows).")
      .def("skip", &skip, "The Step of a frame that is not scored: reward 0, the progress so far.")
      .def("reset", &ProgressGate::reset, "Starts a new episode: progress 0, tracking starts over.")
      .def_property_readonly("progress", &ProgressGate::progress)
      .def_property_readonly("clip_count", &ProgressGate::clip_count);
}

}  // namespace rarm::python
