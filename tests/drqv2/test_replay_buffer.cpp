// SPDX-License-Identifier: Apache-2.0
// The replay's n-step transitions on a hand-made episode, its eviction and its save/load round trip.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "replay_buffer.h"

namespace rarm::drqv2 {
namespace {

// An episode of `length` steps with observation o_t = [t, 10 t], action a_t = [t, −t], reward r_t = 2^t.
Episode<float> counting_episode(int length, float discount_at_end = 1.0f) {
  Episode<float> episode;
  for (int t = 0; t <= length; ++t) episode.observations.insert(episode.observations.end(), {float(t), 10.0f * t});
  for (int t = 0; t < length; ++t) {
    episode.actions.insert(episode.actions.end(), {float(t), -float(t)});
    episode.rewards.push_back(std::pow(2.0f, float(t)));
    episode.discounts.push_back(t == length - 1 ? discount_at_end : 1.0f);
  }
  return episode;
}

TEST(ReplayBuffer, NStepTransitionMatchesHandComputedReturn) {
  ReplayBuffer<float> replay(2, 2, 1000, 3, 0.9);
  replay.add(counting_episode(6));
  Batch<float> batch;
  replay.transition(0, 2, batch);
  // obs o_2, action a_2, next obs o_5; reward 4 + 0.9·8 + 0.81·16; discount 0.9³.
  EXPECT_EQ(batch.observations, (std::vector<float>{2.0f, 20.0f}));
  EXPECT_EQ(batch.actions, (std::vector<float>{2.0f, -2.0f}));
  EXPECT_EQ(batch.next_observations, (std::vector<float>{5.0f, 50.0f}));
  EXPECT_NEAR(batch.rewards[0], 4.0 + 0.9 * 8.0 + 0.81 * 16.0, 1e-4);
  EXPECT_NEAR(batch.discounts[0], 0.729, 1e-6);
}

TEST(ReplayBuffer, EnvDiscountCutsTheBootstrapAndLaterRewards) {
  ReplayBuffer<float> replay(2, 2, 1000, 3, 0.9);
  replay.add(counting_episode(4, /*discount_at_end=*/0.0f));
  Batch<float> batch;
  replay.transition(0, 1, batch);  // rewards r_1, r_2, r_3; d_3 = 0
  EXPECT_NEAR(batch.rewards[0], 2.0 + 0.9 * 4.0 + 0.81 * 8.0, 1e-4);
  EXPECT_EQ(batch.discounts[0], 0.0f);
}

TEST(ReplayBuffer, SamplesOnlyValidStarts) {
  ReplayBuffer<float> replay(2, 2, 1000, 3, 0.99);
  replay.add(counting_episode(5));
  std::mt19937_64 rng(3);
  Batch<float> batch;
  std::vector<int> seen(6, 0);
  for (int i = 0; i < 50; ++i) {
    replay.sample(16, rng, batch);
    for (int b = 0; b < batch.size; ++b) {
      const int start = int(batch.observations[size_t(2 * b)]);
      ASSERT_GE(start, 0);
      ASSERT_LE(start, 2);  // 5 steps, 3-step returns: starts 0, 1, 2
      EXPECT_EQ(batch.next_observations[size_t(2 * b)], float(start + 3));
      ++seen[size_t(start)];
    }
  }
  EXPECT_GT(seen[0], 0);
  EXPECT_GT(seen[2], 0);
}

TEST(ReplayBuffer, EvictsOldestEpisodesBeyondCapacity) {
  ReplayBuffer<float> replay(2, 2, 10, 1, 0.99);
  for (int i = 0; i < 4; ++i) replay.add(counting_episode(4));
  EXPECT_EQ(replay.episode_count(), 2u);
  EXPECT_EQ(replay.transitions(), 8);
}

TEST(ReplayBuffer, RefusesShortOrMisshapenEpisodes) {
  ReplayBuffer<float> replay(2, 2, 100, 3, 0.99);
  EXPECT_THROW(replay.add(counting_episode(2)), std::invalid_argument);
  Episode<float> bad = counting_episode(5);
  bad.actions.pop_back();
  EXPECT_THROW(replay.add(bad), std::invalid_argument);
  Batch<float> batch;
  std::mt19937_64 rng(1);
  EXPECT_THROW(replay.sample(4, rng, batch), std::logic_error);
}

TEST(ReplayBuffer, SaveLoadRoundTrip) {
  ReplayBuffer<float> replay(2, 2, 100, 3, 0.99);
  replay.add(counting_episode(5));
  replay.add(counting_episode(7));
  std::stringstream stream;
  replay.save(stream);
  ReplayBuffer<float> loaded(2, 2, 100, 3, 0.99);
  loaded.load(stream);
  ASSERT_EQ(loaded.episode_count(), 2u);
  EXPECT_EQ(loaded.transitions(), 12);
  EXPECT_EQ(loaded.episode(1).rewards, replay.episode(1).rewards);
  EXPECT_EQ(loaded.episode(1).observations, replay.episode(1).observations);
  std::stringstream truncated(stream.str().substr(0, 40));
  EXPECT_THROW(loaded.load(truncated), std::runtime_error);
}

}  // namespace
}  // namespace rarm::drqv2
