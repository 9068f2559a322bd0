// SPDX-License-Identifier: Apache-2.0
// MuJoCo C API glue: error handling that throws instead of exiting, owning handles for mjModel/mjData,
// XML loading and name lookups that fail loudly.
#pragma once

#include <filesystem>
#include <memory>
#include <stdexcept>
#include <string>

#include <mujoco/mujoco.h>

namespace rarm::sim {

/// Thrown for every MuJoCo failure: a model that does not compile, a missing named element, or a call
/// into MuJoCo that ends in mju_error.
class MujocoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Installs the process-wide MuJoCo handlers (idempotent, thread-safe; everything in this library calls
/// it before touching MuJoCo). mju_user_error throws MujocoError — MuJoCo's default prints "Press Enter
/// to exit" and ends the process. mju_user_warning prints "MuJoCo warning: ..." to stderr — the default
/// also writes MUJOCO_LOG.TXT into the working directory. Numerical blow-ups are not reported through the
/// warning text; MujocoEnv reads mjData's warning counters instead.
void install_mujoco_handlers();

struct ModelDeleter {
  void operator()(mjModel* model) const { mj_deleteModel(model); }
};
struct DataDeleter {
  void operator()(mjData* data) const { mj_deleteData(data); }
};
using ModelPtr = std::unique_ptr<mjModel, ModelDeleter>;
using DataPtr = std::unique_ptr<mjData, DataDeleter>;

/// Compiles an MJCF file (includes resolve relative to its folder). Throws MujocoError naming the file
/// and quoting the compiler's message.
ModelPtr load_model(const std::filesystem::path& xml);

/// A fresh mjData for `model`.
DataPtr make_data(const mjModel& model);

/// Id of the named element of `type` (mjOBJ_BODY, mjOBJ_SITE, ...); throws MujocoError if it is absent.
int require_id(const mjModel& model, mjtObj type, const std::string& name);

}  // namespace rarm::sim
