// SPDX-License-Identifier: Apache-2.0
// TemporalOT reward baseline (Fu et al. 2024, "Robot Policy Learning with Temporal Optimal
// Transport Reward"): entropic optimal transport between a finished rollout and one
// demonstration, restricted to a diagonal band, turned into one reward per rollout frame.
#pragma once

#include <vector>

namespace rarm::drqv2 {

struct TemporalOtOptions {
  // Mask half-width k_m: rollout frame i may only be matched to demo frames j with
  // |j - round(i * (M - 1) / (N - 1))| <= band.
  int band = 10;
  // Context length k_c: the kernel uses the mean cosine distance over the diagonal run
  // (i + t, j + t), t = 0 .. context - 1, clipped to the matrices. 1 means the plain cost.
  int context = 3;
  // Entropic regularisation; the kernel is exp(-cost / epsilon).
  double epsilon = 0.01;
  // Upper bound on Sinkhorn iterations (one u update plus one v update each).
  int max_iterations = 100;
  // Stop early once the L1 error of the plan's row sums against 1/N drops below this
  // (column sums are exact after each v update). 0 runs exactly max_iterations.
  double tolerance = 1e-9;
};

struct TemporalOtResult {
  // Per-rollout-frame reward r_i = -sum_j P_ij * C_ij with the plain (not
  // context-smoothed) cosine distance C, in double precision.
  std::vector<double> rewards;
  // Dense N x M row-major plan; empty unless requested. Masked entries are exactly 0.
  std::vector<double> plan;
  int iterations = 0;              // Sinkhorn iterations actually run
  double row_marginal_error = 0.0;  // sum_i |sum_j P_ij - 1/N| at the end
};

// Features are row-major: rollout is n_rollout x dim, demo is n_demo x dim (e.g. one pooled
// feature vector per frame). Throws std::invalid_argument for bad shapes or options and for
// non-finite features (naming the side and the frame), std::runtime_error if CHOLMOD fails
// or the Sinkhorn scaling breaks down.
TemporalOtResult temporal_ot_solve(const std::vector<float>& rollout, int n_rollout,
                                   const std::vector<float>& demo, int n_demo, int dim,
                                   const TemporalOtOptions& options = {},
                                   bool want_dense_plan = false);

// The N per-frame rewards (all <= 0), as the RL replay buffer stores them.
std::vector<float> temporal_ot_rewards(const std::vector<float>& rollout, int n_rollout,
                                       const std::vector<float>& demo, int n_demo, int dim,
                                       const TemporalOtOptions& options = {});

// The transport plan as dense N x M row-major doubles (for tests and inspection).
std::vector<double> temporal_ot_plan(const std::vector<float>& rollout, int n_rollout,
                                     const std::vector<float>& demo, int n_demo, int dim,
                                     const TemporalOtOptions& options = {});

}  // namespace rarm::drqv2
