// SPDX-License-Identifier: Apache-2.0
// Comparators named on the command line (rarm eval --baselines, rarm choose-slack --mixture).
#pragma once

#include <string>

#include "comparator.h"
#include "rarm/model.h"

namespace rarm::cli {

/// The comparator `spec` names: "pixels" (clips shaped like `model`'s), a checkpoint path (loaded at
/// `precision`), or "A+B+…", the mixture (eval/mixture_comparator.h) of such comparators with `model`'s
/// default slack. Reported as "pixels", the checkpoint's file stem, or the members' names joined by "+".
/// Throws UsageError for an empty part of a mixture, rarm::Error for a checkpoint that does not load.
eval::NamedComparator comparator_from_spec(const std::string& spec, const Model& model, Precision precision);

/// Whether `spec` names a mixture.
bool is_mixture(const std::string& spec);

/// `comparator`, calibrated with slack `slack` in `unit` whatever the scoring options say.
eval::NamedComparator with_slack(eval::NamedComparator comparator, double slack, SlackUnit unit);

}  // namespace rarm::cli
