// SPDX-License-Identifier: Apache-2.0
// `rarm eval` output: markdown tables and JSON of the benchmark results.
#pragma once

#include <string>
#include <vector>

#include "evaluation.h"

namespace rarm::eval {

/// Per reward mode: one table of the clean metrics and probes (a row per task and comparator, then the
/// comparators' means together), and one of the means under each perturbation (the comparators of a
/// condition together).
std::string markdown_report(const std::vector<TaskResult>& results);

/// Everything in `results` plus each comparator's mean, as indented JSON (NaN written as null): one entry
/// per task and comparator, named by "task" and "comparator".
std::string json_report(const std::vector<TaskResult>& results);

}  // namespace rarm::eval
