// SPDX-License-Identifier: Apache-2.0
#include "testutil/golden.h"

#include <cmath>

#include "model/weights.h"

namespace rarm::testing {

Golden::Golden(const std::string& file_name)
    : file_(io::SafetensorsFile::open(std::string(RARM_TEST_DATA_DIR) + "/golden/" + file_name)),
      scenario_(nlohmann::json::parse(file_.metadata().at("rarm.golden"))) {}

ModelConfig Golden::config() const { return read_config(file_); }

Mat Golden::tensor(const std::string& name) const {
  const io::TensorInfo& t = file_.get(name);
  const int64_t cols = t.shape.empty() ? 1 : t.shape.back();
  const std::vector<float> values = file_.to_f32(t);
  return Eigen::Map<const Mat>(values.data(), cols ? t.numel() / cols : 0, cols);
}

::testing::AssertionResult matches_golden(const Mat& actual, const Mat& expected,
                                          const std::string& what) {
  if (actual.rows() != expected.rows() || actual.cols() != expected.cols()) {
    return ::testing::AssertionFailure() << what << ": shape " << actual.rows() << "×"
                                         << actual.cols() << " vs golden " << expected.rows() << "×"
                                         << expected.cols();
  }
  double worst = 0;  // largest error relative to the allowed error
  Eigen::Index worst_r = 0, worst_c = 0;
  for (Eigen::Index r = 0; r < actual.rows(); ++r) {
    for (Eigen::Index c = 0; c < actual.cols(); ++c) {
      const double e = expected(r, c), err = std::abs(actual(r, c) - e);
      const double ratio = std::isfinite(err) ? err / (kGoldenTolerance * std::max(1.0, std::abs(e)))
                                              : INFINITY;
      if (!(ratio <= worst)) {
        worst = ratio;
        worst_r = r;
        worst_c = c;
      }
    }
  }
  if (worst <= 1.0) {
    return ::testing::AssertionSuccess() << what << ": worst error " << worst
                                         << " of the tolerance";
  }
  return ::testing::AssertionFailure()
         << what << ": element (" << worst_r << ", " << worst_c << ") is " << actual(worst_r, worst_c)
         << ", golden " << expected(worst_r, worst_c) << " (" << worst << "× the tolerance)";
}

}  // namespace rarm::testing
