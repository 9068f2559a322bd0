// SPDX-License-Identifier: Apache-2.0
// TemporalOT reward baseline: banded, context-smoothed cosine cost, entropic OT solved by
// Sinkhorn scaling on a CHOLMOD sparse kernel, and per-frame rewards from the plan.
#include "temporal_ot.h"

#include <suitesparse/cholmod.h>

#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <stdexcept>
#include <string>

namespace rarm::drqv2 {
namespace {

const std::string kWho = "temporal_ot: ";

// Owns one cholmod_common for the duration of a solve.
class CholmodCommon {
 public:
  CholmodCommon() {
    if (!cholmod_start(&common_)) throw std::runtime_error(kWho + "cholmod_start failed");
  }
  ~CholmodCommon() { cholmod_finish(&common_); }
  CholmodCommon(const CholmodCommon&) = delete;
  CholmodCommon& operator=(const CholmodCommon&) = delete;
  cholmod_common* get() { return &common_; }

 private:
  cholmod_common common_{};
};

struct SparseDeleter {
  cholmod_common* common;
  void operator()(cholmod_sparse* matrix) const { cholmod_free_sparse(&matrix, common); }
};
struct DenseDeleter {
  cholmod_common* common;
  void operator()(cholmod_dense* matrix) const { cholmod_free_dense(&matrix, common); }
};
using SparsePtr = std::unique_ptr<cholmod_sparse, SparseDeleter>;
using DensePtr = std::unique_ptr<cholmod_dense, DenseDeleter>;

DensePtr make_column(std::size_t rows, CholmodCommon& common) {
  DensePtr column(cholmod_zeros(rows, 1, CHOLMOD_REAL, common.get()), DenseDeleter{common.get()});
  if (!column) throw std::runtime_error(kWho + "cholmod_zeros failed for " + std::to_string(rows) + " rows");
  return column;
}

double* entries(cholmod_dense* column) { return static_cast<double*>(column->x); }

void validate_shape(const std::vector<float>& features, int frames, int dim, const char* side,
                    const char* count_name) {
  if (frames < 1) {
    throw std::invalid_argument(kWho + count_name + " must be >= 1 (got " + std::to_string(frames) + ")");
  }
  const std::size_t expected = static_cast<std::size_t>(frames) * static_cast<std::size_t>(dim);
  if (features.size() != expected) {
    throw std::invalid_argument(kWho + side + " has " + std::to_string(features.size()) + " floats but " +
                                count_name + " * dim = " + std::to_string(frames) + " * " +
                                std::to_string(dim) + " = " + std::to_string(expected));
  }
}

void validate_options(const TemporalOtOptions& options) {
  if (options.band < 0) {
    throw std::invalid_argument(kWho + "band must be >= 0 (got " + std::to_string(options.band) + ")");
  }
  if (options.context < 1) {
    throw std::invalid_argument(kWho + "context must be >= 1 (got " + std::to_string(options.context) + ")");
  }
  if (!(options.epsilon > 0.0) || !std::isfinite(options.epsilon)) {
    throw std::invalid_argument(kWho + "epsilon must be finite and > 0 (got " + std::to_string(options.epsilon) +
                                ")");
  }
  if (options.max_iterations < 1) {
    throw std::invalid_argument(kWho + "max_iterations must be >= 1 (got " +
                                std::to_string(options.max_iterations) + ")");
  }
  if (!(options.tolerance >= 0.0)) {
    throw std::invalid_argument(kWho + "tolerance must be >= 0 (got " + std::to_string(options.tolerance) + ")");
  }
}

// Unit-length copies of each frame, so a cosine is a plain dot product. A zero frame stays
// zero, which makes its cosine 0 (cost 1) instead of 0/0.
std::vector<double> unit_frames(const std::vector<float>& features, int frames, int dim, const char* side) {
  std::vector<double> unit(features.size());
  for (int frame = 0; frame < frames; ++frame) {
    const std::size_t base = static_cast<std::size_t>(frame) * static_cast<std::size_t>(dim);
    double squared_norm = 0.0;
    for (int k = 0; k < dim; ++k) {
      const float value = features[base + k];
      if (!std::isfinite(value)) {
        throw std::invalid_argument(kWho + side + " frame " + std::to_string(frame) +
                                    " has a non-finite feature at index " + std::to_string(k));
      }
      squared_norm += static_cast<double>(value) * value;  // double: float squares cannot overflow
    }
    const double scale = squared_norm > 0.0 ? 1.0 / std::sqrt(squared_norm) : 0.0;
    for (int k = 0; k < dim; ++k) unit[base + k] = features[base + k] * scale;
  }
  return unit;
}

// Cosine distance 1 - cos(x_i, y_j), clamped to [0, 2] against rounding.
class CosineDistance {
 public:
  CosineDistance(const std::vector<double>& rollout_unit, const std::vector<double>& demo_unit, int dim)
      : rollout_unit_(rollout_unit), demo_unit_(demo_unit), dim_(dim) {}

