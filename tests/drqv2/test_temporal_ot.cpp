// SPDX-License-Identifier: Apache-2.0
// Tests for the TemporalOT reward baseline: agreement with a dense plain-loop Sinkhorn,
// marginals, the band mask, reward sign and ordering, and input validation.
#include "temporal_ot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <functional>
#include <limits>
#include <random>
#include <string>
#include <vector>

namespace rarm::drqv2 {
namespace {

std::vector<float> random_features(int frames, int dim, unsigned seed) {
  std::mt19937 generator(seed);
  std::normal_distribution<float> normal(0.0f, 1.0f);
  std::vector<float> features(static_cast<std::size_t>(frames) * dim);
  for (float& value : features) value = normal(generator);
  return features;
}

bool kept_by_band(int i, int j, int n, int m, int band) {
  const long centre = n == 1 ? 0 : std::lround(static_cast<double>(i) * (m - 1) / (n - 1));
  return std::labs(j - centre) <= band;
}

struct DenseReference {
  std::vector<double> plan;
  std::vector<double> rewards;
  int iterations = 0;
};

// Independent dense version of the same algorithm: no row shift, no sparse storage, the
// cosine as dot / (|x| |y|), the same stopping rule.
DenseReference dense_reference(const std::vector<float>& x, int n, const std::vector<float>& y, int m, int dim,
                               const TemporalOtOptions& options) {
  auto cosine_distance = [&](int i, int j) {
    double dot = 0.0, xx = 0.0, yy = 0.0;
    for (int k = 0; k < dim; ++k) {
      const double a = x[i * dim + k], b = y[j * dim + k];
      dot += a * b;
      xx += a * a;
      yy += b * b;
    }
    const double cosine = (xx == 0.0 || yy == 0.0) ? 0.0 : dot / std::sqrt(xx * yy);
    return 1.0 - cosine;
  };
  std::vector<double> cost(n * m), kernel(n * m, 0.0);
  std::vector<bool> column_used(m, false);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      cost[i * m + j] = cosine_distance(i, j);
      if (!kept_by_band(i, j, n, m, options.band)) continue;
      double sum = 0.0;
      int count = 0;
      for (int t = 0; t < options.context && i + t < n && j + t < m; ++t, ++count) sum += cosine_distance(i + t, j + t);
      kernel[i * m + j] = std::exp(-(sum / count) / options.epsilon);
      column_used[j] = true;
    }
  }
  std::vector<double> u(n, 0.0), v(m, 1.0), kv(n, 0.0);
  auto update_kv = [&] {
    for (int i = 0; i < n; ++i) {
      kv[i] = 0.0;
      for (int j = 0; j < m; ++j) kv[i] += kernel[i * m + j] * v[j];
    }
  };
  DenseReference reference;
  update_kv();
  for (int iteration = 1; iteration <= options.max_iterations; ++iteration) {
    for (int i = 0; i < n; ++i) u[i] = (1.0 / n) / kv[i];
    for (int j = 0; j < m; ++j) {
      double ktu = 0.0;
      for (int i = 0; i < n; ++i) ktu += kernel[i * m + j] * u[i];
      v[j] = column_used[j] ? (1.0 / m) / ktu : 0.0;
    }
    update_kv();
    double error = 0.0;
    for (int i = 0; i < n; ++i) error += std::abs(u[i] * kv[i] - 1.0 / n);
    reference.iterations = iteration;
    if (error < options.tolerance) break;
  }
  reference.plan.assign(n * m, 0.0);
  reference.rewards.assign(n, 0.0);
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      reference.plan[i * m + j] = u[i] * kernel[i * m + j] * v[j];
      reference.rewards[i] -= reference.plan[i * m + j] * cost[i * m + j];
    }
  }
  return reference;
}

void expect_close(double actual, double expected, const std::string& what) {
  EXPECT_LE(std::abs(actual - expected), 1e-12 + 1e-9 * std::abs(expected))
      << what << ": actual " << actual << " expected " << expected;
}

std::string invalid_argument_message(const std::function<void()>& call) {
  try {
    call();
  } catch (const std::invalid_argument& error) {
    return error.what();
  }
  return "<no std::invalid_argument thrown>";
}

