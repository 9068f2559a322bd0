// SPDX-License-Identifier: Apache-2.0
// libFuzzer target for the manifests `rarm eval`, `rarm demo` and `rarm choose-slack` read (a benchmark set's and
// a video collection's): any file must parse or throw rarm::Error, never crash.
#include <cstddef>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <string>

#include <unistd.h>

#include "benchmark_manifest.h"
#include "rarm/error.h"

namespace {

// The readers take paths, so each input is written to manifest.json in a folder of this process's own.
const std::filesystem::path& scratch_folder() {
  static const std::filesystem::path folder = [] {
    auto dir = std::filesystem::temp_directory_path() / ("rarm_fuzz_manifest_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    return dir;
  }();
  return folder;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::filesystem::path manifest = scratch_folder() / "manifest.json";
  std::ofstream(manifest, std::ios::binary | std::ios::trunc)
      .write(reinterpret_cast<const char*>(data), static_cast<std::streamsize>(size));
  try {
    rarm::eval::read_benchmark_manifest(manifest.string());
  } catch (const rarm::Error&) {
  }
  try {
    rarm::eval::read_video_collection(scratch_folder().string());
  } catch (const rarm::Error&) {
  }
  return 0;
}
