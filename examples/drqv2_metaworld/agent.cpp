// SPDX-License-Identifier: Apache-2.0
#include "agent.h"

#include <algorithm>
#include <random>

#include "networks.h"

namespace rarm::drqv2 {

namespace {

// Polyak averaging of the target critic towards the critic.
void soft_update(torch::nn::Module& target, const torch::nn::Module& source, double tau) {
  torch::NoGradGuard no_grad;
  const auto target_params = target.parameters();
  const auto source_params = source.parameters();
  for (size_t i = 0; i < target_params.size(); ++i) target_params[i].mul_(1.0 - tau).add_(source_params[i], tau);
}

void copy_parameters(torch::nn::Module& target, const torch::nn::Module& source) { soft_update(target, source, 1.0); }

// One named part (a module or an optimiser) of a checkpoint file.
template <typename Part>
void write_part(torch::serialize::OutputArchive& file, const char* name, const Part& part) {
  torch::serialize::OutputArchive archive;
  part.save(archive);
  file.write(name, archive);
}

template <typename Part>
void read_part(torch::serialize::InputArchive& file, const char* name, Part& part) {
  torch::serialize::InputArchive archive;
  file.read(name, archive);
  part.load(archive);
}

}  // namespace

struct DrQV2Agent::Impl {
  explicit Impl(const AgentConfig& agent_config)
      : config(agent_config),
        encoder(config.pixels ? PixelEncoder(3 * config.frame_stack, config.image_size) : nullptr),
        repr_dim(config.pixels ? encoder->output_dim : config.state_dim),
        actor(repr_dim, config.feature_dim, config.hidden_dim, kActionDim),
        critic(repr_dim, config.feature_dim, config.hidden_dim, kActionDim),
        critic_target(repr_dim, config.feature_dim, config.hidden_dim, kActionDim),
        actor_optimiser(actor->parameters(), torch::optim::AdamOptions(config.learning_rate)),
        critic_optimiser(critic->parameters(), torch::optim::AdamOptions(config.learning_rate)),
        exploration_rng(config.seed ^ 0x9e3779b97f4a7c15ULL) {
    if (config.pixels) {
      orthogonal_init(*encoder);
      encoder_optimiser = std::make_unique<torch::optim::Adam>(encoder->parameters(),
                                                               torch::optim::AdamOptions(config.learning_rate));
    }
    orthogonal_init(*actor);
    orthogonal_init(*critic);
    copy_parameters(*critic_target, *critic);
  }

  torch::Tensor observations(const float* data, int count) const {
    return torch::from_blob(const_cast<float*>(data), {count, config.state_dim}, torch::kFloat32).clone();
  }
  torch::Tensor observations(const uint8_t* data, int count) const {
    return torch::from_blob(const_cast<uint8_t*>(data),
                            {count, 3 * config.frame_stack, config.image_size, config.image_size}, torch::kUInt8)
        .to(torch::kFloat32);
  }
  torch::Tensor encode(const torch::Tensor& obs) { return config.pixels ? encoder->forward(obs) : obs; }
  torch::Tensor augment(const torch::Tensor& obs) const {
    return config.pixels ? random_shift(obs, config.random_shift_pad) : obs;
  }

  std::vector<AgentAction> act(const torch::Tensor& obs, int count, int64_t step, bool eval) {
    std::vector<AgentAction> actions(static_cast<size_t>(count));
    if (!eval && step < config.exploration_steps) {
      std::uniform_real_distribution<float> uniform(-1.0f, 1.0f);
      for (AgentAction& action : actions)
        for (float& a : action) a = uniform(exploration_rng);
      return actions;
    }
    torch::NoGradGuard no_grad;
    torch::Tensor mean = actor->forward(encode(obs));
    torch::Tensor chosen = eval ? mean : sample_action(mean, config.stddev(step), /*clip=*/0.0);
    chosen = chosen.clamp(-1.0, 1.0).contiguous();
    const float* values = chosen.data_ptr<float>();
    for (int i = 0; i < count; ++i) std::copy_n(values + i * kActionDim, kActionDim, actions[i].begin());
    return actions;
  }

