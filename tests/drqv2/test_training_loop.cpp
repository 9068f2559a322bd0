// SPDX-License-Identifier: Apache-2.0
// The loop end to end on a short budget: the replay holds exactly the rewards the reward source returned (for
// RARM, those of a RewardSession fed the same frames), losses stay finite, a fixed seed gives the same run,
// and a resumed run continues from its checkpoint.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <functional>

#include <rarm/rarm.h>

#include "demonstration.h"
#include "pixel_comparator.h"
#include "sim_test_support.h"
#include "trainer.h"

namespace rarm::drqv2 {
namespace {

std::filesystem::path scratch(const std::string& name) {
  const auto dir = std::filesystem::temp_directory_path() / ("drqv2_test_" + name);
  std::filesystem::remove_all(dir);
  return dir;
}

TrainConfig small_config(const std::filesystem::path& assets, const std::string& reward, const std::string& name) {
  TrainConfig config;
  config.assets = assets;
  config.out = scratch(name);
  config.reward = reward;
  config.env.task = sim::TaskId::kDrawerOpen;
  config.env.episode_env_steps = 100;
  config.env_steps = 2000;
  config.seed_frames = 400;
  config.agent.exploration_steps = 200;
  config.agent.hidden_dim = 32;
  config.batch_size = 32;
  config.eval_every = 1000;
  config.eval_episodes = 2;
  config.checkpoint_every = 1000;
  config.agent.stddev = LinearSchedule{1.0, 0.1, 1000};
  return config;
}

// Two envs in lock-step, each reward source's sessions fed one frame per agent step (the model's in one push_batch
// call): each env's replayed episode holds exactly what a session of its own gives the same frames. Returns
// the reward paid over both episodes.
double expect_replay_holds_session_rewards(const std::filesystem::path& assets, TrainConfig config,
                                           const std::function<RewardSession(const std::vector<Image>&)>& session_on) {
  config.envs = 2;
  config.env_steps = 200;        // one episode of 50 agent steps in each env
  config.seed_frames = 1000000;  // no updates: the actions are the seeded uniform ones
  Trainer trainer(config);
  trainer.run();
  EXPECT_EQ(trainer.episode_rewards().size(), 2u);

  std::vector<Image> demo;
  for (const auto& frame : render_demonstration(assets, config.env.task, config.env.episode_env_steps,
                                                config.env.action_repeat, config.env.render, kDemonstrationSeed)) {
    demo.push_back(Image{frame.width, frame.height, frame.rgb});
  }
  EnvConfig env_config = config.env;
  env_config.render_frames = true;
  double paid = 0.0;
  for (size_t env_index = 0; env_index < 2; ++env_index) {
    // Replay the episode's stored actions in a fresh env on the loop's seed for it, scoring its frames alone.
    RewardSession session = session_on(demo);
    MetaWorldEnv env(assets, env_config);
    env.reset(100000000ULL + config.seed * 1000000ULL + env_index);
    int scored = 0;
    auto push = [&](const sim::RgbFrame& f) {
      const Step step = session.push({f.rgb.data(), f.width, f.height, 0, PixelFormat::kRGB});
      scored += step.scored;
      return step.reward;
    };
    push(env.frame());
    const std::vector<float> actions = trainer.replay_actions(env_index);
    std::vector<float> expected;
    for (size_t t = 0; t * kActionDim < actions.size(); ++t) {
      env.step({actions[t * 4], actions[t * 4 + 1], actions[t * 4 + 2], actions[t * 4 + 3]});
      expected.push_back(push(env.frame()));
    }
    EXPECT_EQ(expected.size(), 50u);
    EXPECT_GT(scored, 0);
    EXPECT_EQ(trainer.replay_rewards(env_index), expected) << "env " << env_index;
    EXPECT_EQ(trainer.episode_rewards()[env_index], expected) << "env " << env_index;
    for (float r : expected) paid += r;
  }
  return paid;
}

SessionOptions tracked() {
  SessionOptions options;
  options.gate.track_pace = TrainConfig{}.track_pace;
  return options;
}

TEST(TrainingLoop, ReplayHoldsTheSessionsRewards) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  const TrainConfig config = small_config(assets, "rarm", "rarm_rewards");
  const double paid = expect_replay_holds_session_rewards(assets, config, [](const std::vector<Image>& demo) {
    return RewardSession(Reference::from_frames(Model::load(Model::default_path()), views_of(demo)), tracked());
  });
  EXPECT_GT(paid, 0.0);  // not two empty reward streams
}

// The pixel baseline drives the same sessions through a ScoreSource, at the run's slack: one wide enough that the
// gate passes random actions' frames, so that the rewards compared are not all 0.
TEST(TrainingLoop, ReplayHoldsThePixelBaselinesRewards) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  TrainConfig config = small_config(assets, "pixels", "pixels_rewards");
  config.pixel_slack = 100.0;
  const double paid = expect_replay_holds_session_rewards(assets, config, [&](const std::vector<Image>& demo) {
    ReferenceOptions options;
    options.slack = config.pixel_slack;
    options.slack_unit = SlackUnit::kSpread;
    const auto model = Model::load(Model::default_path());
    return RewardSession(eval::pixel_score_source(demo, model->config(), options), tracked());
  });
  EXPECT_GT(paid, 0.0);
}