  double operator()(int i, int j) const {
    const double* x = rollout_unit_.data() + static_cast<std::size_t>(i) * dim_;
    const double* y = demo_unit_.data() + static_cast<std::size_t>(j) * dim_;
    double cosine = 0.0;
    for (int k = 0; k < dim_; ++k) cosine += x[k] * y[k];
    return 1.0 - std::clamp(cosine, -1.0, 1.0);
  }

 private:
  const std::vector<double>& rollout_unit_;
  const std::vector<double>& demo_unit_;
  int dim_;
};

// Demo frame that rollout frame i is aligned with under a uniform time warp:
// round(i * (M - 1) / (N - 1)), half up, in integers so it cannot be off by rounding.
int band_centre(int i, int n_rollout, int n_demo) {
  if (n_rollout == 1) return 0;
  const std::int64_t numerator = 2 * static_cast<std::int64_t>(i) * (n_demo - 1) + (n_rollout - 1);
  return static_cast<int>(numerator / (2 * static_cast<std::int64_t>(n_rollout - 1)));
}

// The plan on the band, in the kernel's compressed-column layout.
struct BandedPlan {
  std::vector<int> column_start;  // M + 1 offsets into the per-entry arrays
  std::vector<int> row_of_entry;
  std::vector<double> plan_value;
  std::vector<double> plain_cost;
  int iterations = 0;
  double row_marginal_error = 0.0;
};

BandedPlan solve_banded(const std::vector<float>& rollout, int n_rollout, const std::vector<float>& demo,
                        int n_demo, int dim, const TemporalOtOptions& options) {
  if (dim < 1) throw std::invalid_argument(kWho + "dim must be >= 1 (got " + std::to_string(dim) + ")");
  validate_shape(rollout, n_rollout, dim, "rollout", "n_rollout");
  validate_shape(demo, n_demo, dim, "demo", "n_demo");
  validate_options(options);

  const std::vector<double> rollout_unit = unit_frames(rollout, n_rollout, dim, "rollout");
  const std::vector<double> demo_unit = unit_frames(demo, n_demo, dim, "demo");
  const CosineDistance cost(rollout_unit, demo_unit, dim);

  // Each row's kept demo range [first, last]; never empty, since the centre is in range.
  std::vector<int> first_kept(n_rollout), last_kept(n_rollout);
  std::vector<std::size_t> column_count(n_demo, 0);
  std::size_t kept_total = 0;
  for (int i = 0; i < n_rollout; ++i) {
    const int centre = band_centre(i, n_rollout, n_demo);
    first_kept[i] = std::max(0, centre - options.band);  // centre >= 0, so no overflow
    // 64-bit sum: centre + band can pass INT_MAX for a huge band.
    last_kept[i] = static_cast<int>(
        std::min<std::int64_t>(n_demo - 1, static_cast<std::int64_t>(centre) + options.band));
    for (int j = first_kept[i]; j <= last_kept[i]; ++j) ++column_count[j];
    kept_total += static_cast<std::size_t>(last_kept[i] - first_kept[i] + 1);
  }
  if (kept_total > static_cast<std::size_t>(std::numeric_limits<int>::max())) {
    throw std::invalid_argument(kWho + "band keeps " + std::to_string(kept_total) +
                                " entries, more than CHOLMOD's int index allows");
  }

  BandedPlan banded;
  banded.column_start.assign(n_demo + 1, 0);
  for (int j = 0; j < n_demo; ++j) {
    banded.column_start[j + 1] = banded.column_start[j] + static_cast<int>(column_count[j]);
  }
  banded.row_of_entry.resize(kept_total);
  banded.plain_cost.resize(kept_total);
  std::vector<double> smoothed_cost(kept_total);
  std::vector<double> row_min_cost(n_rollout, std::numeric_limits<double>::infinity());

  // Visiting rows in order fills every column with increasing row indices (sorted CSC).
  std::vector<int> next_slot(banded.column_start.begin(), banded.column_start.end() - 1);
  for (int i = 0; i < n_rollout; ++i) {
    for (int j = first_kept[i]; j <= last_kept[i]; ++j) {
      const int slot = next_slot[j]++;
      const double plain = cost(i, j);
      // Context-aware cost: mean along the diagonal run starting at (i, j), clipped at the end.
      const int run = std::min({options.context, n_rollout - i, n_demo - j});
      double run_sum = plain;
      for (int t = 1; t < run; ++t) run_sum += cost(i + t, j + t);
      banded.row_of_entry[slot] = i;
      banded.plain_cost[slot] = plain;
      smoothed_cost[slot] = run_sum / run;
      row_min_cost[i] = std::min(row_min_cost[i], smoothed_cost[slot]);
    }
  }

  CholmodCommon common;
  SparsePtr kernel(cholmod_allocate_sparse(n_rollout, n_demo, kept_total, /*sorted=*/1, /*packed=*/1,
                                           /*stype=*/0, CHOLMOD_REAL, common.get()),
                   SparseDeleter{common.get()});
  if (!kernel) throw std::runtime_error(kWho + "cholmod_allocate_sparse failed");
  int* kernel_column_start = static_cast<int*>(kernel->p);
  int* kernel_row = static_cast<int*>(kernel->i);
  double* kernel_value = static_cast<double*>(kernel->x);
  std::copy(banded.column_start.begin(), banded.column_start.end(), kernel_column_start);
  std::copy(banded.row_of_entry.begin(), banded.row_of_entry.end(), kernel_row);
  // Shifting each row by its minimum cost scales K's rows, which the u scaling absorbs, so the
  // plan is unchanged; it keeps every row's largest entry at 1 so epsilon = 0.01 cannot underflow.
  for (std::size_t e = 0; e < kept_total; ++e) {
    const int i = banded.row_of_entry[e];
    kernel_value[e] = std::exp(-(smoothed_cost[e] - row_min_cost[i]) / options.epsilon);
  }

  DensePtr u = make_column(n_rollout, common);
  DensePtr v = make_column(n_demo, common);
  DensePtr kernel_times_v = make_column(n_rollout, common);
  DensePtr kernel_t_times_u = make_column(n_demo, common);
  double* u_values = entries(u.get());
  double* v_values = entries(v.get());
  double* kv_values = entries(kernel_times_v.get());
  double* ktu_values = entries(kernel_t_times_u.get());
  double one[2] = {1.0, 0.0};
  double zero[2] = {0.0, 0.0};
  auto multiply = [&](int transpose, cholmod_dense* in, cholmod_dense* out) {
    if (!cholmod_sdmult(kernel.get(), transpose, one, zero, in, out, common.get())) {
      throw std::runtime_error(kWho + "cholmod_sdmult failed (status " + std::to_string(common.get()->status) + ")");
    }
  };

  const double row_mass = 1.0 / n_rollout;
  const double column_mass = 1.0 / n_demo;
  std::fill(v_values, v_values + n_demo, 1.0);
  multiply(0, v.get(), kernel_times_v.get());
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    for (int i = 0; i < n_rollout; ++i) {
      if (!(kv_values[i] > 0.0) || !std::isfinite(kv_values[i])) {
        throw std::runtime_error(kWho + "Sinkhorn broke down at rollout frame " + std::to_string(i) +
                                 " (K v = " + std::to_string(kv_values[i]) + ")");
      }
      u_values[i] = row_mass / kv_values[i];
    }
    multiply(1, u.get(), kernel_t_times_u.get());
    for (int j = 0; j < n_demo; ++j) {
      // A demo frame outside every row's band can carry no mass; leave it at 0, not 1/0.
      if (banded.column_start[j + 1] == banded.column_start[j]) {
        v_values[j] = 0.0;
        continue;
      }
      if (!(ktu_values[j] > 0.0) || !std::isfinite(ktu_values[j])) {
        throw std::runtime_error(kWho + "Sinkhorn broke down at demo frame " + std::to_string(j) +
                                 " (K^T u = " + std::to_string(ktu_values[j]) + ")");
      }
      v_values[j] = column_mass / ktu_values[j];
    }
    multiply(0, v.get(), kernel_times_v.get());
    // Column sums are exact right after the v update; the row sums measure convergence.
    double error = 0.0;
    for (int i = 0; i < n_rollout; ++i) error += std::abs(u_values[i] * kv_values[i] - row_mass);
    banded.iterations = iteration;
    banded.row_marginal_error = error;
    if (error < options.tolerance) break;
  }

