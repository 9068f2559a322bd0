// SPDX-License-Identifier: Apache-2.0
// The fixed reward-quality benchmark set: per task one reference demonstration, ten successes and ten
// failures spread over the task's failure modes, each with a fixed seed, and the settings it is
// rendered with. The same plan on other seeds is the validation split: models and settings are chosen
// on it, so that the test split's numbers stay a measurement.
#pragma once

#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "rarm/sim/renderer.h"
#include "rarm/sim/task.h"

namespace rarm::sim {

enum class EpisodeRole { kReference, kSuccess, kFailure };

/// "reference", "success", "failure".
std::string_view role_name(EpisodeRole role);

struct PlannedEpisode {
  TaskId task;
  EpisodeRole role;
  std::string policy;  ///< a name from policies_for(task)
  std::uint64_t seed;
};

/// Seeds of the test split: the reference uses kReferenceSeed, successes kFirstSuccessSeed.., failures
/// kFirstFailureSeed.., the same numbers for every task. The validation split adds kValidationSeedOffset
/// to each. Training data must leave both splits' (task, seed) pairs out.
inline constexpr std::uint64_t kReferenceSeed = 1000;
inline constexpr std::uint64_t kFirstSuccessSeed = 1001;
inline constexpr std::uint64_t kFirstFailureSeed = 2001;
inline constexpr std::uint64_t kValidationSeedOffset = 2000;
inline constexpr int kEpisodesPerRole = 10;

enum class BenchmarkSplit { kTest, kValidation };

/// "test", "validation".
std::string_view split_name(BenchmarkSplit split);
/// The split named `name`; throws std::invalid_argument for any other name.
BenchmarkSplit parse_split(std::string_view name);

/// Episode length of the benchmark: every success script has finished by step ~210, and frame_skip
/// stays 5, so an episode is 250 × 12.5 ms = 3.1 s of simulated time.
inline constexpr int kBenchmarkSteps = 250;

/// 128×128 frames from corner2, shadows, reflections and MSAA off.
RenderOptions benchmark_render_options();

/// Every episode of the split, task by task: reference, then successes, then failures. Failure i uses the
/// task's (i mod number of failure modes)-th failure policy, so the modes get 2-3 episodes each.
std::vector<PlannedEpisode> benchmark_plan(BenchmarkSplit split = BenchmarkSplit::kTest);

}  // namespace rarm::sim