struct ReferenceCase {
  int n, m, dim, band, context;
  double tolerance;
};

TEST(TemporalOt, MatchesDenseReference) {
  const ReferenceCase cases[] = {
      {7, 5, 4, 10, 3, 0.0},   // the brief's case: band covers everything, default context
      {7, 5, 4, 1, 3, 0.0},    // narrow band
      {7, 5, 4, 2, 1, 0.0},    // plain cost
      {5, 9, 3, 1, 2, 0.0},    // more demo frames than rollout frames
      {4, 12, 3, 0, 3, 0.0},   // band 0: most demo frames are in no row's band
      {11, 6, 5, 2, 4, 1e-9},  // early stopping on the marginal error
      {1, 6, 4, 2, 3, 0.0},    // single rollout frame: centre 0
  };
  unsigned seed = 1234;
  for (const ReferenceCase& c : cases) {
    SCOPED_TRACE("N=" + std::to_string(c.n) + " M=" + std::to_string(c.m) + " band=" + std::to_string(c.band) +
                 " context=" + std::to_string(c.context));
    const std::vector<float> rollout = random_features(c.n, c.dim, seed++);
    const std::vector<float> demo = random_features(c.m, c.dim, seed++);
    TemporalOtOptions options;
    options.band = c.band;
    options.context = c.context;
    options.tolerance = c.tolerance;
    const DenseReference reference = dense_reference(rollout, c.n, demo, c.m, c.dim, options);
    const TemporalOtResult result = temporal_ot_solve(rollout, c.n, demo, c.m, c.dim, options, true);

    EXPECT_EQ(result.iterations, reference.iterations);
    ASSERT_EQ(result.plan.size(), reference.plan.size());
    for (std::size_t e = 0; e < reference.plan.size(); ++e) {
      expect_close(result.plan[e], reference.plan[e], "plan entry " + std::to_string(e));
    }
    ASSERT_EQ(result.rewards.size(), reference.rewards.size());
    const std::vector<float> rewards = temporal_ot_rewards(rollout, c.n, demo, c.m, c.dim, options);
    ASSERT_EQ(rewards.size(), reference.rewards.size());
    for (int i = 0; i < c.n; ++i) {
      expect_close(result.rewards[i], reference.rewards[i], "reward " + std::to_string(i));
      EXPECT_EQ(rewards[i], static_cast<float>(result.rewards[i]));
    }
    EXPECT_EQ(temporal_ot_plan(rollout, c.n, demo, c.m, c.dim, options), result.plan);
  }
}

TEST(TemporalOt, ContextChangesThePlan) {
  const std::vector<float> rollout = random_features(7, 4, 5);
  const std::vector<float> demo = random_features(5, 4, 6);
  TemporalOtOptions plain;
  plain.context = 1;
  const std::vector<double> smoothed_plan = temporal_ot_plan(rollout, 7, demo, 5, 4);
  const std::vector<double> plain_plan = temporal_ot_plan(rollout, 7, demo, 5, 4, plain);
  double difference = 0.0;
  for (std::size_t e = 0; e < plain_plan.size(); ++e) difference += std::abs(smoothed_plan[e] - plain_plan[e]);
  EXPECT_GT(difference, 1e-3);
}

void expect_marginals(const std::vector<double>& plan, int n, int m, double tolerance) {
  for (int i = 0; i < n; ++i) {
    double row_sum = 0.0;
    for (int j = 0; j < m; ++j) row_sum += plan[i * m + j];
    EXPECT_NEAR(row_sum, 1.0 / n, tolerance) << "row " << i;
  }
  for (int j = 0; j < m; ++j) {
    double column_sum = 0.0;
    for (int i = 0; i < n; ++i) column_sum += plan[i * m + j];
    EXPECT_NEAR(column_sum, 1.0 / m, tolerance) << "column " << j;
  }
}

