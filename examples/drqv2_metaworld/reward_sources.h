// SPDX-License-Identifier: Apache-2.0
// Where a run's training reward comes from. Every source sees the same lock-step agent steps of N envs: the
// rendered frame (when it asked for frames) and the simulator's outcome of the step.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <rarm/rarm.h>
#include <rarm/sim/renderer.h>

#include "metaworld_env.h"
#include "temporal_ot.h"

namespace rarm::drqv2 {

class RewardSource {
 public:
  virtual ~RewardSource() = default;
  /// Whether `step` reads frames (the loop renders only when some source or the agent needs them).
  virtual bool needs_frames() const = 0;
  /// Every env starts an episode; `frames[i]` is env i's reset frame (null without frames).
  virtual void begin_episodes(const std::vector<const sim::RgbFrame*>& frames) = 0;
  /// The rewards of one agent step of every env, in env order.
  virtual std::vector<float> step(const std::vector<const sim::RgbFrame*>& frames,
                                  const std::vector<AgentStepResult>& results) = 0;
  /// Env `env`'s episode ended; a source that rewards whole episodes rewrites `rewards` (one per agent step).
  virtual void finish_episode(int env, std::vector<float>& rewards) {
    (void)env;
    (void)rewards;
  }
  /// What a resumed run must restore (TemporalOT's reward scale); empty for stateless sources.
  virtual std::string save_state() const { return {}; }
  virtual void load_state(const std::string& state) { (void)state; }
};

/// The reward names `--reward` accepts, and the same as one comma-separated list for messages.
const std::vector<std::string>& reward_names();
std::string reward_list();

struct RewardContext {
  std::string name;  ///< rarm, rarm-delta, rarm-ungated, rarm-similarity, pixels, sparse, shaped, oracle, temporalot
  int envs = 1;
  std::shared_ptr<const Reference> reference;  ///< rarm*, pixels (its clip shape) and temporalot
  std::vector<FrameView> demo_frames;          ///< pixels and temporalot: the demonstration's frames (packed RGB)
  double pixel_slack = 0.0;                    ///< pixels: its slack, in units of its score spread
  double track_pace = 2.0;                     ///< rarm*, pixels: the session's match tracking (0 = the paper's)
  ThreadPool* pool = nullptr;                  ///< rarm* and temporalot: where the model runs
  TemporalOtOptions temporal_ot;
};

/// Throws std::invalid_argument for an unknown name, listing the known ones.
std::unique_ptr<RewardSource> make_reward_source(const RewardContext& context);

/// One feature vector per frame for TemporalOT: the model's pooled frame tokens averaged over the grid.
std::vector<float> mean_frame_features(const Model& model, const std::vector<FrameView>& frames, ThreadPool& pool);

}  // namespace rarm::drqv2
