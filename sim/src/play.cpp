// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/play.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <optional>
#include <utility>

#include "rarm/sim/mujoco_env.h"
#include "rarm/sim/mujoco_support.h"
#include "rarm/sim/rng.h"
#include "sawyer_control.h"

namespace rarm::sim {
namespace {

constexpr int kSettleSteps = 50;        // env steps that let objects and hand come to rest before recording
constexpr int kWaypointTimeout = 60;    // env steps before a waypoint that cannot be reached is given up
constexpr double kReachedDistance = 0.01;
constexpr int kMaxAttempts = 4;
// Named cameras of Meta-World's Sawyer base; a share of the clips uses them so that the fixed views of
// the benchmark's kind are in the data (on other scenes).
constexpr std::array<const char*, 4> kNamedCameras = {"corner", "corner2", "corner3", "corner4"};

Vec3 clamp_to_workspace(const Vec3& p) {
  return {std::clamp(p.x, kMocapLow.x, kMocapHigh.x), std::clamp(p.y, kMocapLow.y, kMocapHigh.y),
          std::clamp(p.z, kMocapLow.z, kMocapHigh.z)};
}

Vec3 random_workspace_point(Rng& rng) {
  return {rng.uniform(-0.3, 0.3), rng.uniform(0.45, 0.85), rng.uniform(0.06, 0.3)};
}

bool is_robot_joint(const mjModel& model, int joint) {
  const char* name = mj_id2name(&model, mjOBJ_JOINT, joint);
  if (name == nullptr) return false;
  const std::string_view n(name);
  return n.rfind("right_j", 0) == 0 || n == "r_close" || n == "l_close";
}

// Bodies that move when pushed or pulled: free objects, doors, drawers, handles, dials.
std::vector<int> movable_bodies(const mjModel& model) {
  std::vector<int> bodies;
  for (int j = 0; j < model.njnt; ++j) {
    if (is_robot_joint(model, j)) continue;
    const int body = model.jnt_bodyid[j];
    if (std::find(bodies.begin(), bodies.end(), body) == bodies.end()) bodies.push_back(body);
  }
  return bodies;
}

// Keeps every non-robot joint at the state it had when the hold began: what a still twin's objects do.
class ObjectHold {
 public:
  ObjectHold(const mjModel& model, const mjData& data) {
    for (int j = 0; j < model.njnt; ++j) {
      if (is_robot_joint(model, j)) continue;
      const int qpos = model.jnt_qposadr[j];
      const int dofs = (j + 1 < model.njnt ? model.jnt_dofadr[j + 1] : model.nv) - model.jnt_dofadr[j];
      const int coords = (j + 1 < model.njnt ? model.jnt_qposadr[j + 1] : model.nq) - qpos;
      held_.push_back({qpos, coords, model.jnt_dofadr[j], dofs});
    }
    for (const Joint& joint : held_)
      values_.insert(values_.end(), data.qpos + joint.qpos, data.qpos + joint.qpos + joint.coords);
  }

  void restore(const mjModel& model, mjData& data) const {
    size_t next = 0;
    for (const Joint& joint : held_) {
      std::copy(values_.begin() + next, values_.begin() + next + joint.coords, data.qpos + joint.qpos);
      std::fill(data.qvel + joint.dof, data.qvel + joint.dof + joint.dofs, 0.0);
      next += joint.coords;
    }
    mj_forward(&model, &data);
  }

