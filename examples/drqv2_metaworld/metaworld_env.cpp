// SPDX-License-Identifier: Apache-2.0
#include "metaworld_env.h"

#include <chrono>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <opencv2/imgproc.hpp>

namespace rarm::drqv2 {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point start) {
  return std::chrono::duration<double, std::milli>(Clock::now() - start).count();
}

const EnvConfig& checked(const EnvConfig& config) {
  if (config.action_repeat < 1 || config.episode_env_steps < config.action_repeat ||
      config.episode_env_steps % config.action_repeat != 0)
    throw std::invalid_argument("the episode's " + std::to_string(config.episode_env_steps) +
                                " env steps must be a positive multiple of the action repeat " +
                                std::to_string(config.action_repeat));
  if (config.pixel_observations && (config.observation_size < 16 || config.frame_stack < 1))
    throw std::invalid_argument("pixel observations need a size >= 16 and a frame stack >= 1");
  return config;
}

}  // namespace

MetaWorldEnv::MetaWorldEnv(const std::filesystem::path& assets, const EnvConfig& config)
    : config_(checked(config)), env_(assets, config.task, config.episode_env_steps) {
  if (config_.render_frames || config_.pixel_observations) {
    sim::RenderOptions options = config_.render;
    if (!config_.render_frames) options.width = options.height = config_.observation_size;
    renderer_ = std::make_unique<sim::Renderer>(env_.model(), options);
  }
  if (config_.task == sim::TaskId::kDrawerOpen || config_.task == sim::TaskId::kButtonPressWall) shaped_.emplace(env_);
}

void MetaWorldEnv::reset(uint64_t seed) {
  const auto start = Clock::now();
  env_.reset(seed);
  if (shaped_) shaped_->reset(env_);
  sim_ms_ += ms_since(start);
  observe(/*first=*/true);
}

AgentStepResult MetaWorldEnv::step(const AgentAction& action) {
  const auto start = Clock::now();
  AgentStepResult result;
  result.shaped_reward = shaped_ ? 0.0 : std::numeric_limits<double>::quiet_NaN();
  const sim::Action env_action{action[0], action[1], action[2], action[3]};
  for (int i = 0; i < config_.action_repeat; ++i) {
    const sim::StepResult step = env_.step(env_action);
    if (shaped_) result.shaped_reward += (*shaped_)(env_);
    result.success_steps += step.success ? 1.0 : 0.0;
    result.success = step.success;
    result.progress = step.progress;
    result.last = step.truncated;
  }
  sim_ms_ += ms_since(start);
  observe(/*first=*/false);
  return result;
}

void MetaWorldEnv::observe(bool first) {
  const sim::StateVector state = first ? state_observation_.reset(env_) : state_observation_.observe(env_);
  state_.assign(state.begin(), state.end());
  if (!renderer_) return;

  const auto start = Clock::now();
  frame_ = renderer_->render(env_.data());
  if (config_.pixel_observations) {
    const int size = config_.observation_size;
    cv::Mat rendered(frame_.height, frame_.width, CV_8UC3, frame_.rgb.data());
    cv::Mat resized = rendered;
    if (frame_.width != size || frame_.height != size)
      cv::resize(rendered, resized, cv::Size(size, size), 0, 0, cv::INTER_AREA);
    // Channels first, as the conv encoder reads them.
    std::vector<uint8_t> planar(size_t(3) * size * size);
    for (int y = 0; y < size; ++y)
      for (int x = 0; x < size; ++x)
        for (int c = 0; c < 3; ++c) planar[(size_t(c) * size + y) * size + x] = resized.at<cv::Vec3b>(y, x)[c];
    if (first) stacked_.assign(size_t(config_.frame_stack), planar);  // the reset frame fills every slot
    else {
      stacked_.pop_front();
      stacked_.push_back(std::move(planar));
    }
    pixels_.clear();
    for (const auto& slot : stacked_) pixels_.insert(pixels_.end(), slot.begin(), slot.end());
  }
  render_ms_ += ms_since(start);
}

double MetaWorldEnv::take_sim_ms() { return std::exchange(sim_ms_, 0.0); }
double MetaWorldEnv::take_render_ms() { return std::exchange(render_ms_, 0.0); }

}  // namespace rarm::drqv2
