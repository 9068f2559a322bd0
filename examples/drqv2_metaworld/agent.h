// SPDX-License-Identifier: Apache-2.0
// The DrQ-v2 agent (Yarats et al. 2021): a deterministic actor with scheduled Gaussian exploration, twin
// critics with an EMA target, and, on pixels, a conv encoder trained by the critic alone on randomly shifted
// frames. The interface is free of torch, so that the loop, the tests and the tools need no torch headers.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "replay_buffer.h"
#include "schedule.h"

namespace rarm::drqv2 {

inline constexpr int kActionDim = 4;
using AgentAction = std::array<float, kActionDim>;

struct AgentConfig {
  bool pixels = false;    ///< a conv encoder over frame-stacked images; otherwise the state vector itself
  int state_dim = 0;      ///< length of the state vector (state mode)
  int image_size = 84;    ///< pixel mode: square frames
  int frame_stack = 3;    ///< pixel mode: frames per observation
  int feature_dim = 50;   ///< the trunk's output
  int hidden_dim = 1024;  ///< the actor's and critics' hidden layers
  double learning_rate = 1e-4;
  double critic_tau = 0.01;
  double stddev_clip = 0.3;
  int64_t exploration_steps = 2000;  ///< agent steps of uniform random actions
  LinearSchedule stddev{1.0, 0.1, 500000};
  int random_shift_pad = 4;  ///< pixel mode: the augmentation's padding
  uint64_t seed = 1;

  int observation_size() const { return pixels ? 3 * frame_stack * image_size * image_size : state_dim; }
};

/// Losses and values of one update, for the logs.
struct UpdateMetrics {
  double critic_loss = 0.0;
  double actor_loss = 0.0;
  double critic_q = 0.0;
  double target_q = 0.0;
  double batch_reward = 0.0;
};

/// torch's threads for the whole process (its intra-op pool).
void set_torch_threads(int threads);

class DrQV2Agent {
 public:
  explicit DrQV2Agent(const AgentConfig& config);
  ~DrQV2Agent();
  DrQV2Agent(const DrQV2Agent&) = delete;
  DrQV2Agent& operator=(const DrQV2Agent&) = delete;

  /// Actions for `count` observations (count × observation_size values). `eval`: the mean action; otherwise
  /// uniform random for the first `exploration_steps` agent steps, then the mean plus N(0, σ(step)) noise,
  /// clamped to [−1, 1].
  std::vector<AgentAction> act(const float* observations, int count, int64_t step, bool eval);
  std::vector<AgentAction> act(const uint8_t* observations, int count, int64_t step, bool eval);

  /// One update of the critic (and encoder), then the actor, then the target critic.
  UpdateMetrics update(const Batch<float>& batch, int64_t step);
  UpdateMetrics update(const Batch<uint8_t>& batch, int64_t step);

  /// Networks, target and optimiser states, to `prefix`.{networks,optimisers}.pt.
  void save(const std::string& prefix) const;
  void load(const std::string& prefix);

  const AgentConfig& config() const { return config_; }
  int64_t parameter_count() const;

 private:
  struct Impl;
  AgentConfig config_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace rarm::drqv2
