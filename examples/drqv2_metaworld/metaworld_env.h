// SPDX-License-Identifier: Apache-2.0
// One Meta-World task as a DrQ-v2 environment: action repeat, the agent's observation (the state vector or
// frame-stacked pixels) and what every reward source may read after an agent step (frames, success,
// progress, Meta-World's dense reward).
#pragma once

#include <cstdint>
#include <deque>
#include <filesystem>
#include <memory>
#include <optional>
#include <vector>

#include <rarm/sim/mujoco_env.h>
#include <rarm/sim/renderer.h>
#include <rarm/sim/shaped_reward.h>
#include <rarm/sim/state_observation.h>

#include "agent.h"

namespace rarm::drqv2 {

struct EnvConfig {
  sim::TaskId task = sim::TaskId::kDrawerOpen;
  int episode_env_steps = 250;  ///< env steps per episode (the benchmark's length)
  int action_repeat = 2;
  bool pixel_observations = false;
  int observation_size = 84;  ///< pixel mode: the agent's frames, resized from the rendered ones
  int frame_stack = 3;
  bool render_frames = false;  ///< render a reward frame after every agent step
  sim::RenderOptions render;   ///< the reward frames' camera, size and flags
};

/// What one agent step (action_repeat env steps) produced.
struct AgentStepResult {
  double shaped_reward = 0.0;  ///< Meta-World's dense reward summed over the repeated env steps (NaN: not ported)
  double success_steps = 0.0;  ///< env steps of the repeat on which the task's success held
  bool success = false;        ///< success after the last env step
  double progress = 0.0;       ///< ground-truth progress after the last env step
  bool last = false;           ///< the episode's time limit was reached
};

class MetaWorldEnv {
 public:
  MetaWorldEnv(const std::filesystem::path& assets, const EnvConfig& config);

  /// Starts an episode from `seed`; the reward frame (if rendered) and the observation are of the reset state.
  void reset(uint64_t seed);
  AgentStepResult step(const AgentAction& action);

  /// The agent's observation: kStateDim floats, or frame_stack × 3 × S × S bytes (channels first, oldest
  /// frame first).
  const std::vector<float>& state() const { return state_; }
  const std::vector<uint8_t>& pixels() const { return pixels_; }
  /// The last rendered reward frame (RGB, rows top-down).
  const sim::RgbFrame& frame() const { return frame_; }
  int agent_steps_per_episode() const { return config_.episode_env_steps / config_.action_repeat; }
  const EnvConfig& config() const { return config_; }
  const sim::MujocoEnv& simulator() const { return env_; }
  bool has_shaped_reward() const { return shaped_.has_value(); }

  /// Milliseconds spent simulating and rendering since the last call.
  double take_sim_ms();
  double take_render_ms();

 private:
  void observe(bool first);

  EnvConfig config_;
  sim::MujocoEnv env_;
  std::unique_ptr<sim::Renderer> renderer_;
  sim::StateObservation state_observation_;
  std::optional<sim::ShapedReward> shaped_;  // for the tasks whose dense reward is ported
  std::vector<float> state_;
  std::deque<std::vector<uint8_t>> stacked_;  // the last frame_stack agent frames, channels first
  std::vector<uint8_t> pixels_;
  sim::RgbFrame frame_;
  double sim_ms_ = 0.0;
  double render_ms_ = 0.0;
};

}  // namespace rarm::drqv2
