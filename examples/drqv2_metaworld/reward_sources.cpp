// SPDX-License-Identifier: Apache-2.0
#include "reward_sources.h"

#include <type_traits>

#include "pixel_comparator.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace rarm::drqv2 {
namespace {

FrameView view_of(const sim::RgbFrame& frame) {
  return FrameView{frame.rgb.data(), frame.width, frame.height, 0, PixelFormat::kRGB};
}

std::vector<FrameView> views_of(const std::vector<const sim::RgbFrame*>& frames) {
  std::vector<FrameView> views;
  views.reserve(frames.size());
  for (const sim::RgbFrame* frame : frames) {
    if (!frame) throw std::logic_error("a frame-based reward was given no frame");
    views.push_back(view_of(*frame));
  }
  return views;
}

// Rewards the simulator computes for itself.
class SimulatorReward final : public RewardSource {
 public:
  enum class Kind { kSparse, kShaped, kOracle };
  explicit SimulatorReward(Kind kind) : kind_(kind) {}
  bool needs_frames() const override { return false; }
  void begin_episodes(const std::vector<const sim::RgbFrame*>&) override {}
  std::vector<float> step(const std::vector<const sim::RgbFrame*>&,
                          const std::vector<AgentStepResult>& results) override {
    std::vector<float> rewards;
    for (const AgentStepResult& result : results) {
      switch (kind_) {
        case Kind::kSparse: rewards.push_back(float(result.success_steps)); break;
        case Kind::kShaped: rewards.push_back(float(result.shaped_reward)); break;
        case Kind::kOracle: rewards.push_back(float(result.progress)); break;
      }
    }
    return rewards;
  }

 private:
  Kind kind_;
};

// One RewardSession per env, fed one frame per agent step: sessions on the model's reference are scored in one
// batched call, sessions on another comparator (a ScoreSource, which has no batched encoder) one by one.
class SessionReward final : public RewardSource {
 public:
  template <typename ScoredBy>  // a Reference or a ScoreSource
  SessionReward(const RewardContext& context, RewardMode mode, const std::shared_ptr<const ScoredBy>& scored_by)
      : pool_(context.pool), batched_(std::is_same_v<ScoredBy, Reference>) {
    SessionOptions options;
    options.mode = mode;
    options.gate.track_pace = context.track_pace;
    options.pool = context.pool;
    for (int i = 0; i < context.envs; ++i) sessions_.emplace_back(scored_by, options);
    for (RewardSession& session : sessions_) pointers_.push_back(&session);
  }
  bool needs_frames() const override { return true; }
  void begin_episodes(const std::vector<const sim::RgbFrame*>& frames) override {
    for (RewardSession& session : sessions_) session.reset();
    push(frames);  // a reset frame completes no clip
  }
  std::vector<float> step(const std::vector<const sim::RgbFrame*>& frames,
                          const std::vector<AgentStepResult>&) override {
    std::vector<float> rewards;
    for (const Step& step : push(frames)) rewards.push_back(step.reward);
    return rewards;
  }

 private:
  std::vector<Step> push(const std::vector<const sim::RgbFrame*>& frames) {
    const std::vector<FrameView> views = views_of(frames);
    if (batched_) return RewardSession::push_batch(pointers_, views, *pool_);
    std::vector<Step> steps;
    for (size_t i = 0; i < sessions_.size(); ++i) steps.push_back(sessions_[i].push(views[i]));
    return steps;
  }

  ThreadPool* pool_;
  bool batched_;
  std::vector<RewardSession> sessions_;
  std::vector<RewardSession*> pointers_;
};

// TemporalOT: each episode's frames transported onto the demonstration's once the episode ends; frame t's
// reward is minus its share of the transport cost. As ROT and TemporalOT do, the rewards are scaled so that
// the first episode's rewards sum to −10, and that scale is kept for the rest of the run.
class TemporalOtReward final : public RewardSource {
 public:
  explicit TemporalOtReward(const RewardContext& context)
      : reference_(context.reference), pool_(context.pool), options_(context.temporal_ot),
        episode_features_(size_t(context.envs)) {
    if (!reference_ || !pool_ || context.demo_frames.empty())
      throw std::invalid_argument("the temporalot reward needs the demonstration's frames and a pool");
    // Both sides go through the same encoder: the model the rarm rewards use.
    demo_features_ = mean_frame_features(reference_->model(), context.demo_frames, *pool_);
    demo_frames_ = int(context.demo_frames.size());
  }
  bool needs_frames() const override { return true; }
  void begin_episodes(const std::vector<const sim::RgbFrame*>& frames) override {
    for (auto& features : episode_features_) features.clear();
    append(frames);
  }
  std::vector<float> step(const std::vector<const sim::RgbFrame*>& frames,
                          const std::vector<AgentStepResult>& results) override {
    append(frames);
    return std::vector<float>(results.size(), 0.0f);  // paid when the episode ends
  }
  void finish_episode(int env, std::vector<float>& rewards) override {
    const std::vector<float>& features = episode_features_[size_t(env)];
    const int dim = reference_->model().config().encoder_dim;
    const int frames = int(features.size()) / dim;
    if (frames != int(rewards.size()) + 1)
      throw std::logic_error("TemporalOT: " + std::to_string(frames) + " frames for " +
                             std::to_string(rewards.size()) + " agent steps");
    const std::vector<float> per_frame =
        temporal_ot_rewards(features, frames, demo_features_, demo_frames_, dim, options_);
    double total = 0.0;
    for (int t = 0; t < int(rewards.size()); ++t) total += per_frame[size_t(t) + 1];
    if (scale_ == 0.0) scale_ = std::abs(total) > 0.0 ? 10.0 / std::abs(total) : 1.0;
    for (int t = 0; t < int(rewards.size()); ++t) rewards[size_t(t)] = float(scale_ * per_frame[size_t(t) + 1]);
  }
  std::string save_state() const override {
    std::ostringstream out;
    out.precision(17);
    out << scale_;
    return out.str();
  }
  void load_state(const std::string& state) override { scale_ = state.empty() ? 0.0 : std::stod(state); }

