// SPDX-License-Identifier: Apache-2.0
// DrQ-v2's exploration schedule and its parser.
#include <gtest/gtest.h>

#include "schedule.h"

namespace rarm::drqv2 {
namespace {

TEST(LinearSchedule, RunsFromInitToFinalThenStays) {
  const LinearSchedule schedule = LinearSchedule::parse("linear(1.0,0.1,500000)");
  EXPECT_DOUBLE_EQ(schedule(0), 1.0);
  EXPECT_NEAR(schedule(250000), 0.55, 1e-12);
  EXPECT_NEAR(schedule(500000), 0.1, 1e-12);
  EXPECT_NEAR(schedule(2000000), 0.1, 1e-12);
  EXPECT_GT(schedule(1000), schedule(2000));
}

TEST(LinearSchedule, ConstantAndErrors) {
  EXPECT_DOUBLE_EQ(LinearSchedule::parse("0.2")(12345), 0.2);
  EXPECT_THROW(LinearSchedule::parse("linear(1.0,0.1)"), std::invalid_argument);
  EXPECT_THROW(LinearSchedule::parse("fast"), std::invalid_argument);
  EXPECT_THROW(LinearSchedule::parse("0.2x"), std::invalid_argument);
  EXPECT_THROW(LinearSchedule::parse("linear(1,0.1,-5)"), std::invalid_argument);
  EXPECT_EQ(LinearSchedule::parse(LinearSchedule{1.0, 0.1, 100000}.to_string())(50000), 0.55);
}

}  // namespace
}  // namespace rarm::drqv2
