// How a closed-loop run ended and its BARN-style score (docs/outputs.md#outcome, run.json
// `outcome`).
#ifndef ROVER_BENCH_SCORE_OUTCOME_H_
#define ROVER_BENCH_SCORE_OUTCOME_H_

#include <optional>
#include <string>
#include <string_view>

namespace rover::bench {

// The end of a run, best first: the goal was reached; the timeout passed; the rover stopped
// making progress; it exceeded its roll/pitch limits; the simulation became numerically invalid.
// kError: MuJoCo raised an error (sim::MujocoError) and the run could not go on.
enum class RunStatus { kGoal, kTimeout, kStuck, kTipover, kDiverged, kError };

// "goal", "timeout", "stuck", "tipover", "diverged", "error".
std::string_view RunStatusName(RunStatus status);
// The inverse of RunStatusName; nullopt for any other string.
std::optional<RunStatus> ParseRunStatus(std::string_view name);
// 0 for kGoal (best) up to 5 for kError (worst): a larger rank is a worse run.
int RunStatusRank(RunStatus status);

// T_opt, s: the straight-line length of the mission (start -> waypoint 1 -> ... -> last
// waypoint, m) over the rover's max speed (m/s). Throws std::invalid_argument unless
// length_m >= 0 and max_speed > 0, both finite.
double OptimalTime(double length_m, double max_speed);

// The BARN score (docs/algorithms.md §13): (reached_goal and collisions == 0) * T_opt /
// clip(time_s, 2 T_opt, 8 T_opt), in [0, 0.5]; 0 if the goal was not reached or there was any
// collision.
// Throws std::invalid_argument if t_opt is not > 0 and finite, collisions < 0, or time_s is NaN
// or negative.
double BarnScore(bool reached_goal, int collisions, double time_s, double t_opt);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_OUTCOME_H_
