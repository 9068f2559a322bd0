// SPDX-License-Identifier: Apache-2.0
// rarm-sim play: a pretraining set of task-agnostic play clips (play.h) as PNG folders plus a
// manifest.json in the layout of ../shared/data/videos, which tools/train reads.
#include <atomic>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "commands.h"
#include "frame_writer.h"
#include "options.h"
#include "progress_bar.h"  // common/
#include "rarm/sim/play.h"

namespace rarm::sim::tool {

using cli::ProgressBar;
namespace {

std::string clip_id(int index) {
  char id[32];
  std::snprintf(id, sizeof id, "play/%05d", index);
  return id;
}

void write_clip(const std::filesystem::path& out, const std::string& id, const PlayClip& clip) {
  FrameWriter writer(out, id, OutputFormat::kFrames, clip.frames.front().width, clip.frames.front().height, 30);
  for (const RgbFrame& frame : clip.frames) writer.add(frame);
  writer.close();
}

}  // namespace

int cmd_play(int argc, char** argv) {
  const Options options(argc, argv, 2, {"assets", "out", "clips", "frames", "seed", "jobs", "width", "height"},
                        {"quiet"});
  const std::filesystem::path assets = assets_dir(options);
  const std::filesystem::path out = options.require("out");
  const int clips = options.get_int("clips", 1000);
  const int jobs = options.get_int("jobs", 2);
  const std::uint64_t first_seed = options.get_seed("seed", 7000000);
  PlayOptions play;
  play.frames = options.get_int("frames", play.frames);
  play.width = options.get_int("width", play.width);
  play.height = options.get_int("height", play.height);
  if (clips < 1 || jobs < 1 || play.frames < 2) throw UsageError("--clips and --jobs must be >= 1, --frames >= 2");
  std::filesystem::create_directories(out / "play");

  std::vector<nlohmann::ordered_json> entries(static_cast<size_t>(clips));
  std::atomic<int> next{0};
  std::mutex report;
  long done = 0;
  std::string failure;
  ProgressBar bar("play", "clips", !options.flag("quiet"));
  auto work = [&] {
    for (int i = next++; i < clips; i = next++) {
      try {
        const std::uint64_t seed = first_seed + static_cast<std::uint64_t>(i);
        const PlayClip clip = render_play_clip(assets, seed, play);
        write_clip(out, clip_id(i), clip);
        entries[static_cast<size_t>(i)] = {{"id", clip_id(i)},         {"kind", "sim-play"},
                                           {"scene", clip.scene},      {"seed", seed},
                                           {"camera", clip.camera},    {"speed", clip.speed},
                                           {"steps_per_frame", clip.steps_per_frame},
                                           {"attempts", clip.attempts}, {"frames", clip.frames.size()}};
        const std::lock_guard<std::mutex> lock(report);
        bar.update(++done, clips);
      } catch (const std::exception& e) {
        const std::lock_guard<std::mutex> lock(report);
        if (failure.empty()) failure = e.what();
        next = clips;  // stop the other workers too
      }
    }
  };
  std::vector<std::thread> workers;
  for (int j = 0; j < jobs; ++j) workers.emplace_back(work);
  for (std::thread& w : workers) w.join();
  bar.finish();
  if (!failure.empty()) throw std::runtime_error(failure);

  const std::filesystem::path manifest = out / "manifest.json";
  std::ofstream file(manifest);
  file << nlohmann::ordered_json(entries).dump(1) << "\n";
  if (!file) throw std::runtime_error("cannot write " + manifest.string());
  std::printf("%d play clips of %d frames -> %s\n", clips, play.frames, manifest.string().c_str());
  return 0;
}

}  // namespace rarm::sim::tool
