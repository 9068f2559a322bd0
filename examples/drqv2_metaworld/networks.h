// SPDX-License-Identifier: Apache-2.0
// DrQ-v2's networks (its drqv2.py): the conv encoder, the actor and the twin critics, orthogonally initialised.
#pragma once

#include <torch/torch.h>

namespace rarm::drqv2 {

/// Four 3×3 convolutions with 32 channels (stride 2, then 1), ReLU after each, no padding; uint8 images go
/// in as x/255 − 0.5. 84×84 frames give 32×35×35 = 39200 features.
struct PixelEncoderImpl : torch::nn::Module {
  PixelEncoderImpl(int channels, int image_size);
  torch::Tensor forward(const torch::Tensor& images);
  int64_t output_dim = 0;
  torch::nn::Sequential convs;
};
TORCH_MODULE(PixelEncoder);

/// Linear → LayerNorm → tanh: the compact trunk both the actor and each critic start with.
torch::nn::Sequential make_trunk(int64_t input_dim, int64_t feature_dim);
/// Linear → ReLU → Linear → ReLU → Linear.
torch::nn::Sequential make_mlp(int64_t input_dim, int64_t hidden_dim, int64_t output_dim);

struct ActorImpl : torch::nn::Module {
  ActorImpl(int64_t repr_dim, int64_t feature_dim, int64_t hidden_dim, int64_t action_dim);
  /// The mean action tanh(policy(trunk(h))).
  torch::Tensor forward(const torch::Tensor& features);
  torch::nn::Sequential trunk, policy;
};
TORCH_MODULE(Actor);

struct CriticImpl : torch::nn::Module {
  CriticImpl(int64_t repr_dim, int64_t feature_dim, int64_t hidden_dim, int64_t action_dim);
  /// (Q1, Q2) of shape (B, 1) each.
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& features, const torch::Tensor& action);
  torch::nn::Sequential trunk, q1, q2;
};
TORCH_MODULE(Critic);

/// Orthogonal weights and zero biases; conv layers with ReLU's gain (DrQ-v2's utils.weight_init).
void orthogonal_init(torch::nn::Module& module);

/// The action of a truncated normal N(mean, σ) as DrQ-v2 samples it: the noise clipped to ±clip when clip > 0,
/// then the action clamped to ±(1 − 1e-6) with a straight-through gradient.
torch::Tensor sample_action(const torch::Tensor& mean, double stddev, double clip);

/// DrQ-v2's RandomShiftsAug: each image padded by `pad` pixels (edge replication) and cropped back at an integer
/// offset in [0, 2·pad]² drawn per image.
torch::Tensor random_shift(const torch::Tensor& images, int pad);

}  // namespace rarm::drqv2
