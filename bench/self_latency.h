// SPDX-License-Identifier: Apache-2.0
// This runtime's side of latency_vs_baselines: the same measurements the peers in bench/peers/ make.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace rarm::bench {

struct LatencyPlan {
  bool bf16 = false;  ///< rarm's bf16 linear layers (Precision::kBF16)
  int threads = 2;
  std::vector<int> refs = {64, 128, 256};
  int runs = 7;
};

/// Times the checkpoint at `path` (bench/peers/README.md defines every field) and returns the peers'
/// JSON schema with runtime "rarm". Run it in a process of its own: it reports that process's peak RSS.
nlohmann::json measure_rarm(const std::string& path, const LatencyPlan& plan);

}  // namespace rarm::bench
