// Run status names and ranks, T_opt and the BARN score (docs/outputs.md#outcome,
// rover/bench/score/outcome.h).
#include "rover/bench/score/outcome.h"

#include <cmath>
#include <stdexcept>

#include <gtest/gtest.h>

namespace rover::bench {
namespace {

TEST(OutcomeTest, StatusNamesRoundTripAndRankGoalBestErrorWorst) {
  const RunStatus order[] = {RunStatus::kGoal,    RunStatus::kTimeout,  RunStatus::kStuck,
                             RunStatus::kTipover, RunStatus::kDiverged, RunStatus::kError};
  const char* names[] = {"goal", "timeout", "stuck", "tipover", "diverged", "error"};
  for (int k = 0; k < 6; ++k) {
    EXPECT_EQ(RunStatusName(order[k]), names[k]);
    ASSERT_TRUE(ParseRunStatus(names[k]).has_value());
    EXPECT_EQ(*ParseRunStatus(names[k]), order[k]);
    if (k > 0) {
      EXPECT_GT(RunStatusRank(order[k]), RunStatusRank(order[k - 1]));
    }
  }
  EXPECT_FALSE(ParseRunStatus("Goal").has_value());
  EXPECT_FALSE(ParseRunStatus("").has_value());
  EXPECT_FALSE(ParseRunStatus("crashed").has_value());
}

TEST(OutcomeTest, OptimalTimeIsLengthOverMaxSpeed) {
  EXPECT_DOUBLE_EQ(OptimalTime(70.0, 3.5), 20.0);
  EXPECT_EQ(OptimalTime(0.0, 1.0), 0.0);
  EXPECT_THROW(OptimalTime(10.0, 0.0), std::invalid_argument);
  EXPECT_THROW(OptimalTime(-1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(OptimalTime(std::nan(""), 1.0), std::invalid_argument);
}

TEST(OutcomeTest, BarnScoreClipsTheTimeToTwoAndEightTimesTOpt) {
  const double t_opt = 10.0;
  // Faster than 2 T_opt counts as 2 T_opt: the best score is 1/2.
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 5.0, t_opt), 0.5);
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 20.0, t_opt), 0.5);
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 25.0, t_opt), 10.0 / 25.0);
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 40.0, t_opt), 0.25);
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 80.0, t_opt), 0.125);
  // Slower than 8 T_opt counts as 8 T_opt: the worst successful score is 1/8.
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 500.0, t_opt), 0.125);
  EXPECT_DOUBLE_EQ(BarnScore(true, 0, 33.0, 4.125), 4.125 / 33.0);
}

TEST(OutcomeTest, BarnScoreIsZeroWithoutTheGoalOrWithACollision) {
  EXPECT_EQ(BarnScore(false, 0, 30.0, 10.0), 0.0);
  EXPECT_EQ(BarnScore(true, 1, 30.0, 10.0), 0.0);
  EXPECT_EQ(BarnScore(true, 7, 30.0, 10.0), 0.0);
  EXPECT_EQ(BarnScore(false, 2, 30.0, 10.0), 0.0);
}

TEST(OutcomeTest, BarnScoreRejectsBadArguments) {
  EXPECT_THROW(BarnScore(true, 0, 30.0, 0.0), std::invalid_argument);
  EXPECT_THROW(BarnScore(true, 0, 30.0, -1.0), std::invalid_argument);
  EXPECT_THROW(BarnScore(true, 0, 30.0, INFINITY), std::invalid_argument);
  EXPECT_THROW(BarnScore(true, -1, 30.0, 10.0), std::invalid_argument);
  EXPECT_THROW(BarnScore(true, 0, std::nan(""), 10.0), std::invalid_argument);
  EXPECT_THROW(BarnScore(true, 0, -1.0, 10.0), std::invalid_argument);
}

}  // namespace
}  // namespace rover::bench
