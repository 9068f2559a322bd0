// SPDX-License-Identifier: Apache-2.0
// The play-data generator: deterministic clips, on scenes the benchmark does not use, in which the
// scene really changes over time, and still twins whose objects do not move.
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

TEST(Play, AStillTwinLeavesTheClipAsItIs) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  PlayOptions twinned = small_clips();
  twinned.still_twin = true;
  const PlayClip plain = render_play_clip(assets, 3, small_clips());
  const PlayClip clip = render_play_clip(assets, 3, twinned);
  ASSERT_EQ(clip.frames.size(), plain.frames.size());
  for (size_t f = 0; f < clip.frames.size(); ++f) EXPECT_EQ(clip.frames[f].rgb, plain.frames[f].rgb) << f;
  EXPECT_EQ(clip.twin_frames.size(), clip.frames.size());
  EXPECT_EQ(clip.object_offset.size(), clip.frames.size());
  EXPECT_TRUE(plain.twin_frames.empty() && plain.object_offset.empty());
}

TEST(Play, AStillTwinsObjectsStayWhereTheClipsMove) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  PlayOptions options = small_clips();
  options.frames = 48;
  options.still_twin = true;
  options.object_share = 1.0;
  options.start_above_object = true;
  int moved = 0;
  for (std::uint64_t seed = 0; seed < 6; ++seed) {
    const PlayClip clip = render_play_clip(assets, seed, options);
    // Both start from the same settled scene: the first frames are the same picture.
    EXPECT_EQ(clip.frames.front().rgb, clip.twin_frames.front().rgb) << clip.scene;
    EXPECT_EQ(clip.object_offset.front(), 0.0) << clip.scene;
    if (clip.object_offset.back() < 0.03) continue;
    ++moved;  // the arm moved something in the clip, and the twin shows it unmoved
    EXPECT_NE(clip.frames.back().rgb, clip.twin_frames.back().rgb) << clip.scene;
  }
  EXPECT_GE(moved, 1);
}

TEST(Play, RejectsAnEmptyClip) {
  PlayOptions options = small_clips();
  options.frames = 0;
  EXPECT_THROW(render_play_clip("/nonexistent", 0, options), MujocoError);
}

}  // namespace
}  // namespace rarm::sim