 private:
  struct Joint {
    int qpos, coords, dof, dofs;
  };
  std::vector<Joint> held_;
  std::vector<double> values_;
};

// Geoms that belong to one of `bodies` or hang below one (a drawer's handle, a door's knob).
std::vector<int> geoms_of(const mjModel& model, const std::vector<int>& bodies) {
  std::vector<int> geoms;
  for (int g = 0; g < model.ngeom; ++g) {
    for (int b = model.geom_bodyid[g]; b > 0; b = model.body_parentid[b]) {
      if (std::find(bodies.begin(), bodies.end(), b) != bodies.end()) {
        geoms.push_back(g);
        break;
      }
    }
  }
  return geoms;
}

double largest_geom_offset(const std::vector<int>& geoms, const mjData& a, const mjData& b) {
  double largest = 0;
  for (int g : geoms) largest = std::max(largest, norm(vec3_at(a.geom_xpos + 3 * g) - vec3_at(b.geom_xpos + 3 * g)));
  return largest;
}

// Colours and lights drawn per clip; textures keep their pattern but get tinted.
void randomise_appearance(mjModel& model, Rng& rng) {
  auto tint = [&](float* rgba) {
    for (int c = 0; c < 3; ++c) rgba[c] = static_cast<float>(std::clamp(rgba[c] * rng.uniform(0.55, 1.35), 0.0, 1.0));
  };
  for (int m = 0; m < model.nmat; ++m) tint(model.mat_rgba + 4 * m);
  for (int g = 0; g < model.ngeom; ++g)
    if (model.geom_matid[g] < 0) tint(model.geom_rgba + 4 * g);
  for (int l = 0; l < model.nlight; ++l) {
    const double gain = rng.uniform(0.5, 1.2);
    for (int c = 0; c < 3; ++c) model.light_diffuse[3 * l + c] = static_cast<float>(gain * rng.uniform(0.8, 1.0));
    model.light_dir[3 * l + 0] = static_cast<float>(rng.uniform(-0.5, 0.5));
    model.light_dir[3 * l + 1] = static_cast<float>(rng.uniform(-0.5, 0.5));
    model.light_dir[3 * l + 2] = -1.0f;
  }
  const float ambient = static_cast<float>(rng.uniform(0.05, 0.4));
  for (int c = 0; c < 3; ++c) model.vis.headlight.ambient[c] = ambient;
}

void scatter_free_objects(const mjModel& model, mjData& data, Rng& rng) {
  for (int j = 0; j < model.njnt; ++j) {
    if (model.jnt_type[j] != mjJNT_FREE) continue;
    double* q = data.qpos + model.jnt_qposadr[j];
    q[0] += rng.uniform(-0.12, 0.12);
    q[1] += rng.uniform(-0.1, 0.1);
  }
  mj_forward(&model, &data);
}

RenderOptions random_view(Rng& rng, const PlayOptions& options, std::string& description) {
  RenderOptions view;
  view.width = options.width;
  view.height = options.height;
  if (rng.uniform() < 0.3) {
    view.camera = kNamedCameras[static_cast<size_t>(rng.uniform() * kNamedCameras.size())];
    description = view.camera;
    return view;
  }
  OrbitCamera orbit;
  orbit.lookat = {rng.uniform(-0.15, 0.15), rng.uniform(0.5, 0.75), rng.uniform(0.0, 0.2)};
  orbit.distance = rng.uniform(1.0, 2.0);
  // Anywhere around the table except straight behind the arm's base, which hides the scene.
  orbit.azimuth = 115 + rng.uniform(0, 310);
  orbit.elevation = rng.uniform(-60, -15);
  view.orbit = orbit;
  char text[96];
  std::snprintf(text, sizeof text, "orbit az=%.0f el=%.0f d=%.2f", orbit.azimuth, orbit.elevation, orbit.distance);
  description = text;
  return view;
}

// The play script: a sequence of waypoints, about half of them an object to reach, grasp and carry or
// push somewhere else, the rest free motion; the gripper closes at objects and opens after carrying.
class PlayScript {
 public:
  PlayScript(Rng& rng, std::vector<int> objects, double object_share)
      : rng_(rng), objects_(std::move(objects)), object_share_(object_share) {}

  // The next (mocap target, gripper) pair for the current state.
  std::pair<Vec3, double> next(const mjData& data) {
    if (plan_.empty() || steps_on_waypoint_ >= kWaypointTimeout ||
        norm(vec3_at(data.mocap_pos) - plan_.front().first) < kReachedDistance) {
      if (!plan_.empty()) plan_.erase(plan_.begin());
      steps_on_waypoint_ = 0;
      if (plan_.empty()) plan_more(data);
    }
    ++steps_on_waypoint_;
    return plan_.front();
  }

 private:
  void plan_more(const mjData& data) {
    if (!objects_.empty() && rng_.uniform() < object_share_) {
      const int body = objects_[static_cast<size_t>(rng_.uniform() * objects_.size())];
      const Vec3 at = vec3_at(data.xpos + 3 * body) + Vec3{rng_.uniform(-0.02, 0.02), rng_.uniform(-0.02, 0.02), 0};
      const Vec3 grasp = clamp_to_workspace(at + Vec3{0, 0, 0.02});
      const Vec3 above = clamp_to_workspace(at + Vec3{0, 0, 0.12});
      const Vec3 away = clamp_to_workspace(random_workspace_point(rng_));
      plan_.push_back({above, -1.0});
      plan_.push_back({grasp, -1.0});
      for (int i = 0; i < 3; ++i) plan_.push_back({grasp, 1.0});  // give the fingers time to close
      plan_.push_back({away, 1.0});
      plan_.push_back({away, -1.0});
    } else {
      plan_.push_back({clamp_to_workspace(random_workspace_point(rng_)), rng_.uniform() < 0.5 ? 1.0 : -1.0});
    }
  }

