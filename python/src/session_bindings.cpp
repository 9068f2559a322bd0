// SPDX-License-Identifier: Apache-2.0
// rarm.RewardSession and rarm.Step.
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <atomic>
#include <memory>
#include <optional>
#include <set>
#include <sstream>
#include <string>
#include <utility>
#include <vector>

#include "arrays.h"
#include "bindings.h"
#include "frames.h"
#include "rarm/error.h"
#include "rarm/experimental/overlay_repair.h"
#include "rarm/experimental/view_align.h"
#include "rarm/multi_camera.h"
#include "rarm/session.h"

namespace py = pybind11;

namespace rarm::python {
namespace {

// A RewardSession as Python holds it. Its calls run without the GIL, so two Python threads could otherwise
// enter the same (not thread-safe) session at once; `in_use` turns that into an error.
struct PySession {
  PySession(std::shared_ptr<Reference> shared_reference, const SessionOptions& options)
      : reference(shared_reference), session(std::move(shared_reference), options) {}

  std::shared_ptr<Reference> reference;  // the Python-visible holder of session.reference()
  RewardSession session;
  std::atomic<bool> in_use{false};
};

// A MultiCameraSession as Python holds it, guarded like PySession.
struct PyMultiCameraSession {
  PyMultiCameraSession(const std::vector<std::shared_ptr<Reference>>& camera_references,
                       const SessionOptions& options, const MultiCameraOptions& combine)
      : references(camera_references),
        session(std::vector<std::shared_ptr<const Reference>>(camera_references.begin(), camera_references.end()),
                options, combine) {}

  std::vector<std::shared_ptr<Reference>> references;  // the Python-visible holders, one per camera
  MultiCameraSession session;
  std::atomic<bool> in_use{false};
};

// An OverlayRepairSession as Python holds it, guarded like PySession.
struct PyOverlayRepairSession {
  explicit PyOverlayRepairSession(OverlayRepairSession repairing) : session(std::move(repairing)) {}

  OverlayRepairSession session;
  std::atomic<bool> in_use{false};
};

// Marks sessions as in use for its lifetime; throws rarm::Error(kArgument) if one already is.
class ExclusiveUse {
 public:
  explicit ExclusiveUse(const std::vector<PySession*>& sessions) {
    for (PySession* s : sessions) take(s->in_use, "a RewardSession");
  }
  explicit ExclusiveUse(PyMultiCameraSession& session) { take(session.in_use, "a MultiCameraSession"); }
  explicit ExclusiveUse(PyOverlayRepairSession& session) { take(session.in_use, "an OverlayRepairSession"); }
  ~ExclusiveUse() { release(); }
  ExclusiveUse(const ExclusiveUse&) = delete;
  ExclusiveUse& operator=(const ExclusiveUse&) = delete;

