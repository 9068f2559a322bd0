// SPDX-License-Identifier: Apache-2.0
// Reward-quality metrics of `rarm eval` (../shared/design/peers.md): value-order correlation, success
// detection AUC, failure/success reward ratio.
#pragma once

#include <vector>

namespace rarm::eval {

/// Spearman rank correlation of x and y (ties get their average rank). Defined as 0 when either side is
/// constant or there are fewer than 2 points: a prediction that does not change says nothing about order.
double spearman(const std::vector<double>& x, const std::vector<double>& y);

/// Value-order correlation: Spearman correlation of `progress` with time (its index). 1 = progress rises
/// with time, −1 = it falls, 0 = unrelated or constant.
double value_order_correlation(const std::vector<double>& progress);

/// Area under the ROC curve for telling positives from negatives by score: P(pos > neg) + ½·P(pos = neg).
/// NaN when either set is empty.
double roc_auc(const std::vector<double>& positive_scores, const std::vector<double>& negative_scores);

/// mean(failure totals) / mean(success totals); NaN when the successes earned nothing (no ratio exists).
double failure_success_ratio(const std::vector<double>& failure_totals,
                             const std::vector<double>& success_totals);

/// Mean of the values, NaN for none; NaN entries are skipped (an undefined metric of one rollout does not
/// poison the mean of the others).
double mean_defined(const std::vector<double>& values);

}  // namespace rarm::eval