  banded.plan_value.resize(kept_total);
  for (int j = 0; j < n_demo; ++j) {
    for (int e = banded.column_start[j]; e < banded.column_start[j + 1]; ++e) {
      banded.plan_value[e] = u_values[banded.row_of_entry[e]] * kernel_value[e] * v_values[j];
    }
  }
  return banded;
}

}  // namespace

TemporalOtResult temporal_ot_solve(const std::vector<float>& rollout, int n_rollout, const std::vector<float>& demo,
                                   int n_demo, int dim, const TemporalOtOptions& options, bool want_dense_plan) {
  const BandedPlan banded = solve_banded(rollout, n_rollout, demo, n_demo, dim, options);
  TemporalOtResult result;
  result.iterations = banded.iterations;
  result.row_marginal_error = banded.row_marginal_error;
  result.rewards.assign(n_rollout, 0.0);
  if (want_dense_plan) result.plan.assign(static_cast<std::size_t>(n_rollout) * n_demo, 0.0);
  for (int j = 0; j < n_demo; ++j) {
    for (int e = banded.column_start[j]; e < banded.column_start[j + 1]; ++e) {
      const int i = banded.row_of_entry[e];
      result.rewards[i] -= banded.plan_value[e] * banded.plain_cost[e];
      if (want_dense_plan) result.plan[static_cast<std::size_t>(i) * n_demo + j] = banded.plan_value[e];
    }
  }
  return result;
}

std::vector<float> temporal_ot_rewards(const std::vector<float>& rollout, int n_rollout,
                                       const std::vector<float>& demo, int n_demo, int dim,
                                       const TemporalOtOptions& options) {
  const TemporalOtResult result = temporal_ot_solve(rollout, n_rollout, demo, n_demo, dim, options);
  return std::vector<float>(result.rewards.begin(), result.rewards.end());
}

std::vector<double> temporal_ot_plan(const std::vector<float>& rollout, int n_rollout,
                                     const std::vector<float>& demo, int n_demo, int dim,
                                     const TemporalOtOptions& options) {
  return temporal_ot_solve(rollout, n_rollout, demo, n_demo, dim, options, /*want_dense_plan=*/true).plan;
}

}  // namespace rarm::drqv2