// A run stopped at its checkpoint and started again with a larger budget continues where it was.
TEST(TrainingLoop, ResumesFromItsCheckpoint) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  TrainConfig config = small_config(assets, "sparse", "resume");
  config.env_steps = 1000;
  {
    Trainer first(config);
    first.run();
    ASSERT_EQ(first.episodes().size(), 10u);
  }
  config.env_steps = 2000;
  Trainer resumed(config);
  resumed.run();
  ASSERT_EQ(resumed.episodes().size(), 20u);
  for (size_t i = 0; i < resumed.episodes().size(); ++i) {
    EXPECT_EQ(resumed.episodes()[i].episode, int64_t(i));
    EXPECT_EQ(resumed.episodes()[i].env_steps, int64_t(100 * (i + 1)));
  }
  ASSERT_EQ(resumed.evaluations().size(), 3u);  // at 0, 1000 and 2000 env steps, none repeated
  EXPECT_EQ(resumed.evaluations()[1].env_steps, 1000);
  EXPECT_EQ(resumed.evaluations()[2].env_steps, 2000);
  // The replay came back whole: the resumed run's updates sampled the first run's episodes too.
  EXPECT_EQ(resumed.replay_rewards(0).size(), 50u);
}

TEST(TrainingLoop, ShortStateRunIsFiniteAndDeterministic) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  std::vector<std::vector<UpdateMetrics>> histories;
  std::vector<std::vector<EpisodeRecord>> episodes;
  for (int repeat = 0; repeat < 2; ++repeat) {
    Trainer trainer(small_config(assets, "shaped", "deterministic_" + std::to_string(repeat)));
    trainer.run();
    histories.push_back(trainer.update_history());
    episodes.push_back(trainer.episodes());
  }
  ASSERT_EQ(histories[0].size(), size_t((2000 - 400) / 2 / 2));  // one update per 2 agent steps after the seed
  for (const UpdateMetrics& m : histories[0]) {
    ASSERT_TRUE(std::isfinite(m.critic_loss));
    ASSERT_TRUE(std::isfinite(m.actor_loss));
  }
  ASSERT_EQ(histories[1].size(), histories[0].size());
  for (size_t i = 0; i < histories[0].size(); ++i) {
    EXPECT_EQ(histories[0][i].critic_loss, histories[1][i].critic_loss) << "update " << i;
    EXPECT_EQ(histories[0][i].actor_loss, histories[1][i].actor_loss) << "update " << i;
  }
  ASSERT_EQ(episodes[0].size(), 20u);
  for (size_t i = 0; i < episodes[0].size(); ++i) EXPECT_EQ(episodes[0][i].train_return, episodes[1][i].train_return);
}

}  // namespace
}  // namespace rarm::drqv2
