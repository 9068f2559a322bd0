// SPDX-License-Identifier: Apache-2.0
// The per-frame Steps of a scored rollout as a text table, CSV or JSON, and their one-line summary.
//
// Every format has one row per rollout frame with the columns
//   frame, scored, reward, progress, matched_clip, score, threshold, confident
// where matched_clip, score and threshold are empty (CSV), null (JSON) or "-" (table) on unscored rows.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <vector>

#include "rarm/session.h"

namespace rarm::cli {

struct RunSummary {
  int64_t frames = 0;
  int64_t scored = 0;
  int64_t confident = 0;
  double total_reward = 0.0;
  float final_progress = 0.0f;
};
RunSummary summarize(const std::vector<Step>& steps);
std::string summary_line(const RunSummary& summary);

void print_step_table(std::FILE* out, const std::vector<Step>& steps);
/// Throw rarm::Error(kIo) naming `path` if it cannot be written.
void write_steps_csv(const std::string& path, const std::vector<Step>& steps);
/// {"mode": ..., "summary": {...}, "steps": [{...}, ...]}.
void write_steps_json(const std::string& path, const std::vector<Step>& steps, RewardMode mode);

}  // namespace rarm::cli
