// SPDX-License-Identifier: Apache-2.0
// The DrQ-v2 training loop on Meta-World: N envs in lock-step, one reward source, episodes into the replay
// once finished, an update every `update_every` agent steps after the seed frames, periodic evaluation, logs
// and resumable checkpoints in one output folder.
#pragma once

#include <cstdint>
#include <filesystem>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "agent.h"
#include "metaworld_env.h"
#include "reward_sources.h"

namespace rarm::drqv2 {

struct TrainConfig {
  std::filesystem::path assets;
  std::filesystem::path out;  ///< config.json, train.csv, eval.csv, checkpoint/
  std::string reward = "rarm";
  std::string model_path;      ///< empty: the shipped default model
  std::string reference_path;  ///< empty: the scripted demonstration on kDemonstrationSeed
  double track_pace = 2.0;     ///< rarm* and pixels: the README's recommended match tracking
  /// pixels: the pixel baseline's slack in units of its score spread, the one `rarm choose-slack --pixels` chose
  /// for the reward-quality benchmark (docs/reward-quality.md).
  double pixel_slack = 2.25;
  bool plus_success = false;   ///< add the sparse success reward to the source's (the paper's setting)
  int envs = 1;
  int64_t env_steps = 200000;  ///< the budget, in env steps (frames) over all envs
  int64_t seed_frames = 4000;  ///< env steps before the first update
  int update_every = 2;        ///< agent steps per update
  int batch_size = 256;
  int nstep = 3;
  double discount = 0.99;
  int64_t replay_capacity = 1000000;
  int64_t eval_every = 10000;  ///< env steps between evaluations
  int eval_episodes = 10;
  int64_t checkpoint_every = 20000;  ///< env steps between checkpoints (taken at episode ends)
  int trace_every = 50;              ///< every k-th training episode of env 0 goes step by step into traces.csv
  int threads = 1;                   ///< torch's and the reward model's threads
  uint64_t seed = 1;
  EnvConfig env;
  AgentConfig agent;
};

/// One line of train.csv.
struct EpisodeRecord {
  int64_t episode = 0;
  int64_t env_steps = 0;  ///< over all envs, at the episode's end
  double train_return = 0.0;
  bool success = false;        ///< the task's success held at some step (Meta-World's evaluation)
  bool final_success = false;  ///< ... at the last step
  double final_progress = 0.0;  ///< the oracle's progress at the last step
};

/// One line of traces.csv: a step of a traced training episode.
struct TraceRecord {
  int64_t episode = 0;
  int step = 0;  ///< agent step, 1-based
  float reward = 0.0f;  ///< the training reward the replay holds
  double progress = 0.0;  ///< the oracle's progress after the step
  bool success = false;
};

/// One line of eval.csv: `eval_episodes` episodes with the mean action on fixed seeds.
struct EvalRecord {
  int64_t env_steps = 0;
  double success_rate = 0.0;
  double final_success_rate = 0.0;
  double mean_final_progress = 0.0;
};

/// Milliseconds per agent step, averaged since the last report.
struct TimeBreakdown {
  double sim = 0.0, render = 0.0, reward = 0.0, update = 0.0, act = 0.0;
};

struct Progress {
  int64_t env_steps = 0;
  int64_t budget = 0;
  int64_t episodes = 0;
  double recent_success = 0.0;  ///< over the last 10 training episodes
  double last_eval_success = -1.0;
  TimeBreakdown ms_per_agent_step;
  double agent_steps_per_second = 0.0;
  UpdateMetrics last_update;
};

class Trainer {
 public:
  explicit Trainer(TrainConfig config);
  ~Trainer();

  /// Runs until the budget is spent, resuming from `out`/checkpoint if one is there. `report` is called every
  /// few seconds.
  void run(const std::function<void(const Progress&)>& report = {});

  /// summary.json: the final evaluation and the run's wall time, which marks the run as finished.
  void write_summary() const;

  const std::vector<EpisodeRecord>& episodes() const;
  const std::vector<EvalRecord>& evaluations() const;
  /// Every reward the source gave, per finished episode in order (for tests).
  const std::vector<std::vector<float>>& episode_rewards() const;
  /// The replay's stored rewards of finished episode `index` (oldest first, for tests).
  std::vector<float> replay_rewards(size_t index) const;
  /// ... and its actions, kActionDim per agent step.
  std::vector<float> replay_actions(size_t index) const;
  const std::vector<UpdateMetrics>& update_history() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rarm::drqv2
