// SPDX-License-Identifier: Apache-2.0
#include "report.h"

#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

namespace rarm::eval {
namespace {

std::string cell(double v) {
  if (std::isnan(v)) return "—";
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f", v);
  return buf;
}

nlohmann::json number(double v) { return std::isnan(v) ? nlohmann::json(nullptr) : nlohmann::json(v); }

nlohmann::json metrics_json(const Metrics& m) {
  return {{"voc", number(m.voc)},
          {"reversed_voc", number(m.reversed_voc)},
          {"failure_success_ratio", number(m.failure_success_ratio)},
          {"auc", number(m.auc)},
          {"success_reward", number(m.success_reward)},
          {"failure_reward", number(m.failure_reward)},
          {"success_final_progress", number(m.success_final_progress)},
          {"failure_final_progress", number(m.failure_final_progress)}};
}

void clean_table(std::ostringstream& out, const std::vector<TaskResult>& rows, size_t mode) {
  out << "| task | VOC ↑ | reversed VOC ↓ | failure/success ↓ | AUC ↑ | success reward | failure reward "
         "| frozen ↓ | shuffled ↓ | reversed ref ↓ | other task ↓ |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const TaskResult& r : rows) {
    const ModeResult& m = r.modes[mode];
    out << "| " << r.task << " | " << cell(m.clean.voc) << " | " << cell(m.clean.reversed_voc) << " | "
        << cell(m.clean.failure_success_ratio) << " | " << cell(m.clean.auc) << " | "
        << cell(m.clean.success_reward) << " | " << cell(m.clean.failure_reward) << " | "
        << cell(m.audit.frozen) << " | " << cell(m.audit.shuffled) << " | "
        << cell(m.audit.reversed_reference) << " | " << cell(m.audit.other_task) << " |\n";
  }
}

}  // namespace

std::string markdown_report(const std::vector<TaskResult>& results) {
  std::ostringstream out;
  if (results.empty()) return "no tasks\n";
  std::vector<TaskResult> rows = results;
  rows.push_back(mean_over_tasks(results));
  const TaskResult& mean = rows.back();
  for (size_t k = 0; k < mean.modes.size(); ++k) {
    out << "### reward mode `" << reward_mode_name(mean.modes[k].mode) << "`\n\n";
    clean_table(out, rows, k);
    out << "\nProbes (frozen, shuffled, reversed reference, other task) are rewards relative to the mean "
           "success reward.\n";
    if (!mean.modes[k].perturbed.empty()) {
      out << "\n| condition (mean over tasks) | VOC ↑ | reversed VOC ↓ | failure/success ↓ | AUC ↑ | "
             "success reward |\n|---|---|---|---|---|---|\n";
      out << "| clean | " << cell(mean.modes[k].clean.voc) << " | " << cell(mean.modes[k].clean.reversed_voc)
          << " | " << cell(mean.modes[k].clean.failure_success_ratio) << " | " << cell(mean.modes[k].clean.auc)
          << " | " << cell(mean.modes[k].clean.success_reward) << " |\n";
      for (const auto& [p, m] : mean.modes[k].perturbed) {
        out << "| " << perturbation_name(p) << " | " << cell(m.voc) << " | " << cell(m.reversed_voc) << " | "
            << cell(m.failure_success_ratio) << " | " << cell(m.auc) << " | " << cell(m.success_reward)
            << " |\n";
      }
    }
    out << "\n";
  }
  return out.str();
}

std::string json_report(const std::vector<TaskResult>& results) {
  nlohmann::json tasks = nlohmann::json::array();
  std::vector<TaskResult> rows = results;
  if (!results.empty()) rows.push_back(mean_over_tasks(results));
  for (const TaskResult& r : rows) {
    nlohmann::json modes = nlohmann::json::object();
    for (const ModeResult& m : r.modes) {
      nlohmann::json perturbed = nlohmann::json::object();
      for (const auto& [p, metrics] : m.perturbed) perturbed[perturbation_name(p)] = metrics_json(metrics);
      modes[reward_mode_name(m.mode)] = {
          {"clean", metrics_json(m.clean)},
          {"perturbed", perturbed},
          {"audit",
           {{"frozen", number(m.audit.frozen)},
            {"shuffled", number(m.audit.shuffled)},
            {"reversed_reference", number(m.audit.reversed_reference)},
            {"other_task", number(m.audit.other_task)}}}};
    }
    tasks.push_back({{"task", r.task}, {"reference_clips", r.reference_clips}, {"modes", modes}});
  }
  return nlohmann::json{{"tasks", tasks}}.dump(2);
}

}  // namespace rarm::eval
