// SPDX-License-Identifier: Apache-2.0
// Writes an episode's frames as an mp4 (OpenCV, mp4v) and/or a folder of PNGs.
#pragma once

#include <filesystem>
#include <memory>
#include <string>

#include "options.h"
#include "rarm/sim/renderer.h"

namespace cv {
class VideoWriter;
}

namespace rarm::sim::tool {

class FrameWriter {
 public:
  /// Creates `dir`/`name`.mp4 and/or the folder `dir`/`name`/ (frames 000000.png, 000001.png, ...).
  /// Throws std::runtime_error if either cannot be created.
  FrameWriter(const std::filesystem::path& dir, const std::string& name, OutputFormat format, int width, int height,
              double fps);
  ~FrameWriter();

  FrameWriter(const FrameWriter&) = delete;
  FrameWriter& operator=(const FrameWriter&) = delete;

  void add(const RgbFrame& frame);
  /// Flushes and closes the video.
  void close();

  /// The file names written, relative to `dir` (empty when that format is not written).
  std::string video_file() const { return video_file_; }
  std::string frames_dir() const { return frames_dir_; }

 private:
  std::filesystem::path dir_;
  std::string video_file_;
  std::string frames_dir_;
  std::unique_ptr<cv::VideoWriter> video_;
  int count_ = 0;
};

}  // namespace rarm::sim::tool
