// SPDX-License-Identifier: Apache-2.0
// rarm::Reference: one successful demonstration, encoded once and shared by every session that is
// rewarded against it (model.md §3).
#pragma once

#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "rarm/config.h"
#include "rarm/frame.h"
#include "rarm/frame_transform.h"
#include "rarm/model.h"
#include "rarm/progress_gate.h"
#include "rarm/thread_pool.h"
#include "rarm/video.h"

namespace rarm {

namespace detail {
struct ReferenceImpl;
struct ImplAccess;
}

/// Called with (done, total) while long work runs; may be empty.
using ProgressCallback = std::function<void(int64_t done, int64_t total)>;

struct ReferenceOptions {
  /// Frames between consecutive frames of a clip; 0 = the model's `frame_stride`. Rollout sessions use the
  /// same stride, so that rollout and reference clips span the same time.
  int frame_stride = 0;
  /// Reference clips start every `window_step` frames (model.md §3: 1).
  int window_step = 1;
  /// Slack Δ of the confidence gate; unset = the model's `gate_slack`.
  std::optional<double> slack;
  /// Unit of `slack`; unset = the model's `gate_slack_unit`.
  std::optional<SlackUnit> slack_unit;
  /// Changes of frames before the model sees them (frame_transform.h), prepared from this demonstration and
  /// applied, in this order, by every session on the reference; none by default. The options beyond the paper
  /// that are frame transforms live in rarm/experimental/: `view_alignment()`, `colour_matching()`,
  /// `change_rebasing()` and `focus()`. A reference pays only for the transforms it is given.
  std::vector<std::shared_ptr<const FrameTransform>> transforms;
  /// Threads for encoding and calibration (ignored when `pool` is set).
  int n_threads = 1;
  /// A caller-owned pool to compute on instead of a pool of `n_threads`.
  ThreadPool* pool = nullptr;
  /// Reports progress as (done, total) with total = frames + clips: frames encoded, then clips calibrated.
  ProgressCallback progress;
};

/// The reference clips r_j with cached keys/values, their progress labels π_j = j/(M−1), self-comparison
/// maxima m_j = max_k g(r_j, r_k) and gate thresholds δ_j = m_j − Δ. Immutable and thread-safe.
class Reference {
 public:
  /// Encodes `frames` (time order, any size, RGB or BGR). Throws rarm::Error(kArgument) if there are fewer
  /// than (T−1)·stride + 1 frames, if every frame is blank (is_blank_frame), naming the frame that is
  /// invalid, or naming the transform that cannot work with this demonstration.
  static std::shared_ptr<const Reference> from_frames(std::shared_ptr<const Model> model,
                                                      const std::vector<FrameView>& frames,
                                                      const ReferenceOptions& options = {});
  /// Reads a video file or a folder of images (see `read_frames`) and encodes it.
  static std::shared_ptr<const Reference> from_file(std::shared_ptr<const Model> model,
                                                    const std::string& path,
                                                    const ReferenceOptions& options = {},
                                                    const ReadOptions& read = {});

  ~Reference();
  Reference(const Reference&) = delete;
  Reference& operator=(const Reference&) = delete;

  const Model& model() const noexcept;
  const std::shared_ptr<const Model>& model_ptr() const noexcept;
  int frame_count() const noexcept;  ///< N
  int clip_count() const noexcept;   ///< M
  int frame_stride() const noexcept;
  /// First frame of clip j.
  int clip_start(int j) const noexcept;
  const std::vector<float>& progress_labels() const noexcept;  ///< π_j
  const std::vector<float>& self_max() const noexcept;         ///< m_j
  const std::vector<float>& thresholds() const noexcept;       ///< δ_j
  /// Δ in score units (the slack after converting a `kSpread` slack; with `kStep`, the mean over the clips).
  float slack() const noexcept;
  /// Standard deviation of the off-diagonal self-comparison scores g(r_j, r_k), j ≠ k (0 if M = 1).
  float score_spread() const noexcept;
  /// g(r_i, r_j) for all i, j, row-major M×M (row = query clip).
  const std::vector<float>& self_scores() const noexcept;
  /// Everything the gate takes from the self-scores (the labels, maxima, thresholds, slack and spread above).
  const GateCalibration& calibration() const noexcept;
  /// ReferenceOptions::transforms with what each prepared of this demonstration.
  const std::vector<PreparedTransform>& transforms() const noexcept;

 private:
  friend struct detail::ImplAccess;
  explicit Reference(std::unique_ptr<detail::ReferenceImpl> impl);
  std::unique_ptr<detail::ReferenceImpl> impl_;
};

}  // namespace rarm
