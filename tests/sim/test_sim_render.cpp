// SPDX-License-Identifier: Apache-2.0
// The OSMesa renderer: frames are upright for the upside-down corner cameras and for topview, any size
// works, the same seed gives the same pixels, the render flags change them, and bad settings throw.
#include <cstdlib>
#include <string>

#include <gtest/gtest.h>

#include "rarm/sim/episode.h"
#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/renderer.h"
#include "sim_test_support.h"

namespace rarm::sim {
namespace {

RenderOptions options(const std::string& camera, int width, int height) {
  RenderOptions o;
  o.camera = camera;
  o.width = width;
  o.height = height;
  return o;
}

// Mean distance from the scene's flat grey skybox colour (0.5, 0.495, 0.48) over a band of rows.
double distance_from_sky(const RgbFrame& frame, int row_begin, int row_end) {
  const double sky[3] = {127.5, 126.2, 122.4};
  double sum = 0.0;
  for (int r = row_begin; r < row_end; ++r)
    for (int c = 0; c < frame.width; ++c)
      for (int k = 0; k < 3; ++k) sum += std::abs(frame.rgb[(r * frame.width + c) * 3 + k] - sky[k]);
  return sum / (3.0 * frame.width * (row_end - row_begin));
}

// Mean row of the Sawyer's red pixels.
double red_centroid_row(const RgbFrame& frame) {
  double rows = 0.0;
  long count = 0;
  for (int r = 0; r < frame.height; ++r)
    for (int c = 0; c < frame.width; ++c) {
      const std::uint8_t* p = &frame.rgb[(r * frame.width + c) * 3];
      if (p[0] > 90 && p[1] < 50 && p[2] < 50) {
        rows += r;
        ++count;
      }
    }
  return count ? rows / count : -1.0;
}

TEST(Renderer, Corner2FramesHaveTheSkyOnTop) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen);
  env.reset(0);
  Renderer renderer(env.model(), options("corner2", 96, 72));
  EXPECT_TRUE(renderer.turned());
  const RgbFrame frame = renderer.render(env.data());
  ASSERT_EQ(frame.width, 96);
  ASSERT_EQ(frame.height, 72);
  ASSERT_EQ(frame.rgb.size(), 96u * 72u * 3u);
  // corner2 looks down at the table from above: background at the top, table and pedestal at the bottom.
  EXPECT_LT(distance_from_sky(frame, 0, 7), 6.0);
  EXPECT_GT(distance_from_sky(frame, 65, 72), 30.0);
}

TEST(Renderer, TopviewShowsTheRobotAtTheBottom) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen);
  env.reset(0);
  Renderer renderer(env.model(), options("topview", 64, 64));
  EXPECT_FALSE(renderer.turned());
  // topview looks straight down with +y (away from the robot) up: the arm's base is near the bottom edge.
  EXPECT_GT(red_centroid_row(renderer.render(env.data())), 64 * 0.55);
}

TEST(Renderer, SameSeedSameFramesOtherSeedOtherFrames) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  auto frames_of = [&](std::uint64_t seed) {
    MujocoEnv env(assets, TaskId::kCoffeePull, 20);
    Renderer renderer(env.model(), options("corner2", 48, 48));
    std::vector<std::vector<std::uint8_t>> frames;
    auto policy = make_policy(TaskId::kCoffeePull, "success", seed);
    run_episode(env, *policy, seed, [&](const MujocoEnv& e, int) { frames.push_back(renderer.render(e.data()).rgb); });
    return frames;
  };
  const auto a = frames_of(3);
  const auto b = frames_of(3);
  ASSERT_EQ(a.size(), 21u);
  EXPECT_EQ(a, b);
  EXPECT_NE(a.front(), frames_of(4).front());
}

TEST(Renderer, ShadowsAndReflectionsChangeThePixels) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kSoccer);
  env.reset(0);
  Renderer plain(env.model(), options("corner2", 64, 64));
  RenderOptions fancy_options = options("corner2", 64, 64);
  fancy_options.shadows = true;
  fancy_options.reflections = true;
  fancy_options.msaa_samples = 4;
  Renderer fancy(env.model(), fancy_options);
  EXPECT_NE(plain.render(env.data()).rgb, fancy.render(env.data()).rgb);
}

TEST(Renderer, BadSettingsThrow) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kSoccer);
  EXPECT_THROW(Renderer(env.model(), options("no_such_camera", 64, 64)), MujocoError);
  EXPECT_THROW(Renderer(env.model(), options("corner2", 0, 64)), MujocoError);
  EXPECT_THROW(Renderer(env.model(), options("corner2", 64, 5000)), MujocoError);
}

}  // namespace
}  // namespace rarm::sim
