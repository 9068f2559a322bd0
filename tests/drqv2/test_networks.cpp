// SPDX-License-Identifier: Apache-2.0
// DrQ-v2's pieces that are easy to get wrong: the random shift's range, the clipped exploration noise and the
// straight-through clamp, the networks' shapes and their orthogonal initialisation.
#include <gtest/gtest.h>

#include <set>

#include "networks.h"

namespace rarm::drqv2 {
namespace {

TEST(RandomShift, EveryImageIsThePaddedImageCroppedWithinTwicePad) {
  torch::manual_seed(0);
  const int pad = 4, size = 12;
  // Distinct values per pixel so that a crop can be located exactly.
  const torch::Tensor images = torch::arange(2 * 3 * size * size, torch::kFloat32).reshape({2, 3, size, size});
  const torch::Tensor batch = images.repeat({40, 1, 1, 1});
  const torch::Tensor shifted = random_shift(batch, pad);
  const torch::Tensor padded = torch::nn::functional::pad(
      batch, torch::nn::functional::PadFuncOptions({pad, pad, pad, pad}).mode(torch::kReplicate));
  std::set<std::pair<int, int>> offsets;
  for (int64_t i = 0; i < batch.size(0); ++i) {
    bool found = false;
    for (int dy = 0; dy <= 2 * pad && !found; ++dy)
      for (int dx = 0; dx <= 2 * pad && !found; ++dx)
        if (torch::equal(shifted[i], padded[i].narrow(1, dy, size).narrow(2, dx, size))) {
          found = true;
          offsets.insert({dy, dx});
        }
    ASSERT_TRUE(found) << "image " << i << " is no crop of its padded image within [0, " << 2 * pad << "]";
  }
  EXPECT_GT(offsets.size(), 20u);  // 80 draws over 81 offsets land on many of them
}

TEST(SampleAction, NoiseIsClippedAndTheActionClampedWithAStraightThroughGradient) {
  torch::manual_seed(1);
  const torch::Tensor mean = torch::full({4096, 4}, 0.9, torch::requires_grad());
  const torch::Tensor action = sample_action(mean, /*stddev=*/5.0, /*clip=*/0.3);
  EXPECT_LE(action.max().item<double>(), 1.0 - 1e-6 + 1e-9);
  EXPECT_GE(action.min().item<double>(), 0.6 - 1e-6);
  action.sum().backward();
  EXPECT_TRUE(torch::allclose(mean.grad(), torch::ones_like(mean)));  // the clamp passes gradients through
  const torch::Tensor unclipped = sample_action(torch::zeros({4096, 4}), 1.0, 0.0);
  EXPECT_GT(unclipped.abs().max().item<double>(), 0.9);
}

TEST(Networks, ShapesOfThePaper) {
  PixelEncoder encoder(9, 84);
  EXPECT_EQ(encoder->output_dim, 39200);
  const torch::Tensor images = torch::randint(0, 256, {2, 9, 84, 84}).to(torch::kUInt8);
  EXPECT_EQ(encoder->forward(images).sizes(), (std::vector<int64_t>{2, 39200}));
  Actor actor(17, 50, 64, 4);
  Critic critic(17, 50, 64, 4);
  const torch::Tensor state = torch::randn({5, 17});
  const torch::Tensor action = actor->forward(state);
  EXPECT_EQ(action.sizes(), (std::vector<int64_t>{5, 4}));
  EXPECT_LE(action.abs().max().item<double>(), 1.0);
  auto [q1, q2] = critic->forward(state, action);
  EXPECT_EQ(q1.sizes(), (std::vector<int64_t>{5, 1}));
  EXPECT_FALSE(torch::equal(q1, q2));  // two heads, initialised apart
}

TEST(Networks, OrthogonalInitialisation) {
  Actor actor(17, 50, 64, 4);
  orthogonal_init(*actor);
  const auto first = actor->policy->ptr<torch::nn::LinearImpl>(0);
  const torch::Tensor w = first->weight;  // 64 × 50: orthonormal columns
  EXPECT_TRUE(torch::allclose(w.t().mm(w), torch::eye(50), 1e-4, 1e-5));
  EXPECT_EQ(first->bias.abs().sum().item<double>(), 0.0);
}

}  // namespace
}  // namespace rarm::drqv2
