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
          {"progress_voc", number(m.progress_voc)},
          {"failure_success_ratio", number(m.failure_success_ratio)},
          {"auc", number(m.auc)},
          {"success_reward", number(m.success_reward)},
          {"failure_reward", number(m.failure_reward)},
          {"success_final_progress", number(m.success_final_progress)},
          {"failure_final_progress", number(m.failure_final_progress)}};
}

void clean_table(std::ostringstream& out, const std::vector<TaskResult>& rows, size_t mode) {
  out << "| task | comparator | VOC ↑ | reversed VOC ↓ | progress VOC | failure/success ↓ | AUC ↑ "
         "| success reward | failure reward | frozen ↓ | shuffled ↓ | reversed ref ↓ | other task ↓ |\n"
      << "|---|---|---|---|---|---|---|---|---|---|---|---|---|\n";
  for (const TaskResult& r : rows) {
    const ModeResult& m = r.modes[mode];
    out << "| " << r.task << " | " << r.comparator << " | " << cell(m.clean.voc) << " | "
        << cell(m.clean.reversed_voc) << " | " << cell(m.clean.progress_voc) << " | "
        << cell(m.clean.failure_success_ratio) << " | " << cell(m.clean.auc) << " | "
        << cell(m.clean.success_reward) << " | " << cell(m.clean.failure_reward) << " | "
        << cell(m.audit.frozen) << " | " << cell(m.audit.shuffled) << " | "
        << cell(m.audit.reversed_reference) << " | " << cell(m.audit.other_task) << " |\n";
  }
}

void condition_row(std::ostringstream& out, const std::string& condition, const std::string& comparator,
                   const Metrics& m) {
  out << "| " << condition << " | " << comparator << " | " << cell(m.voc) << " | " << cell(m.reversed_voc)
      << " | " << cell(m.failure_success_ratio) << " | " << cell(m.auc) << " | " << cell(m.success_reward)
      << " |\n";
}

// The means of every comparator under each condition, the comparators of one condition together.
void perturbation_table(std::ostringstream& out, const std::vector<TaskResult>& means, size_t mode) {
  out << "\n| condition (mean over tasks) | comparator | VOC ↑ | reversed VOC ↓ | failure/success ↓ | AUC ↑ | "
         "success reward |\n|---|---|---|---|---|---|---|\n";
  for (const TaskResult& mean : means) condition_row(out, "clean", mean.comparator, mean.modes[mode].clean);
  for (size_t p = 0; p < means.front().modes[mode].perturbed.size(); ++p) {
    for (const TaskResult& mean : means) {
      const auto& [perturbation, metrics] = mean.modes[mode].perturbed[p];
      condition_row(out, perturbation_name(perturbation), mean.comparator, metrics);
    }
  }
}

}  // namespace

std::string markdown_report(const std::vector<TaskResult>& results) {
  std::ostringstream out;
  if (results.empty()) return "no tasks\n";
  const std::vector<TaskResult> means = mean_over_tasks(results);
  std::vector<TaskResult> rows = results;
  rows.insert(rows.end(), means.begin(), means.end());
  bool rotated = false;
  for (const TaskResult& r : results) rotated = rotated || r.references > 1;
  for (size_t k = 0; k < means.front().modes.size(); ++k) {
    out << "### reward mode `" << means.front().modes[k].label() << "`\n\n";
    clean_table(out, rows, k);
    out << "\nVOC: Spearman correlation with time of the matched clip's progress label at the steps the gate "
           "accepts (every scored step when ungated); progress VOC: of the gate's latched progress, which "
           "never falls. Probes (frozen, shuffled, reversed reference, other task) are rewards relative to "
           "the mean success reward.\n";
    if (rotated) {
      out << "Each task's row is the mean over its references: each of its successful episodes in turn, the "
             "others its successes.\n";
    }
    if (!means.front().modes[k].perturbed.empty()) perturbation_table(out, means, k);
    out << "\n";
  }
  return out.str();
}

std::string json_report(const std::vector<TaskResult>& results) {
  nlohmann::json tasks = nlohmann::json::array();
  std::vector<TaskResult> rows = results;
  const std::vector<TaskResult> means = mean_over_tasks(results);
  rows.insert(rows.end(), means.begin(), means.end());
  for (const TaskResult& r : rows) {
    nlohmann::json modes = nlohmann::json::object();
    for (const ModeResult& m : r.modes) {
      nlohmann::json perturbed = nlohmann::json::object();
      for (const auto& [p, metrics] : m.perturbed) perturbed[perturbation_name(p)] = metrics_json(metrics);
      nlohmann::json per_reference = nlohmann::json::array();
      for (const Metrics& metrics : m.per_reference) per_reference.push_back(metrics_json(metrics));
      modes[m.label()] = {
          {"clean", metrics_json(m.clean)},
          {"per_reference", per_reference},
          {"perturbed", perturbed},
          {"audit",
           {{"frozen", number(m.audit.frozen)},
            {"shuffled", number(m.audit.shuffled)},
            {"reversed_reference", number(m.audit.reversed_reference)},
            {"other_task", number(m.audit.other_task)}}}};
    }
    tasks.push_back({{"task", r.task},
                     {"comparator", r.comparator},
                     {"reference_clips", r.reference_clips},
                     {"references", r.references},
                     {"reference_videos", r.reference_videos},
                     {"modes", modes}});
  }
  return nlohmann::json{{"tasks", tasks}}.dump(2);
}

}  // namespace rarm::eval