  template <typename Obs>
  UpdateMetrics update(const Batch<Obs>& batch, int64_t step) {
    const int n = batch.size;
    const torch::Tensor obs = augment(observations(batch.observations.data(), n));
    const torch::Tensor next_obs = augment(observations(batch.next_observations.data(), n));
    const torch::Tensor action =
        torch::from_blob(const_cast<float*>(batch.actions.data()), {n, kActionDim}, torch::kFloat32);
    const torch::Tensor reward = torch::from_blob(const_cast<float*>(batch.rewards.data()), {n, 1}, torch::kFloat32);
    const torch::Tensor discount =
        torch::from_blob(const_cast<float*>(batch.discounts.data()), {n, 1}, torch::kFloat32);
    const double stddev = config.stddev(step);

    // Critic (and encoder): the n-step TD target from the target critic at the actor's next action.
    const torch::Tensor features = encode(obs);
    torch::Tensor target_q;
    {
      torch::NoGradGuard no_grad;
      const torch::Tensor next_features = encode(next_obs);
      const torch::Tensor next_action = sample_action(actor->forward(next_features), stddev, config.stddev_clip);
      auto [target_q1, target_q2] = critic_target->forward(next_features, next_action);
      target_q = reward + discount * torch::min(target_q1, target_q2);
    }
    auto [q1, q2] = critic->forward(features, action);
    const torch::Tensor critic_loss = torch::mse_loss(q1, target_q) + torch::mse_loss(q2, target_q);
    if (encoder_optimiser) encoder_optimiser->zero_grad();
    critic_optimiser.zero_grad();
    critic_loss.backward();
    critic_optimiser.step();
    if (encoder_optimiser) encoder_optimiser->step();

    // Actor, on features the actor's loss cannot change (the encoder learns from the critic only).
    const torch::Tensor detached = features.detach();
    const torch::Tensor policy_action = sample_action(actor->forward(detached), stddev, config.stddev_clip);
    auto [policy_q1, policy_q2] = critic->forward(detached, policy_action);
    const torch::Tensor actor_loss = -torch::min(policy_q1, policy_q2).mean();
    actor_optimiser.zero_grad();
    actor_loss.backward();
    actor_optimiser.step();

    soft_update(*critic_target, *critic, config.critic_tau);

    UpdateMetrics metrics;
    metrics.critic_loss = critic_loss.item<double>();
    metrics.actor_loss = actor_loss.item<double>();
    metrics.critic_q = q1.mean().item<double>();
    metrics.target_q = target_q.mean().item<double>();
    metrics.batch_reward = reward.mean().item<double>();
    return metrics;
  }

  AgentConfig config;
  PixelEncoder encoder;
  int64_t repr_dim;
  Actor actor;
  Critic critic;
  Critic critic_target;
  torch::optim::Adam actor_optimiser;
  torch::optim::Adam critic_optimiser;
  std::unique_ptr<torch::optim::Adam> encoder_optimiser;
  std::mt19937_64 exploration_rng;
};

void set_torch_threads(int threads) { torch::set_num_threads(threads); }

DrQV2Agent::DrQV2Agent(const AgentConfig& config) : config_(config) {
  torch::manual_seed(config.seed);
  impl_ = std::make_unique<Impl>(config);
}

DrQV2Agent::~DrQV2Agent() = default;

std::vector<AgentAction> DrQV2Agent::act(const float* observations, int count, int64_t step, bool eval) {
  return impl_->act(impl_->observations(observations, count), count, step, eval);
}

std::vector<AgentAction> DrQV2Agent::act(const uint8_t* observations, int count, int64_t step, bool eval) {
  return impl_->act(impl_->observations(observations, count), count, step, eval);
}

UpdateMetrics DrQV2Agent::update(const Batch<float>& batch, int64_t step) { return impl_->update(batch, step); }
UpdateMetrics DrQV2Agent::update(const Batch<uint8_t>& batch, int64_t step) { return impl_->update(batch, step); }

void DrQV2Agent::save(const std::string& prefix) const {
  torch::serialize::OutputArchive networks;
  if (impl_->encoder) write_part(networks, "encoder", *impl_->encoder);
  write_part(networks, "actor", *impl_->actor);
  write_part(networks, "critic", *impl_->critic);
  write_part(networks, "critic_target", *impl_->critic_target);
  networks.save_to(prefix + ".networks.pt");

  torch::serialize::OutputArchive optimisers;
  if (impl_->encoder_optimiser) write_part(optimisers, "encoder", *impl_->encoder_optimiser);
  write_part(optimisers, "actor", impl_->actor_optimiser);
  write_part(optimisers, "critic", impl_->critic_optimiser);
  optimisers.save_to(prefix + ".optimisers.pt");
}

void DrQV2Agent::load(const std::string& prefix) {
  torch::serialize::InputArchive networks;
  networks.load_from(prefix + ".networks.pt");
  if (impl_->encoder) read_part(networks, "encoder", *impl_->encoder);
  read_part(networks, "actor", *impl_->actor);
  read_part(networks, "critic", *impl_->critic);
  read_part(networks, "critic_target", *impl_->critic_target);

  torch::serialize::InputArchive optimisers;
  optimisers.load_from(prefix + ".optimisers.pt");
  if (impl_->encoder_optimiser) read_part(optimisers, "encoder", *impl_->encoder_optimiser);
  read_part(optimisers, "actor", impl_->actor_optimiser);
  read_part(optimisers, "critic", impl_->critic_optimiser);
}

int64_t DrQV2Agent::parameter_count() const {
  int64_t count = 0;
  for (const torch::nn::Module* module :
       {static_cast<const torch::nn::Module*>(impl_->actor.get()), static_cast<const torch::nn::Module*>(impl_->critic.get())})
    for (const auto& p : module->parameters()) count += p.numel();
  if (impl_->encoder)
    for (const auto& p : impl_->encoder->parameters()) count += p.numel();
  return count;
}

}  // namespace rarm::drqv2
