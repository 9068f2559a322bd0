// SPDX-License-Identifier: Apache-2.0
// The MuJoCo glue (errors throw instead of ending the process) and MujocoEnv: reset settling, seeded
// randomisation within Meta-World's ranges, action and mocap clipping, the gripper, misuse.
#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>

#include <unistd.h>

#include <gtest/gtest.h>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/mujoco_support.h"
#include "sim_test_support.h"

namespace rarm::sim {
namespace {

std::filesystem::path write_file(const std::string& name, const std::string& text) {
  const std::filesystem::path path =
      std::filesystem::path(RARM_SIM_TEST_TMP_DIR) / (std::to_string(::getpid()) + "_" + name);
  std::ofstream(path) << text;
  return path;
}

TEST(MujocoSupport, BrokenXmlThrowsNamingTheFile) {
  const auto xml = write_file("broken.xml", "<mujoco><worldbody><geom type=\"box\" size=\"1 1\"></worldbody>");
  try {
    load_model(xml);
    FAIL() << "no exception";
  } catch (const MujocoError& e) {
    EXPECT_NE(std::string(e.what()).find(xml.filename().string()), std::string::npos) << e.what();
  }
}

TEST(MujocoSupport, MissingFileThrows) { EXPECT_THROW(load_model("/nonexistent/scene.xml"), MujocoError); }

TEST(MujocoSupport, MjuErrorThrowsInsteadOfExiting) {
  install_mujoco_handlers();
  EXPECT_THROW(mju_error("deliberate"), MujocoError);
}

TEST(MujocoSupport, ErrorsInsideMujocoThrow) {
  // An error raised deep inside MuJoCo (here its stack allocator) must unwind to us, not exit.
  const auto xml = write_file("tiny.xml", "<mujoco><worldbody><geom type=\"sphere\" size=\"1\"/></worldbody></mujoco>");
  ModelPtr model = load_model(xml);
  DataPtr data = make_data(*model);
  EXPECT_THROW(mj_stackAlloc(data.get(), std::numeric_limits<int>::max() / 16), MujocoError);
}

TEST(MujocoSupport, MissingNamesThrow) {
  const auto xml = write_file("named.xml", "<mujoco><worldbody><body name=\"a\"/></worldbody></mujoco>");
  ModelPtr model = load_model(xml);
  EXPECT_EQ(require_id(*model, mjOBJ_BODY, "a"), 1);
  EXPECT_THROW(require_id(*model, mjOBJ_BODY, "b"), MujocoError);
}

TEST(MujocoEnv, BadAssetsFolderThrows) {
  EXPECT_THROW(MujocoEnv("/nonexistent/assets", TaskId::kDrawerOpen), MujocoError);
}

TEST(MujocoEnv, ResetParksTheHandAtItsInitialPosition) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  for (TaskId task : kAllTasks) {
    MujocoEnv env(assets, task);
    env.reset(0);
    EXPECT_LT(norm(env.hand_pos() - env.task().hand_init_pos()), 0.02) << task_name(task);
    EXPECT_GT(env.gripper_opening(), 0.9) << task_name(task);
    EXPECT_FALSE(env.success()) << task_name(task);
    EXPECT_NEAR(env.progress(), 0.0, 0.01) << task_name(task);
  }
}

TEST(MujocoEnv, SameSeedSameStateOtherSeedOtherScene) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  for (TaskId task : kAllTasks) {
    MujocoEnv env(assets, task);
    env.reset(7);
    const std::vector<double> first(env.data().qpos, env.data().qpos + env.model().nq);
    const Vec3 object = env.object_pos();
    env.reset(8);
    env.reset(7);
    EXPECT_EQ(0, std::memcmp(first.data(), env.data().qpos, first.size() * sizeof(double))) << task_name(task);
    EXPECT_EQ(norm(env.object_pos() - object), 0.0) << task_name(task);
    env.reset(8);
    EXPECT_GT(norm(env.object_pos() - object) + norm(env.target_pos() - object), 0.0) << task_name(task);
  }
}

