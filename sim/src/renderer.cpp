// SPDX-License-Identifier: Apache-2.0
#include "rarm/sim/renderer.h"

#include <algorithm>
#include <string>

#include <GL/osmesa.h>

#include "rarm/sim/mujoco_support.h"

namespace rarm::sim {
namespace {

constexpr int kMaxSide = 4096;
constexpr int kMaxSceneGeoms = 1000;  // the four scenes have fewer than 200 visual geoms

// A camera fixed in the world whose image "up" axis (its local +y) points below the horizon films the
// scene upside down; Meta-World's corner cameras are mounted that way.
bool films_upside_down(const mjModel& model, int camera) {
  if (model.cam_bodyid[camera] != 0 || model.cam_mode[camera] != mjCAMLIGHT_FIXED) return false;
  const mjtNum up_local[3] = {0, 1, 0};
  mjtNum up_world[3];
  mju_rotVecQuat(up_world, up_local, model.cam_quat + 4 * camera);
  return up_world[2] < 0;
}

}  // namespace

void Renderer::GlContextDeleter::operator()(osmesa_context* context) const { OSMesaDestroyContext(context); }

Renderer::Renderer(const mjModel& model, const RenderOptions& options) : model_(&model), options_(options) {
  install_mujoco_handlers();
  if (options.width < 1 || options.width > kMaxSide || options.height < 1 || options.height > kMaxSide)
    throw MujocoError("render size must be 1.." + std::to_string(kMaxSide) + " per side, got " +
                      std::to_string(options.width) + "x" + std::to_string(options.height));
  if (options.msaa_samples < 0) throw MujocoError("msaa_samples must be >= 0");
  const int camera = options.orbit ? -1 : require_id(model, mjOBJ_CAMERA, options.camera);
  turned_ = camera >= 0 && films_upside_down(model, camera);

  gl_buffer_.resize(static_cast<size_t>(options.width) * options.height * 4);
  gl_context_.reset(OSMesaCreateContextExt(OSMESA_RGBA, 24, 8, 0, nullptr));
  if (!gl_context_) throw MujocoError("OSMesaCreateContextExt failed");
  make_current();

  // The offscreen buffer's size and samples are fixed when the context is made, from the model's visual
  // settings; a shallow copy (it shares every array) carries ours without touching the caller's model.
  mjModel settings = model;
  settings.vis.global.offwidth = options.width;
  settings.vis.global.offheight = options.height;
  settings.vis.quality.offsamples = options.msaa_samples;
  if (!options.shadows) settings.vis.quality.shadowsize = 0;  // no 4096² shadow map to allocate
  mjr_defaultContext(&context_);
  mjr_makeContext(&settings, &context_, mjFONTSCALE_50);
  try {
    mjr_setBuffer(mjFB_OFFSCREEN, &context_);
    if (context_.currentBuffer != mjFB_OFFSCREEN) throw MujocoError("MuJoCo's offscreen framebuffer is not available");
    mjv_defaultScene(&scene_);
    mjv_makeScene(&model, &scene_, kMaxSceneGeoms);
  } catch (...) {
    mjr_freeContext(&context_);
    throw;
  }
  scene_.flags[mjRND_SHADOW] = options.shadows;
  scene_.flags[mjRND_REFLECTION] = options.reflections;
  mjv_defaultOption(&visual_options_);
  mjv_defaultCamera(&camera_);
  if (options.orbit) {
    camera_.type = mjCAMERA_FREE;
    camera_.lookat[0] = options.orbit->lookat.x;
    camera_.lookat[1] = options.orbit->lookat.y;
    camera_.lookat[2] = options.orbit->lookat.z;
    camera_.distance = options.orbit->distance;
    camera_.azimuth = options.orbit->azimuth;
    camera_.elevation = options.orbit->elevation;
  } else {
    camera_.type = mjCAMERA_FIXED;
    camera_.fixedcamid = camera;
  }
  raw_.resize(static_cast<size_t>(options.width) * options.height * 3);
}

Renderer::~Renderer() {
  make_current();
  mjv_freeScene(&scene_);
  mjr_freeContext(&context_);
}

void Renderer::make_current() {
  if (!OSMesaMakeCurrent(gl_context_.get(), gl_buffer_.data(), GL_UNSIGNED_BYTE, options_.width, options_.height))
    throw MujocoError("OSMesaMakeCurrent failed");
}

RgbFrame Renderer::render(const mjData& data) {
  make_current();
  mjr_setBuffer(mjFB_OFFSCREEN, &context_);
  // mjv_updateScene takes mjData* only to borrow its scratch stack; the state is not changed.
  mjv_updateScene(model_, const_cast<mjData*>(&data), &visual_options_, nullptr, &camera_, mjCAT_ALL, &scene_);
  const mjrRect viewport = {0, 0, options_.width, options_.height};
  mjr_render(viewport, &scene_, &context_);
  mjr_readPixels(raw_.data(), nullptr, viewport, &context_);

  RgbFrame frame{options_.width, options_.height, std::vector<std::uint8_t>(raw_.size())};
  const size_t row_bytes = static_cast<size_t>(options_.width) * 3;
  for (int r = 0; r < options_.height; ++r) {
    std::uint8_t* out = frame.rgb.data() + r * row_bytes;
    if (turned_) {  // a 180° turn of the top-down image is the bottom-up buffer mirrored left to right
      const std::uint8_t* in = raw_.data() + r * row_bytes;
      for (int c = 0; c < options_.width; ++c) std::copy_n(in + (options_.width - 1 - c) * 3, 3, out + c * 3);
    } else {
      const std::uint8_t* in = raw_.data() + (options_.height - 1 - r) * row_bytes;
      std::copy_n(in, row_bytes, out);
    }
  }
  return frame;
}

}  // namespace rarm::sim
