// SPDX-License-Identifier: Apache-2.0
#include "schedule.h"

#include <algorithm>
#include <cstdio>
#include <sstream>
#include <stdexcept>

namespace rarm::drqv2 {

double LinearSchedule::operator()(int64_t step) const {
  if (duration <= 0) return final_value;
  const double mix = std::clamp(double(step) / double(duration), 0.0, 1.0);
  return (1.0 - mix) * init + mix * final_value;
}

std::string LinearSchedule::to_string() const {
  std::ostringstream out;
  out << "linear(" << init << "," << final_value << "," << duration << ")";
  return out.str();
}

LinearSchedule LinearSchedule::parse(const std::string& text) {
  LinearSchedule schedule;
  long long duration = 0;
  char close = 0;
  if (std::sscanf(text.c_str(), "linear(%lf,%lf,%lld%c", &schedule.init, &schedule.final_value, &duration, &close) ==
          4 &&
      close == ')') {
    if (duration < 0) throw std::invalid_argument("schedule '" + text + "': the duration must be >= 0");
    schedule.duration = duration;
    return schedule;
  }
  size_t used = 0;
  try {
    schedule.init = schedule.final_value = std::stod(text, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used == 0 || used != text.size())
    throw std::invalid_argument("schedule '" + text + "': expected linear(init,final,steps) or a number");
  schedule.duration = 0;
  return schedule;
}

}  // namespace rarm::drqv2
