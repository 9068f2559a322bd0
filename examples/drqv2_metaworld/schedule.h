// SPDX-License-Identifier: Apache-2.0
// DrQ-v2's exploration schedule: the actor's noise σ as a function of the agent step.
#pragma once

#include <cstdint>
#include <string>

namespace rarm::drqv2 {

/// `linear(init,final,duration)`: init at step 0, moving in a straight line to final at `duration` and
/// staying there; a plain number is a constant.
struct LinearSchedule {
  double init = 1.0;
  double final_value = 0.1;
  int64_t duration = 500000;

  double operator()(int64_t step) const;
  std::string to_string() const;
  /// Parses "linear(1.0,0.1,500000)" or "0.2"; throws std::invalid_argument quoting the text.
  static LinearSchedule parse(const std::string& text);
};

}  // namespace rarm::drqv2
