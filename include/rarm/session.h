// SPDX-License-Identifier: Apache-2.0
// rarm::RewardSession: one episode stream scored against a Reference (model.md §3).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

#include "rarm/frame.h"
#include "rarm/frame_transform.h"
#include "rarm/reference.h"
#include "rarm/score_source.h"
#include "rarm/thread_pool.h"

namespace rarm {

/// How a scored step's reward is computed from the progress p_t.
enum class RewardMode {
  kBinary,      ///< r = 1 when p_t > p_{t−1}, else 0 (the paper)
  kDelta,       ///< r = p_t − p_{t−1}; the rewards of an episode sum to its final progress
  kUngated,     ///< ablation: like kBinary with every best match accepted (Δ = ∞)
  kSimilarity,  ///< ablation: r = max_j g(c_t, r_j), the paper's "similarity reward"
};

/// "binary", "delta", "ungated", "similarity"; `parse_reward_mode` throws rarm::Error(kArgument).
const char* reward_mode_name(RewardMode mode) noexcept;
RewardMode parse_reward_mode(const std::string& name);

struct SessionOptions {
  /// Score every k-th frame once a full clip exists (the paper scores real-robot rollouts every 4 steps).
  int score_every = 1;
  RewardMode mode = RewardMode::kBinary;
  /// Beyond the paper, off (0) by default. model.md §3 takes each scored step's best match j* on its own, so
  /// one noisy row can send j* anywhere along the reference. With a pace P > 0, j* is instead where the best
  /// path through the episode's score rows ends (the path's score: the sum of its clips' scores), among the
  /// paths that move at most as far between scored steps as a rollout at P times the reference's pace does,
  /// forwards or backwards (so a rollout played backwards is followed backwards). The gate, progress and
  /// rewards then work on that j* as before.
  double track_pace = 0.0;
  /// Changes of every frame before the model sees it, applied in this order, each set from the episode's first
  /// frame (frame_transform.h); none by default. The options beyond the paper that are frame transforms live in
  /// rarm/experimental/: view alignment (`view_alignment()`) and colour matching (`colour_matching()`). They need
  /// the frames themselves, so `push_encoded` refuses a session with any.
  std::vector<std::shared_ptr<const FrameTransform>> transforms;
  /// Fill `Step::scores` with the whole score row g(c_t, r_·) at every scored step.
  bool keep_scores = false;
  /// Threads of the session's own pool (ignored when `pool` is set).
  int n_threads = 1;
  /// A caller-owned pool to compute on; it must outlive the session.
  ThreadPool* pool = nullptr;
};

/// What one pushed frame produced. Unscored frames carry reward 0 and the progress so far.
struct Step {
  int64_t frame_index = 0;  ///< 0-based index of the frame in the episode
  bool scored = false;      ///< a full clip existed and this frame was due for scoring
  float reward = 0.0f;
  float progress = 0.0f;    ///< p_t after this frame
  int matched_clip = -1;    ///< j* (scored steps only): the row's best match, or the tracked one
  float match_score = std::numeric_limits<float>::quiet_NaN();  ///< g(c_t, r_{j*})
  float threshold = std::numeric_limits<float>::quiet_NaN();    ///< δ_{j*}
  bool confident = false;   ///< match_score ≥ threshold (always true in kUngated), and the clip is not blank
  /// Scored steps only: a frame of the clip is blank (is_blank_frame). Such a step is never confident and
  /// earns nothing, in every mode: no progress, reward 0 (also in kSimilarity, where 0 is what an unscored
  /// step earns). Frames given to `push_encoded` are never taken as blank.
  bool blank = false;
  std::vector<float> scores;  ///< g(c_t, r_j) for all j, when `keep_scores`
};

/// Not thread-safe: one session per stream. Many sessions may share a Model and a Reference across
/// threads. Each frame is encoded at most once, and only if a scored clip will use it; memory stays bounded
/// by the clip window, whatever the episode length.
class RewardSession {
 public:
  explicit RewardSession(std::shared_ptr<const Reference> reference, const SessionOptions& options = {});
  /// A session whose score rows come from `source` (score_source.h) instead of a Reference's model: the same
  /// schedule, blank-frame rule, gate and rewards. `push` and `push_all` take frames as they are:
  /// `transforms`, `push_encoded` and `push_batch` need a Reference and are refused.
  explicit RewardSession(std::shared_ptr<const ScoreSource> source, const SessionOptions& options = {});
  ~RewardSession();
  RewardSession(RewardSession&&) noexcept;
  RewardSession& operator=(RewardSession&&) noexcept;

  /// Adds the next frame of the episode. A frame that is rejected (rarm::Error) leaves the session as it
  /// was, so the caller may push a corrected frame. A blank frame (is_blank_frame) is accepted, but no clip
  /// holding it earns anything (Step::blank).
  Step push(const FrameView& frame);
  /// Pushes a whole rollout at once, encoding its frames in batches; returns the same Steps as pushing them
  /// one by one.
  std::vector<Step> push_all(const std::vector<FrameView>& frames);
  /// Adds the next frame as its pooled tokens (G²·D floats from `Model::encode_frame(s)` of this session's
  /// model) and returns the Step that pushing the frame itself gives: one camera stream scored against
  /// several references of one model is then encoded once. Encode the frame cropped to the reference's
  /// focus (`reference_focus(*reference).crop(frame)`, rarm/experimental/focus.h), as push() does. A vector of
  /// the wrong size, or holding NaN or ±Inf, is rejected (rarm::Error naming the frame and the value) and
  /// leaves the session as it was.
  /// Tokens carry no pixels: the blank-frame rule of push() (is_blank_frame) cannot apply to them.
  Step push_encoded(const std::vector<float>& pooled_frame);
  /// Starts a new episode: progress 0, frame history cleared. The reference stays.
  void reset();

  /// Pushes one frame into each session (vectorised environments), encoding all frames in one batch on
  /// `pool`. All frames are checked before any session changes; a bad frame throws naming its index.
  static std::vector<Step> push_batch(const std::vector<RewardSession*>& sessions,
                                      const std::vector<FrameView>& frames, ThreadPool& pool);

  float progress() const noexcept;
  int64_t frames_seen() const noexcept;
  /// Frames of this episode that went through the encoder, or came encoded, and that a scored clip uses.
  int64_t frames_encoded() const noexcept;
  const SessionOptions& options() const noexcept;
  /// The episode state of `options().transforms[i]`; null before the episode's first frame or past the last.
  const FrameTransform::Episode* transform_state(size_t i) const noexcept;
  /// The Reference of a session made on one; a session on a ScoreSource has none (reference_ptr() is null,
  /// and reference() must not be called).
  const Reference& reference() const noexcept;
  const std::shared_ptr<const Reference>& reference_ptr() const noexcept;

 private:
  struct State;
  std::unique_ptr<State> state_;
};

}  // namespace rarm
