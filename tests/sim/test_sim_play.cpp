// SPDX-License-Identifier: Apache-2.0
// The play-data generator: deterministic clips, on scenes the benchmark does not use, in which the
// scene really changes over time.
#include <cmath>
#include <string>

#include <gtest/gtest.h>

#include "rarm/sim/play.h"
#include "rarm/sim/task.h"
#include "sim_test_support.h"

namespace rarm::sim {
namespace {

double mean_abs_difference(const RgbFrame& a, const RgbFrame& b) {
  double sum = 0;
  for (size_t i = 0; i < a.rgb.size(); ++i) sum += std::abs(static_cast<int>(a.rgb[i]) - static_cast<int>(b.rgb[i]));
  return sum / static_cast<double>(a.rgb.size());
}

PlayOptions small_clips() {
  PlayOptions options;
  options.frames = 24;
  options.width = 48;
  options.height = 48;
  return options;
}

TEST(Play, NoBenchmarkSceneIsUsed) {
  for (std::string_view scene : play_scenes()) {
    for (TaskId task : kAllTasks) EXPECT_NE(scene, scene_xml(task)) << scene;
  }
}

TEST(Play, EveryPlaySceneIsASawyerScene) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  for (std::string_view scene : play_scenes()) {
    const ModelPtr model = load_model(assets / scene);
    EXPECT_EQ(model->nmocap, 1) << scene;
    EXPECT_EQ(model->nu, 2) << scene;
  }
}

TEST(Play, SameSeedSameClipOtherSeedOtherClip) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  const PlayClip a = render_play_clip(assets, 11, small_clips());
  const PlayClip b = render_play_clip(assets, 11, small_clips());
  const PlayClip c = render_play_clip(assets, 12, small_clips());
  ASSERT_EQ(a.frames.size(), 24u);
  EXPECT_EQ(a.scene, b.scene);
  EXPECT_EQ(a.camera, b.camera);
  for (size_t f = 0; f < a.frames.size(); ++f) EXPECT_EQ(a.frames[f].rgb, b.frames[f].rgb) << f;
  EXPECT_NE(a.frames.back().rgb, c.frames.back().rgb);
}

TEST(Play, TheSceneMovesDuringAClip) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  for (std::uint64_t seed = 0; seed < 5; ++seed) {
    const PlayClip clip = render_play_clip(assets, seed, small_clips());
    // The arm travels at ≥ 0.35 cm per env step: after 23 steps the image has changed visibly.
    EXPECT_GT(mean_abs_difference(clip.frames.front(), clip.frames.back()), 1.0) << clip.scene << " " << clip.camera;
  }
}

TEST(Play, RejectsAnEmptyClip) {
  PlayOptions options = small_clips();
  options.frames = 0;
  EXPECT_THROW(render_play_clip("/nonexistent", 0, options), MujocoError);
}

}  // namespace
}  // namespace rarm::sim
