// SPDX-License-Identifier: Apache-2.0
#include "demonstration.h"

#include <stdexcept>

#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <rarm/sim/episode.h>

namespace rarm::drqv2 {

std::vector<sim::RgbFrame> render_demonstration(const std::filesystem::path& assets, sim::TaskId task,
                                                int episode_env_steps, int action_repeat,
                                                const sim::RenderOptions& render, uint64_t seed) {
  sim::MujocoEnv env(assets, task, episode_env_steps);
  sim::Renderer renderer(env.model(), render);
  auto policy = sim::make_policy(task, "success", seed);
  std::vector<sim::RgbFrame> frames;
  const sim::EpisodeResult result = sim::run_episode(env, *policy, seed, [&](const sim::MujocoEnv& e, int step) {
    if (step % action_repeat == 0) frames.push_back(renderer.render(e.data()));
  });
  if (!result.success)
    throw std::runtime_error("the scripted demonstration of " + std::string(sim::task_name(task)) + " on seed " +
                             std::to_string(seed) + " did not succeed");
  return frames;
}

void write_video(const std::string& path, const std::vector<sim::RgbFrame>& frames, double fps) {
  if (frames.empty()) throw std::runtime_error(path + ": no frames to write");
  cv::VideoWriter writer(path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps,
                         cv::Size(frames[0].width, frames[0].height));
  if (!writer.isOpened()) throw std::runtime_error(path + ": cannot open for writing");
  cv::Mat bgr;
  for (const sim::RgbFrame& frame : frames) {
    cv::cvtColor(cv::Mat(frame.height, frame.width, CV_8UC3, const_cast<uint8_t*>(frame.rgb.data())), bgr,
                 cv::COLOR_RGB2BGR);
    writer.write(bgr);
  }
}

}  // namespace rarm::drqv2