TEST(TemporalOt, MarginalsHoldWhenTheBandAllowsThem) {
  {
    SCOPED_TRACE("band covers everything");
    const int n = 12, m = 9, dim = 6;
    TemporalOtOptions options;
    options.band = 100;
    options.max_iterations = 5000;
    const TemporalOtResult result =
        temporal_ot_solve(random_features(n, dim, 21), n, random_features(m, dim, 22), m, dim, options, true);
    EXPECT_LT(result.iterations, options.max_iterations);
    EXPECT_LT(result.row_marginal_error, options.tolerance);
    expect_marginals(result.plan, n, m, 1e-6);
  }
  {
    SCOPED_TRACE("narrow band, equal lengths (the diagonal is feasible)");
    const int n = 30, m = 30, dim = 6;
    TemporalOtOptions options;
    options.band = 3;
    // Sinkhorn on a narrow band converges slowly at epsilon = 0.01 (row error ~1e-5 after
    // 5e4 iterations), so this case uses a softer kernel.
    options.epsilon = 0.05;
    options.max_iterations = 5000;
    const TemporalOtResult result =
        temporal_ot_solve(random_features(n, dim, 23), n, random_features(m, dim, 24), m, dim, options, true);
    EXPECT_LT(result.row_marginal_error, options.tolerance);
    expect_marginals(result.plan, n, m, 1e-6);
  }
}

TEST(TemporalOt, MaskedEntriesAreExactlyZeroAndKeptOnesPositive) {
  const int n = 20, m = 13, dim = 5, band = 2;
  TemporalOtOptions options;
  options.band = band;
  const std::vector<double> plan =
      temporal_ot_plan(random_features(n, dim, 31), n, random_features(m, dim, 32), m, dim, options);
  ASSERT_EQ(plan.size(), static_cast<std::size_t>(n * m));
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < m; ++j) {
      if (kept_by_band(i, j, n, m, band)) {
        EXPECT_GT(plan[i * m + j], 0.0) << "kept entry (" << i << ", " << j << ")";
      } else {
        EXPECT_EQ(plan[i * m + j], 0.0) << "masked entry (" << i << ", " << j << ")";
      }
    }
  }
}

TEST(TemporalOt, TinyEpsilonDoesNotUnderflow) {
  // Every rollout frame points opposite to one shared direction that every demo frame
  // follows, so cos = -1 and every cost is 2: an unshifted kernel exp(-2 / 1e-3) would be 0.
  const int n = 8, m = 6, dim = 4;
  const std::vector<float> shared = random_features(1, dim, 42);
  std::vector<float> same_demo(m * dim), opposite_rollout(n * dim);
  for (int j = 0; j < m; ++j) {
    for (int k = 0; k < dim; ++k) same_demo[j * dim + k] = shared[k] * (j + 1);
  }
  for (int i = 0; i < n; ++i) {
    for (int k = 0; k < dim; ++k) opposite_rollout[i * dim + k] = -shared[k] * (i + 1);
  }
  TemporalOtOptions options;
  options.epsilon = 1e-3;
  options.band = 100;
  const TemporalOtResult result = temporal_ot_solve(opposite_rollout, n, same_demo, m, dim, options, true);
  expect_marginals(result.plan, n, m, 1e-9);
  for (int i = 0; i < n; ++i) EXPECT_NEAR(result.rewards[i], -2.0 / n, 1e-9) << "frame " << i;
}

TEST(TemporalOt, MatchingRolloutBeatsReversedRollout) {
  const int frames = 25, dim = 8;
  const std::vector<float> demo = random_features(frames, dim, 51);
  std::vector<float> reversed(demo.size());
  for (int i = 0; i < frames; ++i) {
    for (int k = 0; k < dim; ++k) reversed[i * dim + k] = demo[(frames - 1 - i) * dim + k];
  }
  double matching_total = 0.0, reversed_total = 0.0;
  for (float r : temporal_ot_rewards(demo, frames, demo, frames, dim)) matching_total += r;
  for (float r : temporal_ot_rewards(reversed, frames, demo, frames, dim)) reversed_total += r;
  EXPECT_GT(matching_total, reversed_total + 0.1);
  EXPECT_GT(matching_total, -0.1);  // the plan is close to the zero-cost diagonal
}

