// SPDX-License-Identifier: Apache-2.0
// Offscreen RGB rendering of a MuJoCo scene on the CPU with OSMesa (Mesa's llvmpipe), one GL context
// per renderer.
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <mujoco/mujoco.h>

#include "rarm/sim/vec3.h"

struct osmesa_context;  // <GL/osmesa.h>'s OSMesaContext, declared so that users need no GL headers

namespace rarm::sim {

/// A camera orbiting a point (MuJoCo's free camera): it looks at `lookat` from `distance` metres, turned
/// `azimuth` degrees about the world z axis and tilted `elevation` degrees (negative: looking down).
struct OrbitCamera {
  Vec3 lookat;
  double distance = 1.5;
  double azimuth = 90;
  double elevation = -30;
};

/// The settings that decide the pixels. A dataset must keep them fixed: a reward model trained on frames
/// without shadows sees frames with shadows as a different world.
struct RenderOptions {
  int width = 128;
  int height = 128;
  std::string camera = "corner2";  ///< a camera of the model, by name
  std::optional<OrbitCamera> orbit;  ///< when set, used instead of `camera`
  /// Off by default: on llvmpipe, Meta-World's shadows (4096² shadow map) make a frame ~5× slower, and
  /// with its reflections and 4× MSAA ~10× (sim/README.md has the numbers).
  bool shadows = false;
  bool reflections = false;
  int msaa_samples = 0;  ///< offscreen multisamples (Meta-World's XML asks for 4)
};

/// One RGB frame, rows top-down, 3 bytes per pixel, no padding.
struct RgbFrame {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> rgb;
};

/// Renders frames of one model. Frames are upright: MuJoCo's bottom-up rows are flipped to top-down, and
/// images of world-fixed cameras whose up axis points below the horizon (Meta-World's corner, corner2,
/// corner3 and corner4 are mounted upside down) are turned by 180° so that the world's up is the image's
/// up. The renderer owns its GL context; it may be used from one thread at a time (it makes its context
/// current on every call), and `model` must outlive it.
class Renderer {
 public:
  /// Throws MujocoError for an unknown camera, a size outside 1..4096 or a GL context that cannot be made.
  Renderer(const mjModel& model, const RenderOptions& options);
  ~Renderer();

  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  /// The scene in `data` (positions must be forward-computed) as seen by the camera.
  RgbFrame render(const mjData& data);

  const RenderOptions& options() const { return options_; }
  /// Whether frames are turned by 180° (see the class comment).
  bool turned() const { return turned_; }

 private:
  struct GlContextDeleter {
    void operator()(osmesa_context* context) const;
  };

  void make_current();

  const mjModel* model_;
  RenderOptions options_;
  bool turned_ = false;
  std::vector<std::uint8_t> gl_buffer_;  // OSMesa's window framebuffer; MuJoCo draws into its own FBO
  std::unique_ptr<osmesa_context, GlContextDeleter> gl_context_;
  mjvScene scene_;
  mjvCamera camera_;
  mjvOption visual_options_;
  mjrContext context_;
  std::vector<std::uint8_t> raw_;  // mjr_readPixels output, rows bottom-up
};

}  // namespace rarm::sim
