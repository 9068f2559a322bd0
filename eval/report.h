// SPDX-License-Identifier: Apache-2.0
// `rarm eval` output: markdown tables and JSON of the benchmark results.
#pragma once

#include <string>
#include <vector>

#include "evaluation.h"

namespace rarm::eval {

/// Per reward mode: one table of the clean metrics and probes (a row per task, then the mean), and one of
/// the mean metrics under each perturbation.
std::string markdown_report(const std::vector<TaskResult>& results);

/// Everything in `results` plus the means, as indented JSON (NaN written as null).
std::string json_report(const std::vector<TaskResult>& results);

}  // namespace rarm::eval
