// SPDX-License-Identifier: Apache-2.0
// The seeded random source of resets and policies: std::mt19937_64 plus our own uniform and normal
// transforms, because the <random> distributions differ between standard libraries and a seed must give
// the same episode everywhere.
#pragma once

#include <cstdint>
#include <random>

namespace rarm::sim {

class Rng {
 public:
  explicit Rng(std::uint64_t seed) : engine_(seed) {}

  /// Uniform in [0, 1), from the top 53 bits of one engine output.
  double uniform();
  /// Uniform in [lo, hi).
  double uniform(double lo, double hi) { return lo + (hi - lo) * uniform(); }
  /// Standard normal (Box-Muller, one value per call).
  double normal();

 private:
  std::mt19937_64 engine_;
};

/// A seed for a second, independent stream derived from `seed` (splitmix64 of seed and `stream`), so the
/// reset and the policy noise of one episode do not share draws.
std::uint64_t derive_seed(std::uint64_t seed, std::uint64_t stream);

}  // namespace rarm::sim