TEST(TemporalOt, RewardsAreNonPositiveAndFinite) {
  const int n = 15, m = 10, dim = 6;
  std::vector<float> rollout = random_features(n, dim, 61);
  std::vector<float> demo = random_features(m, dim, 62);
  // A zero frame on each side: its cosine is 0 (cost 1), not NaN.
  for (int k = 0; k < dim; ++k) rollout[4 * dim + k] = 0.0f;
  for (int k = 0; k < dim; ++k) demo[7 * dim + k] = 0.0f;
  for (const int band : {0, 2, 10}) {
    TemporalOtOptions options;
    options.band = band;
    const std::vector<float> rewards = temporal_ot_rewards(rollout, n, demo, m, dim, options);
    ASSERT_EQ(rewards.size(), static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      EXPECT_TRUE(std::isfinite(rewards[i])) << "band " << band << " frame " << i;
      EXPECT_LE(rewards[i], 0.0f) << "band " << band << " frame " << i;
    }
  }
  // The zero rollout frame costs exactly 1 against every demo frame, so its reward is -row sum.
  TemporalOtOptions converged;
  converged.max_iterations = 5000;
  const TemporalOtResult result = temporal_ot_solve(rollout, n, demo, m, dim, converged);
  EXPECT_LT(result.row_marginal_error, converged.tolerance);
  EXPECT_NEAR(result.rewards[4], -1.0 / n, 1e-9);
}

TEST(TemporalOt, RejectsBadInputs) {
  const int n = 4, m = 3, dim = 2;
  const std::vector<float> rollout = random_features(n, dim, 71);
  const std::vector<float> demo = random_features(m, dim, 72);
  auto message_for = [&](const std::vector<float>& x, int nx, const std::vector<float>& y, int ny, int d,
                         const TemporalOtOptions& options) {
    return invalid_argument_message([&] { temporal_ot_rewards(x, nx, y, ny, d, options); });
  };
  auto expect_mentions = [](const std::string& message, const std::string& needle) {
    EXPECT_NE(message.find(needle), std::string::npos) << "message \"" << message << "\" lacks \"" << needle << "\"";
  };
  const TemporalOtOptions defaults;

  expect_mentions(message_for(std::vector<float>(7), n, demo, m, dim, defaults), "rollout has 7 floats");
  expect_mentions(message_for(std::vector<float>(7), n, demo, m, dim, defaults), "n_rollout * dim = 4 * 2 = 8");
  expect_mentions(message_for(rollout, n, std::vector<float>(9), m, dim, defaults), "demo has 9 floats");
  expect_mentions(message_for(rollout, 0, demo, m, dim, defaults), "n_rollout must be >= 1 (got 0)");
  expect_mentions(message_for(rollout, n, demo, -1, dim, defaults), "n_demo must be >= 1 (got -1)");
  expect_mentions(message_for(rollout, n, demo, m, 0, defaults), "dim must be >= 1 (got 0)");
  expect_mentions(message_for(std::vector<float>(), 0, demo, m, dim, defaults), "n_rollout");

  TemporalOtOptions options;
  options.band = -1;
  expect_mentions(message_for(rollout, n, demo, m, dim, options), "band must be >= 0 (got -1)");
  options = {};
  options.context = 0;
  expect_mentions(message_for(rollout, n, demo, m, dim, options), "context must be >= 1 (got 0)");
  for (const double epsilon : {0.0, -0.5, std::numeric_limits<double>::quiet_NaN()}) {
    options = {};
    options.epsilon = epsilon;
    expect_mentions(message_for(rollout, n, demo, m, dim, options), "epsilon must be finite and > 0");
  }
  options = {};
  options.max_iterations = 0;
  expect_mentions(message_for(rollout, n, demo, m, dim, options), "max_iterations must be >= 1");

  std::vector<float> bad_rollout = rollout;
  bad_rollout[3 * dim + 1] = std::numeric_limits<float>::quiet_NaN();
  expect_mentions(message_for(bad_rollout, n, demo, m, dim, defaults), "rollout frame 3");
  std::vector<float> bad_demo = demo;
  bad_demo[2 * dim] = std::numeric_limits<float>::infinity();
  expect_mentions(message_for(rollout, n, bad_demo, m, dim, defaults), "demo frame 2");
  EXPECT_THROW(temporal_ot_plan(bad_rollout, n, demo, m, dim), std::invalid_argument);
}

}  // namespace
}  // namespace rarm::drqv2
