// SPDX-License-Identifier: Apache-2.0
#include "step_output.h"

#include <fstream>

#include <nlohmann/json.hpp>

#include "rarm/error.h"

namespace rarm::cli {
namespace {

std::string number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%.6g", value);
  return text;
}

std::ofstream open_output(const std::string& path) {
  std::ofstream out(path, std::ios::binary);
  if (!out) throw Error(ErrorCode::kIo, "cannot create " + path);
  return out;
}

void close_output(std::ofstream& out, const std::string& path) {
  out.close();
  if (!out) throw Error(ErrorCode::kIo, "cannot write " + path);
}

}  // namespace

RunSummary summarize(const std::vector<Step>& steps) {
  RunSummary summary;
  summary.frames = static_cast<int64_t>(steps.size());
  for (const Step& step : steps) {
    summary.scored += step.scored;
    summary.confident += step.scored && step.confident;
    summary.total_reward += step.reward;
  }
  if (!steps.empty()) summary.final_progress = steps.back().progress;
  return summary;
}

std::string summary_line(const RunSummary& summary) {
  return "frames " + std::to_string(summary.frames) + ", scored steps " + std::to_string(summary.scored) +
         " (" + std::to_string(summary.confident) + " confident), total reward " +
         number(summary.total_reward) + ", final progress " + number(summary.final_progress);
}

void print_step_table(std::FILE* out, const std::vector<Step>& steps) {
  std::fprintf(out, "%7s %6s %10s %9s %5s %10s %10s %9s\n", "frame", "scored", "reward", "progress", "clip",
               "score", "threshold", "confident");
  for (const Step& step : steps) {
    if (step.scored) {
      std::fprintf(out, "%7lld %6s %10.4g %9.4f %5d %10.4f %10.4f %9s\n",
                   static_cast<long long>(step.frame_index), "yes", step.reward, step.progress,
                   step.matched_clip, step.match_score, step.threshold, step.confident ? "yes" : "no");
    } else {
      std::fprintf(out, "%7lld %6s %10.4g %9.4f %5s %10s %10s %9s\n",
                   static_cast<long long>(step.frame_index), "no", step.reward, step.progress, "-", "-", "-",
                   "-");
    }
  }
}

void write_steps_csv(const std::string& path, const std::vector<Step>& steps) {
  std::ofstream out = open_output(path);
  out << "frame,scored,reward,progress,matched_clip,score,threshold,confident\n";
  for (const Step& step : steps) {
    out << step.frame_index << ',' << (step.scored ? 1 : 0) << ',' << number(step.reward) << ','
        << number(step.progress) << ',';
    if (step.scored) {
      out << step.matched_clip << ',' << number(step.match_score) << ',' << number(step.threshold) << ','
          << (step.confident ? 1 : 0) << '\n';
    } else {
      out << ",,,\n";
    }
  }
  close_output(out, path);
}

void write_steps_json(const std::string& path, const std::vector<Step>& steps, RewardMode mode) {
  const RunSummary summary = summarize(steps);
  nlohmann::ordered_json rows = nlohmann::ordered_json::array();
  for (const Step& step : steps) {
    nlohmann::ordered_json row = {{"frame", step.frame_index},  {"scored", step.scored},
                          {"reward", step.reward},      {"progress", step.progress},
                          {"matched_clip", nullptr},    {"score", nullptr},
                          {"threshold", nullptr},       {"confident", nullptr}};
    if (step.scored) {
      row["matched_clip"] = step.matched_clip;
      row["score"] = step.match_score;
      row["threshold"] = step.threshold;
      row["confident"] = step.confident;
    }
    rows.push_back(std::move(row));
  }
  const nlohmann::ordered_json document = {
      {"mode", reward_mode_name(mode)},
      {"summary",
       {{"frames", summary.frames},
        {"scored_steps", summary.scored},
        {"confident_steps", summary.confident},
        {"total_reward", summary.total_reward},
        {"final_progress", summary.final_progress}}},
      {"steps", std::move(rows)}};
  std::ofstream out = open_output(path);
  out << document.dump(1) << '\n';
  close_output(out, path);
}

}  // namespace rarm::cli
