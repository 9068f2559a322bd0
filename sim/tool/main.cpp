// SPDX-License-Identifier: Apache-2.0
// rarm-sim: Meta-World episodes from scripted policies, rendered on the CPU.
#include <cstdio>
#include <exception>
#include <string>

#include "commands.h"
#include "options.h"

namespace {

constexpr const char* kUsage = R"(usage: rarm-sim COMMAND [options]

  list                         tasks, their policies and failure modes
  render    --task T --out PATH [--policy P] [--seed S] [--steps N]
                               one episode: PATH.mp4 and/or PATH/ (PNG frames) plus PATH.json
  benchmark --out DIR [--split test|validation (test)]
                               the fixed benchmark set (4 tasks x 21 episodes) and DIR/manifest.json;
                               choose models and settings on the validation split (other seeds)
  play      --out DIR [--clips N (1000)] [--frames F (64)] [--seed S (7000000)] [--jobs J (2)]
                               task-agnostic play clips on non-benchmark scenes, for pretraining:
                               DIR/play/NNNNN/ (PNG frames) and DIR/manifest.json; --twins adds
                               each clip's still twin (DIR/twin/NNNNN/: same arm, objects held);
                               --object-share P (0.6) of the hand's plans reach for an object,
                               --start-above-object starts the hand above one
  timing    [--task T] [--frames N (100)] [--runs R (5)]
                               ms per env step and per rendered frame (median)

options:
  --assets DIR                 Meta-World's assets folder (default: $RARM_METAWORLD_ASSETS)
  --format mp4|frames|both     render, benchmark: what to write (default mp4)
  --quiet                      render, benchmark: no progress bar
  --camera NAME (corner2)  --width W (128)  --height H (128)  --shadows  --reflections  --msaa N (0)
                               render, timing (the benchmark's are fixed: these defaults)
  --policy P (success)  --seed S (0)  --steps N (500; the benchmark uses 250)
                               render
)";

}  // namespace

int main(int argc, char** argv) {
  using namespace rarm::sim::tool;
  const std::string command = argc > 1 ? argv[1] : "";
  try {
    if (command == "list") return cmd_list(argc, argv);
    if (command == "render") return cmd_render(argc, argv);
    if (command == "benchmark") return cmd_benchmark(argc, argv);
    if (command == "timing") return cmd_timing(argc, argv);
    if (command == "play") return cmd_play(argc, argv);
    if (command == "-h" || command == "--help" || command == "help") {
      std::fputs(kUsage, stdout);
      return 0;
    }
    throw UsageError(command.empty() ? "no command" : "unknown command '" + command + "'");
  } catch (const UsageError& e) {
    std::fprintf(stderr, "rarm-sim: %s\n\n%s", e.what(), kUsage);
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "\nrarm-sim: %s\n", e.what());
    return 1;
  }
}
