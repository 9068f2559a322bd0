// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the image-folder reader: any bytes, as one image or split into two at a point the first
// byte picks (two frames that may differ in size, format or channels), must read or throw rarm::Error, never
// crash. The decoders are OpenCV's; what is fuzzed is rarm's handling of what they give.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "rarm/error.h"
#include "rarm/video.h"

namespace {

namespace fs = std::filesystem;

void write_file(const fs::path& path, const uint8_t* data, size_t size) {
  std::ofstream(path, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
}

}  // namespace

extern "C" int LLVMFuzzerInitialize(int*, char***) {
  // A header may declare an image of any size; OpenCV's own bound (2^30 pixels) lets one input allocate
  // gigabytes, past libFuzzer's memory limit. Frames the model reads are far smaller.
  setenv("OPENCV_IO_MAX_IMAGE_PIXELS", "16777216", 1);
  return 0;
}

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  static const fs::path folder = fs::temp_directory_path() / ("rarm_fuzz_images_" + std::to_string(::getpid()));
  fs::remove_all(folder);
  fs::create_directories(folder);
  if (size > 1 && data[0] != 255) {  // two images, split where the first byte says
    const size_t split = 1 + data[0] * (size - 1) / 255;
    write_file(folder / "a.png", data + 1, split - 1);
    write_file(folder / "b.jpg", data + split, size - split);
  } else {  // one image
    write_file(folder / "a.png", data, size);
  }
  try {
    const std::vector<rarm::Image> frames = rarm::read_frames(folder.string());
    for (const rarm::Image& frame : frames) {
      if (frame.rgb.size() != static_cast<size_t>(frame.width) * frame.height * 3) std::abort();
    }
  } catch (const rarm::Error&) {
  }
  return 0;
}
