// SPDX-License-Identifier: Apache-2.0
// rarm-sim play: a pretraining set of task-agnostic play clips (play.h) as PNG folders plus a
// manifest.json in the layout of ../shared/data/videos, which tools/train reads. With --twins each clip
// also gets its still twin (twin/NNNNN) and the per-frame object offset between the two.
#include <atomic>
#include <cmath>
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

std::string clip_id(const char* folder, int index) {
  char id[32];
  std::snprintf(id, sizeof id, "%s/%05d", folder, index);
  return id;
}

void write_frames(const std::filesystem::path& out, const std::string& id, const std::vector<RgbFrame>& frames) {
  FrameWriter writer(out, id, OutputFormat::kFrames, frames.front().width, frames.front().height, 30);
  for (const RgbFrame& frame : frames) writer.add(frame);
  writer.close();
}

// Millimetres are plenty for telling moved objects from still ones, and keep the manifest readable.
std::vector<double> rounded_to_mm(const std::vector<double>& metres) {
  std::vector<double> out;
  for (double m : metres) out.push_back(std::round(m * 1000.0) / 1000.0);
  return out;
}

}  // namespace

int cmd_play(int argc, char** argv) {
  const Options options(argc, argv, 2, {"assets", "out", "clips", "frames", "seed", "jobs", "width", "height",
                                               "object-share"},
                        {"quiet", "twins", "start-above-object"});
  const std::filesystem::path assets = assets_dir(options);
  const std::filesystem::path out = options.require("out");
  const int clips = options.get_int("clips", 1000);
  const int jobs = options.get_int("jobs", 2);
  const std::uint64_t first_seed = options.get_seed("seed", 7000000);
  PlayOptions play;
  play.frames = options.get_int("frames", play.frames);
  play.width = options.get_int("width", play.width);
  play.height = options.get_int("height", play.height);
  play.still_twin = options.flag("twins");
  play.object_share = options.get_fraction("object-share", play.object_share);
  play.start_above_object = options.flag("start-above-object");
  if (clips < 1 || jobs < 1 || play.frames < 2) throw UsageError("--clips and --jobs must be >= 1, --frames >= 2");
  std::filesystem::create_directories(out / "play");
  if (play.still_twin) std::filesystem::create_directories(out / "twin");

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
        const std::string id = clip_id("play", i);
        write_frames(out, id, clip.frames);
        nlohmann::ordered_json entry = {{"id", id},
                                        {"kind", "sim-play"},
                                        {"scene", clip.scene},
                                        {"seed", seed},
                                        {"camera", clip.camera},
                                        {"speed", clip.speed},
                                        {"steps_per_frame", clip.steps_per_frame},
                                        {"attempts", clip.attempts},
                                        {"frames", clip.frames.size()}};
        if (play.still_twin) {
          write_frames(out, clip_id("twin", i), clip.twin_frames);
          entry["twin"] = clip_id("twin", i);
          entry["object_offset"] = rounded_to_mm(clip.object_offset);
        }
        entries[static_cast<size_t>(i)] = std::move(entry);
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