  Rng& rng_;
  std::vector<int> objects_;
  double object_share_;
  std::vector<std::pair<Vec3, double>> plan_;
  int steps_on_waypoint_ = 0;
};

bool try_render(const std::filesystem::path& xml, std::uint64_t seed, const PlayOptions& options, PlayClip& clip) {
  Rng rng(seed);
  ModelPtr model = load_model(xml);
  detail::prepare_sawyer_scene(*model, xml);
  randomise_appearance(*model, rng);
  DataPtr data = make_data(*model);
  scatter_free_objects(*model, *data, rng);

  clip.speed = rng.uniform(0.35, 1.0);
  clip.steps_per_frame = rng.uniform() < 0.7 ? 1 : 2;
  const RenderOptions view = random_view(rng, options, clip.camera);
  const std::vector<int> objects = movable_bodies(*model);
  const Vec3 start = options.start_above_object && !objects.empty()
                         ? clamp_to_workspace(vec3_at(data->xpos + 3 * objects[static_cast<size_t>(
                                                              rng.uniform() * objects.size())]) +
                                              Vec3{0, 0, 0.12})
                         : random_workspace_point(rng);
  for (int i = 0; i < kSettleSteps; ++i) {
    detail::set_mocap_target(*data, start);
    detail::simulate_env_step(*model, *data, -1.0);
  }

  Renderer renderer(*model, view);
  PlayScript script(rng, objects, options.object_share);
  // The twin starts from the settled state and then only receives the clip's commands.
  DataPtr twin;
  std::optional<ObjectHold> hold;
  std::vector<int> geoms;
  if (options.still_twin) {
    twin = make_data(*model);
    mj_copyData(twin.get(), model.get(), data.get());
    hold.emplace(*model, *data);
    geoms = geoms_of(*model, objects);
  }
  clip.frames.clear();
  clip.twin_frames.clear();
  clip.object_offset.clear();
  while (static_cast<int>(clip.frames.size()) < options.frames) {
    clip.frames.push_back(renderer.render(*data));
    if (twin) {
      clip.twin_frames.push_back(renderer.render(*twin));
      clip.object_offset.push_back(largest_geom_offset(geoms, *data, *twin));
    }
    for (int s = 0; s < clip.steps_per_frame; ++s) {
      const auto [target, grip] = script.next(*data);
      const Vec3 mocap = vec3_at(data->mocap_pos);
      const Vec3 to_target = target - mocap;
      const double length = norm(to_target);
      const double step = std::min(length, clip.speed * kActionScale);
      const Vec3 command = clamp_to_workspace(length > 0 ? mocap + (step / length) * to_target : mocap);
      detail::set_mocap_target(*data, command);
      detail::simulate_env_step(*model, *data, grip);
      if (twin) {
        detail::set_mocap_target(*twin, command);
        detail::simulate_env_step(*model, *twin, grip);
        hold->restore(*model, *twin);
      }
    }
    if (detail::saw_bad_numbers(*data) || (twin && detail::saw_bad_numbers(*twin))) return false;
  }
  return true;
}

}  // namespace

const std::vector<std::string_view>& play_scenes() {
  static const std::vector<std::string_view> scenes = {
      "sawyer_xyz/sawyer_push_v3.xml", "sawyer_xyz/sawyer_pick_place_v3.xml",
      "sawyer_xyz/sawyer_reach_v3.xml", "sawyer_xyz/sawyer_push_wall_v3.xml",
      "sawyer_xyz/sawyer_push_back_v3.xml", "sawyer_xyz/sawyer_pick_place_wall_v3.xml",
      "sawyer_xyz/sawyer_door_lock.xml", "sawyer_xyz/sawyer_door_pull.xml",
      "sawyer_xyz/sawyer_faucet.xml", "sawyer_xyz/sawyer_handle_press.xml",
      "sawyer_xyz/sawyer_handle_press_sideways.xml", "sawyer_xyz/sawyer_lever_pull.xml",
      "sawyer_xyz/sawyer_dial.xml", "sawyer_xyz/sawyer_basketball.xml",
      "sawyer_xyz/sawyer_bin_picking.xml", "sawyer_xyz/sawyer_button_press.xml",
      "sawyer_xyz/sawyer_button_press_topdown.xml", "sawyer_xyz/sawyer_laptop.xml",
      "sawyer_xyz/sawyer_plate_slide.xml", "sawyer_xyz/sawyer_plate_slide_sideway.xml",
      "sawyer_xyz/sawyer_peg_unplug_side.xml", "sawyer_xyz/sawyer_assembly_peg.xml",
      "sawyer_xyz/sawyer_pick_out_of_hole.xml", "sawyer_xyz/sawyer_reach_push_pick_and_place.xml",
  };
  return scenes;
}

PlayClip render_play_clip(const std::filesystem::path& assets_dir, std::uint64_t clip_seed, const PlayOptions& options) {
  if (options.frames < 1) throw MujocoError("a play clip needs at least one frame");
  PlayClip clip;
  Rng pick(derive_seed(clip_seed, 0));
  clip.scene = std::string(play_scenes()[static_cast<size_t>(pick.uniform() * play_scenes().size())]);
  for (clip.attempts = 1; clip.attempts <= kMaxAttempts; ++clip.attempts) {
    if (try_render(assets_dir / clip.scene, derive_seed(clip_seed, static_cast<std::uint64_t>(clip.attempts)), options,
                   clip))
      return clip;
  }
  throw MujocoError("play clip " + std::to_string(clip_seed) + " on " + clip.scene + ": MuJoCo went unstable in " +
                    std::to_string(kMaxAttempts) + " attempts");
}

}  // namespace rarm::sim
