// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/mujoco_support.h"

#include <cstdio>
#include <mutex>

namespace rarm::sim {
namespace {

// mju_user_error must not return (MuJoCo's state is undefined after an error), so it throws.
[[noreturn]] void throw_mujoco_error(const char* message) {
  throw MujocoError(std::string("MuJoCo error: ") + message);
}

void print_mujoco_warning(const char* message) { std::fprintf(stderr, "MuJoCo warning: %s\n", message); }

}  // namespace

void install_mujoco_handlers() {
  static std::once_flag once;
  std::call_once(once, [] {
    mju_user_error = throw_mujoco_error;
    mju_user_warning = print_mujoco_warning;
  });
}

ModelPtr load_model(const std::filesystem::path& xml) {
  install_mujoco_handlers();
  if (!std::filesystem::is_regular_file(xml)) throw MujocoError("MuJoCo model not found: " + xml.string());
  char message[1024] = "";
  ModelPtr model(mj_loadXML(xml.string().c_str(), nullptr, message, sizeof message));
  if (!model) throw MujocoError("cannot compile MuJoCo model " + xml.string() + ": " + message);
  return model;
}

DataPtr make_data(const mjModel& model) {
  install_mujoco_handlers();
  DataPtr data(mj_makeData(&model));
  if (!data) throw MujocoError("mj_makeData failed");
  return data;
}

int require_id(const mjModel& model, mjtObj type, const std::string& name) {
  const int id = mj_name2id(&model, type, name.c_str());
  if (id < 0) throw MujocoError("MuJoCo model has no " + std::string(mju_type2Str(type)) + " named '" + name + "'");
  return id;
}

}  // namespace rarm::sim
