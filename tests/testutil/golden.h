// SPDX-License-Identifier: Apache-2.0
// Access to the golden files of tools/gen_golden.py, and the parity check every golden test uses.
#pragma once

#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "io/safetensors.h"
#include "model/layers.h"
#include "rarm/config.h"

namespace rarm::testing {

/// The golden-test tolerance: |actual − expected| ≤ 1e-4 · max(1, |expected|) for every element.
inline constexpr float kGoldenTolerance = 1e-4f;

class Golden {
 public:
  explicit Golden(const std::string& file_name);  // under tests/data/golden/
  const io::SafetensorsFile& file() const { return file_; }
  ModelConfig config() const;
  const nlohmann::json& scenario() const { return scenario_; }
  /// A golden tensor flattened to [rows, cols] with rows = the product of all dims but the last.
  Mat tensor(const std::string& name) const;
  /// The golden tensor's first dimension.
  int64_t count(const std::string& name) const { return file_.get(name).shape.at(0); }

 private:
  io::SafetensorsFile file_;
  nlohmann::json scenario_;
};

/// Fails (naming `what`, the worst element and both values) unless actual matches expected.
::testing::AssertionResult matches_golden(const Mat& actual, const Mat& expected, const std::string& what);

}  // namespace rarm::testing
