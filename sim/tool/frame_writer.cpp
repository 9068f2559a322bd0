// SPDX-License-Identifier: Apache-2.0
#include "frame_writer.h"

#include <cstdio>
#include <stdexcept>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

namespace rarm::sim::tool {

FrameWriter::FrameWriter(const std::filesystem::path& dir, const std::string& name, OutputFormat format, int width,
                         int height, double fps)
    : dir_(dir) {
  std::filesystem::create_directories(dir);
  if (format != OutputFormat::kFrames) {
    video_file_ = name + ".mp4";
    video_ = std::make_unique<cv::VideoWriter>(
        (dir / video_file_).string(), cv::VideoWriter::fourcc('m', 'p', '4', 'v'), fps, cv::Size(width, height));
    if (!video_->isOpened()) throw std::runtime_error("cannot write video " + (dir / video_file_).string());
  }
  if (format != OutputFormat::kMp4) {
    frames_dir_ = name;
    std::filesystem::create_directories(dir / frames_dir_);
  }
}

FrameWriter::~FrameWriter() = default;

void FrameWriter::add(const RgbFrame& frame) {
  // OpenCV wants BGR; the frame's buffer is RGB and must not be touched.
  const cv::Mat rgb(frame.height, frame.width, CV_8UC3, const_cast<std::uint8_t*>(frame.rgb.data()));
  cv::Mat bgr;
  cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
  if (video_) video_->write(bgr);
  if (!frames_dir_.empty()) {
    char file[32];
    std::snprintf(file, sizeof file, "%06d.png", count_);
    const std::filesystem::path path = dir_ / frames_dir_ / file;
    if (!cv::imwrite(path.string(), bgr)) throw std::runtime_error("cannot write " + path.string());
  }
  ++count_;
}

void FrameWriter::close() {
  if (video_) video_->release();
}

}  // namespace rarm::sim::tool
