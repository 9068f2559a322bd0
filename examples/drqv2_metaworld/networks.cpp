// SPDX-License-Identifier: Apache-2.0
#include "networks.h"

#include <cmath>

namespace rarm::drqv2 {

namespace nn = torch::nn;

PixelEncoderImpl::PixelEncoderImpl(int channels, int image_size) {
  convs = register_module("convs", nn::Sequential(nn::Conv2d(nn::Conv2dOptions(channels, 32, 3).stride(2)), nn::ReLU(),
                                                  nn::Conv2d(nn::Conv2dOptions(32, 32, 3)), nn::ReLU(),
                                                  nn::Conv2d(nn::Conv2dOptions(32, 32, 3)), nn::ReLU(),
                                                  nn::Conv2d(nn::Conv2dOptions(32, 32, 3)), nn::ReLU()));
  const int64_t side = (image_size - 3) / 2 + 1 - 6;
  output_dim = 32 * side * side;
}

torch::Tensor PixelEncoderImpl::forward(const torch::Tensor& images) {
  return convs->forward(images.to(torch::kFloat32) / 255.0 - 0.5).flatten(1);
}

nn::Sequential make_trunk(int64_t input_dim, int64_t feature_dim) {
  return nn::Sequential(nn::Linear(input_dim, feature_dim), nn::LayerNorm(nn::LayerNormOptions({feature_dim})),
                        nn::Tanh());
}

nn::Sequential make_mlp(int64_t input_dim, int64_t hidden_dim, int64_t output_dim) {
  return nn::Sequential(nn::Linear(input_dim, hidden_dim), nn::ReLU(), nn::Linear(hidden_dim, hidden_dim), nn::ReLU(),
                        nn::Linear(hidden_dim, output_dim));
}

ActorImpl::ActorImpl(int64_t repr_dim, int64_t feature_dim, int64_t hidden_dim, int64_t action_dim)
    : trunk(register_module("trunk", make_trunk(repr_dim, feature_dim))),
      policy(register_module("policy", make_mlp(feature_dim, hidden_dim, action_dim))) {}

torch::Tensor ActorImpl::forward(const torch::Tensor& features) {
  return torch::tanh(policy->forward(trunk->forward(features)));
}

CriticImpl::CriticImpl(int64_t repr_dim, int64_t feature_dim, int64_t hidden_dim, int64_t action_dim)
    : trunk(register_module("trunk", make_trunk(repr_dim, feature_dim))),
      q1(register_module("q1", make_mlp(feature_dim + action_dim, hidden_dim, 1))),
      q2(register_module("q2", make_mlp(feature_dim + action_dim, hidden_dim, 1))) {}

std::pair<torch::Tensor, torch::Tensor> CriticImpl::forward(const torch::Tensor& features, const torch::Tensor& action) {
  const torch::Tensor input = torch::cat({trunk->forward(features), action}, 1);
  return {q1->forward(input), q2->forward(input)};
}

void orthogonal_init(nn::Module& module) {
  torch::NoGradGuard no_grad;
  for (auto& child : module.modules(/*include_self=*/true)) {
    if (auto* linear = child->as<nn::Linear>()) {
      nn::init::orthogonal_(linear->weight);
      nn::init::zeros_(linear->bias);
    } else if (auto* conv = child->as<nn::Conv2d>()) {
      nn::init::orthogonal_(conv->weight, std::sqrt(2.0));
      nn::init::zeros_(conv->bias);
    }
  }
}

torch::Tensor sample_action(const torch::Tensor& mean, double stddev, double clip) {
  torch::Tensor noise = torch::randn_like(mean) * stddev;
  if (clip > 0.0) noise = noise.clamp(-clip, clip);
  const torch::Tensor action = mean + noise;
  const double bound = 1.0 - 1e-6;
  return action - action.detach() + action.clamp(-bound, bound).detach();
}

torch::Tensor random_shift(const torch::Tensor& images, int pad) {
  const int64_t n = images.size(0), h = images.size(2), w = images.size(3);
  const torch::Tensor padded =
      torch::nn::functional::pad(images.to(torch::kFloat32),
                                 torch::nn::functional::PadFuncOptions({pad, pad, pad, pad}).mode(torch::kReplicate));
  const torch::Tensor offsets = torch::randint(0, 2 * pad + 1, {n, 2}, torch::kInt64);
  const auto offset = offsets.accessor<int64_t, 2>();
  torch::Tensor shifted = torch::empty({n, images.size(1), h, w}, torch::kFloat32);
  for (int64_t i = 0; i < n; ++i)
    shifted[i].copy_(padded[i].narrow(1, offset[i][0], h).narrow(2, offset[i][1], w));
  return shifted;
}

}  // namespace rarm::drqv2