 private:
  void take(std::atomic<bool>& in_use, const char* what) {
    if (in_use.exchange(true)) {
      release();
      throw Error(ErrorCode::kArgument, std::string(what) +
                                            " is in use by another thread; a session is not thread-safe: use one "
                                            "session per thread");
    }
    taken_.push_back(&in_use);
  }
  void release() {
    for (std::atomic<bool>* in_use : taken_) in_use->store(false);
    taken_.clear();
  }
  std::vector<std::atomic<bool>*> taken_;
};

const SessionOptions& options_of(const PySession& s) { return s.session.options(); }

// The keyword options RewardSession and MultiCameraSession share.
SessionOptions session_options(int score_every, const std::string& mode, double track_pace, bool keep_scores,
                               int threads) {
  SessionOptions options;
  options.score_every = score_every;
  options.mode = parse_reward_mode(mode);
  options.gate.track_pace = track_pace;
  options.keep_scores = keep_scores;
  options.n_threads = threads;
  return options;
}

constexpr const char* kSessionOptionsDoc =
    "score_every: score every k-th frame once a full clip exists. mode: \"binary\" (the paper), "
    "\"delta\" (rewards sum to the final progress), \"ungated\" or \"similarity\" (ablations). "
    "track_pace: follow the best match along the reference for rollouts up to this many times the "
    "reference's pace (beyond the paper; 0, the default, is off). keep_scores: fill Step.scores. threads: "
    "the session's own compute threads.";

std::string format_float(float value) { return py::str(py::float_(value)); }

std::string step_repr(const Step& s) {
  std::string text = "rarm.Step(frame_index=" + std::to_string(s.frame_index) +
                     ", scored=" + (s.scored ? "True" : "False") + ", reward=" + format_float(s.reward) +
                     ", progress=" + format_float(s.progress);
  if (s.scored) {
    text += ", matched_clip=" + std::to_string(s.matched_clip) +
            ", match_score=" + format_float(s.match_score) + ", threshold=" + format_float(s.threshold) +
            ", confident=" + (s.confident ? "True" : "False");
  }
  return text + ")";
}

void bind_step(py::module_& module) {
  py::class_<Step>(module, "Step",
                   "What one pushed frame produced. Unscored frames carry reward 0 and the progress so far; "
                   "matched_clip is -1 and match_score/threshold are NaN on them.")
      .def_readonly("frame_index", &Step::frame_index, "0-based index of the frame in the episode.")
      .def_readonly("scored", &Step::scored, "A full clip existed and this frame was due for scoring.")
      .def_readonly("reward", &Step::reward)
      .def_readonly("progress", &Step::progress, "p_t after this frame.")
      .def_readonly("matched_clip", &Step::matched_clip, "j*, the best-matching reference clip.")
      .def_readonly("match_score", &Step::match_score, "g(c_t, r_j*).")
      .def_readonly("threshold", &Step::threshold, "δ_j*.")
      .def_readonly("confident", &Step::confident, "match_score ≥ threshold, and the clip is not blank.")
      .def_readonly("blank", &Step::blank,
                    "A frame of the scored clip is blank (every channel's spread under 1 level): never "
                    "confident, no reward.")
      .def_property_readonly(
          "scores",
          [](py::object self) {
            const auto& step = self.cast<const Step&>();
            return readonly_view(step.scores, {static_cast<py::ssize_t>(step.scores.size())}, self);
          },
          "g(c_t, r_j) for every j, float32 (M,), on scored steps of a session with keep_scores=True; "
          "else empty.")
      .def("__repr__", &step_repr);
}

// A pool of `threads` threads kept for the calling thread, so that a vector env's step loop does not start
// and join threads on every call; one per calling thread, since a pool serves one caller at a time.
ThreadPool& batch_pool(int threads) {
  thread_local std::unique_ptr<ThreadPool> pool;
  if (!pool || pool->size() != threads) pool = std::make_unique<ThreadPool>(threads);
  return *pool;
}

std::vector<Step> push_batch(const std::vector<PySession*>& sessions, const py::object& frames,
                             bool bgr, int threads) {
  if (std::set<PySession*>(sessions.begin(), sessions.end()).size() != sessions.size()) {
    throw Error(ErrorCode::kArgument, "push_batch: a session appears more than once");
  }
  const BorrowedFrames borrowed = borrow_frames(frames, bgr);
  if (borrowed.views.size() != sessions.size()) {
    throw Error(ErrorCode::kArgument, "push_batch: " + std::to_string(sessions.size()) + " sessions but " +
                                          std::to_string(borrowed.views.size()) + " frames");
  }
  const ExclusiveUse exclusive(sessions);
  std::vector<RewardSession*> targets;
  for (PySession* s : sessions) targets.push_back(&s->session);
  py::gil_scoped_release release;
  return RewardSession::push_batch(targets, borrowed.views, batch_pool(threads));
}

// One frame per camera, each checked as push() checks a frame; errors name the camera.
BorrowedFrames borrow_camera_frames(const py::object& frames, bool bgr) {
  if (!py::isinstance<py::iterable>(frames)) {
    throw Error(ErrorCode::kShape, std::string("frames: expected a sequence of one (H, W, 3) frame per camera, got ") +
                                       Py_TYPE(frames.ptr())->tp_name);
  }
  BorrowedFrames borrowed;
  for (py::handle item : py::reinterpret_borrow<py::iterable>(frames)) {
    BorrowedFrames one;
    try {
      one = borrow_frame(item, bgr);
    } catch (const Error& e) {
      throw Error(e.code(), "camera " + std::to_string(borrowed.views.size()) + ": " + e.message());
    }
    borrowed.owners.push_back(std::move(one.owners.front()));
    borrowed.views.push_back(one.views.front());
  }
  return borrowed;
}

void bind_multi_camera_session(py::module_& module) {
  const std::string init_doc = std::string(kSessionOptionsDoc) +
                               " max_clip_spread: the largest difference, in reference clips, between the cameras' "
                               "matched clips for a step to count as one match. Raises rarm.Error naming the camera "
                               "when the references' clip counts or clip schedules differ.";
  py::class_<PyMultiCameraSession>(
      module, "MultiCameraSession",
      "One time step of several cameras scored together, each camera against its own reference of the same "
      "demonstration (same model, same clips). Each camera runs its own gate; a scored step is confident only if "
      "every camera's is and their matched clips lie within max_clip_spread of each other (mode \"ungated\" "
      "accepts every match that is not blank). Its matched clip is the lowest of the cameras', and its progress and "
      "reward follow the mode from that match as in a RewardSession; \"similarity\" pays the lowest of the "
      "cameras' similarity rewards. A blank frame on any camera earns nothing. With one camera it gives a "
      "RewardSession's Steps. Not thread-safe: one session per robot stream.")
      .def(py::init([](const std::vector<std::shared_ptr<Reference>>& references, int score_every,
                       const std::string& mode, double track_pace, bool keep_scores, int threads,
                       int max_clip_spread) {
             MultiCameraOptions combine;
             combine.max_clip_spread = max_clip_spread;
             return std::make_unique<PyMultiCameraSession>(
                 references, session_options(score_every, mode, track_pace, keep_scores, threads), combine);
           }),
           py::arg("references"), py::kw_only(), py::arg("score_every") = 1, py::arg("mode") = "binary",
           py::arg("track_pace") = 0.0, py::arg("keep_scores") = false, py::arg("threads") = 1,
           py::arg("max_clip_spread") = MultiCameraOptions{}.max_clip_spread, init_doc.c_str())
      .def(
          "push",
          [](PyMultiCameraSession& s, const py::object& frames, bool bgr) {
            const BorrowedFrames borrowed = borrow_camera_frames(frames, bgr);
            const ExclusiveUse exclusive(s);
            py::gil_scoped_release release;
            return s.session.push(borrowed.views);
          },
          py::arg("frames"), py::kw_only(), py::arg("bgr") = false,
          "Adds this time step's frames, frames[i] camera i's (H, W, 3) uint8 array (RGB; bgr=True: BGR; cameras "
          "may differ in size), read in place; returns the cameras' combined Step. With keep_scores, its scores are "
          "the cameras' rows one after another. The wrong number of frames or a rejected frame raises rarm.Error "
          "naming the camera and leaves every camera as it was.")
      .def(
          "camera_step",
          [](PyMultiCameraSession& s, size_t camera) {
            const ExclusiveUse exclusive(s);
            return s.session.camera_step(camera);
          },
          py::arg("camera"), "Camera i's own Step of the last push: what that camera alone would have given.")
      .def(
          "reset",
          [](PyMultiCameraSession& s) {
            const ExclusiveUse exclusive(s);
            s.session.reset();
          },
          "Starts a new episode on every camera: progress 0, frame history cleared; the references stay.")
      .def_property_readonly("progress",
                             [](PyMultiCameraSession& s) {
                               const ExclusiveUse exclusive(s);
                               return s.session.progress();
                             },
                             "The combined progress.")
      .def_property_readonly("frames_seen",
                             [](PyMultiCameraSession& s) {
                               const ExclusiveUse exclusive(s);
                               return s.session.frames_seen();
                             })
      .def_property_readonly("cameras", [](const PyMultiCameraSession& s) { return s.session.cameras(); })
      .def_property_readonly("references", [](const PyMultiCameraSession& s) { return s.references; })
      .def_property_readonly("mode",
                             [](const PyMultiCameraSession& s) { return reward_mode_name(s.session.options().mode); })
      .def_property_readonly("max_clip_spread",
                             [](const PyMultiCameraSession& s) { return s.session.combine_options().max_clip_spread; })
      .def("__repr__", [](const PyMultiCameraSession& s) {
        std::ostringstream text;
        text << "rarm.MultiCameraSession(cameras=" << s.session.cameras()
             << ", mode=" << reward_mode_name(s.session.options().mode)
             << ", max_clip_spread=" << s.session.combine_options().max_clip_spread << ")";
        return text.str();
      });
}

OverlayRepairOptions repair_options(int level, int grow, double min_area) {
  OverlayRepairOptions options;
  options.level = level;
  options.grow = grow;
  options.min_area = min_area;
  return options;
}

constexpr const char* kRepairOptionsDoc =
    "level: a pixel of the episode's first frame is unlike the demonstration where, against every demonstration "
    "frame, some channel differs by more; grow: pixels the overlay is grown by; min_area: the least share of the "
    "frame an overlay must cover to be repaired.";

void bind_overlay_repair(py::module_& module) {
  module.def(
      "find_overlay",
      [](const py::object& demonstration, const py::object& first_frame, bool bgr, int level, int grow,
         double min_area) -> py::object {
        const BorrowedFrames demo = borrow_frames(demonstration, bgr);
        const BorrowedFrames first = borrow_frame(first_frame, bgr);
        std::vector<uint8_t> mask;
        {
          py::gil_scoped_release release;
          std::vector<Image> images;
          for (const FrameView& view : demo.views) images.push_back(image_of(view));
          mask = find_overlay(images, first.views.front(), repair_options(level, grow, min_area));
        }
        if (mask.empty()) return py::none();
        const FrameView& view = first.views.front();
        py::array_t<bool> out({view.height, view.width});
        std::copy(mask.begin(), mask.end(), out.mutable_data());
        return std::move(out);
      },
      py::arg("demonstration"), py::arg("first_frame"), py::kw_only(), py::arg("bgr") = false,
      py::arg("level") = OverlayRepairOptions{}.level, py::arg("grow") = OverlayRepairOptions{}.grow,
      py::arg("min_area") = OverlayRepairOptions{}.min_area,
      (std::string("Beyond the paper: the (H, W) bool mask of what in an episode's first frame looks unlike "
                   "anything the demonstration ((N, H, W, 3) uint8) shows at the same pixel, cleaned up, its holes "
                   "filled and grown; None when it covers less than min_area. ") + kRepairOptionsDoc)
          .c_str());

  py::class_<PyOverlayRepairSession>(
      module, "OverlayRepairSession",
      "Beyond the paper: a RewardSession that repairs a highlight or an occluder staying put in the camera's image. "
      "Each episode's first frame sets its overlay (find_overlay); under it every frame of the episode and of the "
      "demonstration shows the demonstration's first frame, and the demonstration is encoded again for that "
      "episode (the cost of a Reference, once per episode with an overlay). Not thread-safe.")
      .def(py::init([](const py::object& frames, const std::shared_ptr<Model>& model, bool bgr, int frame_stride,
                       int window_step, std::optional<double> slack, int score_every, const std::string& mode,
                       double track_pace, bool keep_scores, int threads, int level, int grow, double min_area) {
             const BorrowedFrames borrowed = borrow_frames(frames, bgr);
             std::shared_ptr<const Model> chosen = model_or_default(model);
             ReferenceOptions reference;
             reference.frame_stride = frame_stride;
             reference.window_step = window_step;
             reference.slack = slack;
             const SessionOptions session = session_options(score_every, mode, track_pace, keep_scores, threads);
             py::gil_scoped_release release;
             return std::make_unique<PyOverlayRepairSession>(OverlayRepairSession(
                 std::move(chosen), borrowed.views, reference, session, repair_options(level, grow, min_area)));
           }),
           py::arg("frames"), py::arg("model") = nullptr, py::kw_only(), py::arg("bgr") = false,
           py::arg("frame_stride") = 0, py::arg("window_step") = 1, py::arg("slack") = std::nullopt,
           py::arg("score_every") = 1, py::arg("mode") = "binary", py::arg("track_pace") = 0.0,
           py::arg("keep_scores") = false, py::arg("threads") = 1, py::arg("level") = OverlayRepairOptions{}.level,
           py::arg("grow") = OverlayRepairOptions{}.grow, py::arg("min_area") = OverlayRepairOptions{}.min_area,
           (std::string("frames: the demonstration, as Reference.from_frames takes it, with its frame_stride, "
                        "window_step and slack. ") + kSessionOptionsDoc + " " + kRepairOptionsDoc)
               .c_str())
      .def(
          "push",
          [](PyOverlayRepairSession& s, const py::object& frame, bool bgr) {
            const BorrowedFrames borrowed = borrow_frame(frame, bgr);
            const ExclusiveUse exclusive(s);
            py::gil_scoped_release release;
            return s.session.push(borrowed.views.front());
          },
          py::arg("frame"), py::kw_only(), py::arg("bgr") = false,
          "As RewardSession.push; frames must have the demonstration's size.")
      .def(
          "push_all",
          [](PyOverlayRepairSession& s, const py::object& frames, bool bgr) {
            const BorrowedFrames borrowed = borrow_frames(frames, bgr);
            const ExclusiveUse exclusive(s);
            py::gil_scoped_release release;
            return s.session.push_all(borrowed.views);
          },
          py::arg("frames"), py::kw_only(), py::arg("bgr") = false, "As RewardSession.push_all.")
      .def(
          "reset",
          [](PyOverlayRepairSession& s) {
            const ExclusiveUse exclusive(s);
            s.session.reset();
          },
          "Starts a new episode; its first frame sets its overlay.")
      .def_property_readonly("progress",
                             [](PyOverlayRepairSession& s) {
                               const ExclusiveUse exclusive(s);
                               return s.session.progress();
                             })
      .def_property_readonly("frames_seen",
                             [](PyOverlayRepairSession& s) {
                               const ExclusiveUse exclusive(s);
                               return s.session.frames_seen();
                             })
      .def_property_readonly(
          "overlay_area",
          [](PyOverlayRepairSession& s) {
            const ExclusiveUse exclusive(s);
            return s.session.overlay_area();
          },
          "The share of the frame repaired in this episode; 0 with no overlay or before its first frame.")
      .def_property_readonly(
          "reference",
          [](PyOverlayRepairSession& s) {
            const ExclusiveUse exclusive(s);
            return std::const_pointer_cast<Reference>(s.session.reference());
          },
          "The Reference this (or, until the next episode's first frame, the last) episode is scored against.");
}

}  // namespace

void bind_session(py::module_& module) {
  bind_step(module);
  const std::string session_doc =
      std::string(kSessionOptionsDoc) + " The session applies the reference's frame transforms (Reference.transforms).";
  py::class_<PySession>(
      module, "RewardSession",
      "One episode stream scored against a Reference. Not thread-safe: use one session per environment "
      "(and per thread); many sessions may share a Model and a Reference.")
      .def(py::init([](std::shared_ptr<Reference> reference, int score_every, const std::string& mode,
                       double track_pace, bool keep_scores, int threads) {
             return std::make_unique<PySession>(
                 std::move(reference), session_options(score_every, mode, track_pace, keep_scores, threads));
           }),
           py::arg("reference"), py::kw_only(), py::arg("score_every") = 1, py::arg("mode") = "binary",
           py::arg("track_pace") = 0.0,
           py::arg("keep_scores") = false, py::arg("threads") = 1,
           session_doc.c_str())
      .def(
          "push",
          [](PySession& s, const py::object& frame, bool bgr) {
            const BorrowedFrames borrowed = borrow_frame(frame, bgr);
            const ExclusiveUse exclusive({&s});
            py::gil_scoped_release release;
            return s.session.push(borrowed.views.front());
          },
          py::arg("frame"), py::kw_only(), py::arg("bgr") = false,
          "Adds the episode's next frame, an (H, W, 3) uint8 array (RGB; bgr=True: BGR), read in place. A "
          "rejected frame raises rarm.Error and leaves the session as it was.")
      .def(
          "push_all",
          [](PySession& s, const py::object& frames, bool bgr) {
            const BorrowedFrames borrowed = borrow_frames(frames, bgr);
            const ExclusiveUse exclusive({&s});
            py::gil_scoped_release release;
            return s.session.push_all(borrowed.views);
          },
          py::arg("frames"), py::kw_only(), py::arg("bgr") = false,
          "Pushes a whole rollout ((N, H, W, 3) array or sequence of frames) in batches; returns the same "
          "Steps as pushing the frames one by one.")
      .def(
          "push_encoded",
          [](PySession& s, const FloatArray& tokens) {
            const std::vector<float> pooled = to_vector(tokens);
            const ExclusiveUse exclusive({&s});
            py::gil_scoped_release release;
            return s.session.push_encoded(pooled);
          },
          py::arg("tokens"),
          "Adds the episode's next frame as its pooled tokens, a float32 (G², D) array from "
          "Model.encode_frame (or a row of Model.encode_frames) of this session's model; returns the Step "
          "that pushing the frame gives. One camera stream scored against several references is then encoded "
          "once. Tokens of the wrong size raise rarm.Error and leave the session as it was.")
      .def(
          "reset",
          [](PySession& s) {
            const ExclusiveUse exclusive({&s});
            s.session.reset();
          },
          "Starts a new episode: progress 0, frame history cleared; the reference stays.")
      .def_static("push_batch", &push_batch, py::arg("sessions"), py::arg("frames"), py::kw_only(),
                  py::arg("bgr") = false, py::arg("threads") = 1,
                  "Pushes frames[i] into sessions[i] for every i (vectorised environments), encoding all "
                  "frames in one batch on `threads` threads. Every frame is checked before any session "
                  "changes.")
      .def_property_readonly("progress",
                             [](PySession& s) {
                               const ExclusiveUse exclusive({&s});
                               return s.session.progress();
                             })
      .def_property_readonly("frames_seen",
                             [](PySession& s) {
                               const ExclusiveUse exclusive({&s});
                               return s.session.frames_seen();
                             })
      .def_property_readonly(
          "view_alignment",
          [](PySession& s) -> py::object {
            const ExclusiveUse exclusive({&s});
            const ViewAlignment* alignment = view_alignment_of(s.session);
            if (!alignment) return py::none();
            py::dict out;
            out["moves"] = alignment->moves();
            out["correlation_before"] = alignment->correlation_before();
            out["correlation_after"] = alignment->correlation_after();
            out["homography"] = take_as_array(std::vector<double>(alignment->homography().begin(),
                                                                  alignment->homography().end()), {3, 3});
            return std::move(out);
          },
          "With align_view, after the episode's first frame: a dict of `moves` (whether frames are resampled), "
          "`correlation_before` and `correlation_after` (of the first frame with the reference's over the still "
          "view, as it is and through the map found, kept or not) and `homography` (3×3 float64, reference to "
          "rollout coordinates in units of the frame's width and height; the identity when nothing moves). None "
          "before the first frame or when the reference has no align_view.")
      .def_property_readonly("reference", [](const PySession& s) { return s.reference; })
      .def_property_readonly("mode", [](const PySession& s) { return reward_mode_name(options_of(s).mode); })
      .def_property_readonly("score_every", [](const PySession& s) { return options_of(s).score_every; })
      .def_property_readonly("track_pace", [](const PySession& s) { return options_of(s).gate.track_pace; })
      .def_property_readonly("keep_scores", [](const PySession& s) { return options_of(s).keep_scores; })
      .def_property_readonly("threads", [](const PySession& s) { return options_of(s).n_threads; })
      .def("__repr__", [](const PySession& s) {  // options only: the state may be changing in another thread
        std::ostringstream text;
        text << "rarm.RewardSession(mode=" << reward_mode_name(options_of(s).mode)
             << ", score_every=" << options_of(s).score_every << ", track_pace=" << options_of(s).gate.track_pace
             << ")";
        return text.str();
      });
  bind_multi_camera_session(module);
  bind_overlay_repair(module);
}

}  // namespace rarm::python