 private:
  void append(const std::vector<const sim::RgbFrame*>& frames) {
    const std::vector<FrameView> views = views_of(frames);
    const std::vector<float> features = mean_frame_features(reference_->model(), views, *pool_);
    const size_t dim = features.size() / views.size();
    for (size_t i = 0; i < views.size(); ++i)
      episode_features_[i].insert(episode_features_[i].end(), features.begin() + i * dim,
                                  features.begin() + (i + 1) * dim);
  }

  std::shared_ptr<const Reference> reference_;
  ThreadPool* pool_;
  TemporalOtOptions options_;
  std::vector<std::vector<float>> episode_features_;
  std::vector<float> demo_features_;
  int demo_frames_ = 0;
  double scale_ = 0.0;
};

}  // namespace

const std::vector<std::string>& reward_names() {
  static const std::vector<std::string> names = {"rarm",   "rarm-delta", "rarm-ungated", "rarm-similarity", "pixels",
                                                 "sparse", "shaped",     "oracle",       "temporalot"};
  return names;
}

std::string reward_list() {
  std::string list;
  for (const std::string& name : reward_names()) list += (list.empty() ? "" : ", ") + name;
  return list;
}

std::vector<float> mean_frame_features(const Model& model, const std::vector<FrameView>& frames, ThreadPool& pool) {
  const std::vector<std::vector<float>> pooled = model.encode_frames(frames, pool);
  std::vector<float> features;
  for (const std::vector<float>& tokens : pooled) {
    const int dim = model.config().encoder_dim;
    const size_t count = tokens.size() / size_t(dim);
    std::vector<float> mean(size_t(dim), 0.0f);
    for (size_t token = 0; token < count; ++token)
      for (int d = 0; d < dim; ++d) mean[size_t(d)] += tokens[token * size_t(dim) + size_t(d)] / float(count);
    features.insert(features.end(), mean.begin(), mean.end());
  }
  return features;
}

std::unique_ptr<RewardSource> make_reward_source(const RewardContext& context) {
  const std::string& name = context.name;
  if (name == "sparse") return std::make_unique<SimulatorReward>(SimulatorReward::Kind::kSparse);
  if (name == "shaped") return std::make_unique<SimulatorReward>(SimulatorReward::Kind::kShaped);
  if (name == "oracle") return std::make_unique<SimulatorReward>(SimulatorReward::Kind::kOracle);
  if (name == "rarm" || name == "rarm-delta" || name == "rarm-ungated" || name == "rarm-similarity") {
    if (!context.reference || !context.pool) throw std::invalid_argument("the " + name + " reward needs a reference");
    const std::string mode = name == "rarm" ? "binary" : name.substr(5);
    return std::make_unique<SessionReward>(context, parse_reward_mode(mode), context.reference);
  }
  if (name == "pixels") {
    if (!context.reference || context.demo_frames.empty()) {
      throw std::invalid_argument("the pixels reward needs the demonstration's frames");
    }
    std::vector<Image> demonstration;
    for (const FrameView& frame : context.demo_frames) demonstration.push_back(image_of(frame));
    ReferenceOptions options;
    options.slack = context.pixel_slack;
    options.slack_unit = SlackUnit::kSpread;
    const auto source = eval::pixel_score_source(demonstration, context.reference->model().config(), options);
    return std::make_unique<SessionReward>(context, RewardMode::kBinary, source);
  }
  if (name == "temporalot") return std::make_unique<TemporalOtReward>(context);
  throw std::invalid_argument("unknown reward '" + name + "'; one of " + reward_list());
}

}  // namespace rarm::drqv2