TEST(MujocoEnv, ResetsDrawFromMetaWorldsRanges) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  constexpr double kTol = 1e-3;  // the settled object may sit a hair off its drawn position
  MujocoEnv drawer(assets, TaskId::kDrawerOpen);
  MujocoEnv button(assets, TaskId::kButtonPressWall);
  MujocoEnv coffee(assets, TaskId::kCoffeePull);
  MujocoEnv soccer(assets, TaskId::kSoccer);
  for (std::uint64_t seed = 0; seed < 20; ++seed) {
    drawer.reset(seed);
    const Vec3 handle = drawer.object_pos();
    EXPECT_LE(std::abs(handle.x), 0.1 + kTol);
    EXPECT_NEAR(drawer.target_pos().y, 0.9 - 0.36, kTol);
    EXPECT_NEAR(drawer.target_pos().x, handle.x, kTol);

    button.reset(seed);
    const Vec3 hole = button.target_pos();  // 0.1 m in front of the box
    EXPECT_LE(std::abs(hole.x), 0.05 + kTol);
    EXPECT_GE(hole.y, 0.85 - 0.1 - kTol);
    EXPECT_LE(hole.y, 0.9 - 0.1 + kTol);
    EXPECT_NEAR(hole.y - button.object_pos().y, 0.093, kTol);

    coffee.reset(seed);
    const Vec3 mug = coffee.object_pos();
    const Vec3 mug_goal = coffee.target_pos();
    EXPECT_LE(std::abs(mug.x), 0.05 + kTol);
    EXPECT_GE(mug.y, 0.7 - kTol);
    EXPECT_LE(mug.y, 0.75 + kTol);
    EXPECT_LE(std::abs(mug_goal.x), 0.1);
    EXPECT_GE(mug_goal.y, 0.55);
    EXPECT_LE(mug_goal.y, 0.65);
    EXPECT_GE(norm_xy(mug - mug_goal), 0.15 - kTol);

    soccer.reset(seed);
    const Vec3 ball = soccer.object_pos();
    const Vec3 goal = soccer.target_pos();
    EXPECT_LE(std::abs(ball.x), 0.1 + kTol);
    EXPECT_GE(ball.y, 0.6 - kTol);
    EXPECT_LE(ball.y, 0.7 + kTol);
    EXPECT_GE(goal.y, 0.8);
    EXPECT_LE(goal.y, 0.9);
    EXPECT_GE(norm_xy(ball - goal), 0.15 - kTol);
  }
}

TEST(MujocoEnv, ActionsMoveTheMocapAtMostOneCentimetrePerAxis) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen);
  env.reset(0);
  Vec3 before = env.mocap_pos();
  env.step({5.0, -7.0, 0.5, 0.0});
  Vec3 moved = env.mocap_pos() - before;
  EXPECT_NEAR(moved.x, 0.01, 1e-12);
  EXPECT_NEAR(moved.y, -0.01, 1e-12);
  EXPECT_NEAR(moved.z, 0.005, 1e-12);
}

TEST(MujocoEnv, MocapStaysInsideItsBounds) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kSoccer);
  env.reset(0);
  for (int i = 0; i < 120; ++i) env.step({1.0, 1.0, 1.0, 0.0});
  EXPECT_DOUBLE_EQ(env.mocap_pos().x, kMocapHigh.x);
  EXPECT_DOUBLE_EQ(env.mocap_pos().y, kMocapHigh.y);
  EXPECT_DOUBLE_EQ(env.mocap_pos().z, kMocapHigh.z);
  for (int i = 0; i < 150; ++i) env.step({-1.0, -1.0, -1.0, 0.0});
  EXPECT_DOUBLE_EQ(env.mocap_pos().x, kMocapLow.x);
  EXPECT_DOUBLE_EQ(env.mocap_pos().y, kMocapLow.y);
  EXPECT_DOUBLE_EQ(env.mocap_pos().z, kMocapLow.z);
}

TEST(MujocoEnv, GripperClosesOnPlusOneAndOpensOnMinusOne) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen);
  env.reset(0);
  for (int i = 0; i < 25; ++i) env.step({0.0, 0.0, 0.0, 3.0});  // clipped to +1
  EXPECT_LT(env.gripper_opening(), 0.5);
  for (int i = 0; i < 25; ++i) env.step({0.0, 0.0, 0.0, -1.0});
  EXPECT_GT(env.gripper_opening(), 0.9);
}

TEST(MujocoEnv, EpisodesHaveFixedLengthAndRejectMisuse) {
  RARM_SIM_ASSETS_OR_SKIP(assets);
  MujocoEnv env(assets, TaskId::kDrawerOpen, 3);
  EXPECT_THROW(env.step({0, 0, 0, 0}), std::logic_error);  // before reset
  env.reset(0);
  EXPECT_THROW(env.step({std::nan(""), 0, 0, 0}), std::invalid_argument);
  EXPECT_FALSE(env.step({0, 0, 0, 0}).truncated);
  EXPECT_FALSE(env.step({0, 0, 0, 0}).truncated);
  EXPECT_TRUE(env.step({0, 0, 0, 0}).truncated);
  EXPECT_THROW(env.step({0, 0, 0, 0}), std::logic_error);
  env.reset(1);
  EXPECT_EQ(env.steps_taken(), 0);
  EXPECT_THROW(MujocoEnv(std::filesystem::path("x"), TaskId::kSoccer, 0), std::invalid_argument);
}

}  // namespace
}  // namespace rarm::sim
