// Per named feature of a scenario (the paper's Table I regions: a rock, a crater, a ledge),
// how a method's map scored it beside what the ground truth says is there: run.json's
// `features` (docs/outputs.md#features).
#ifndef ROVER_BENCH_SCORE_FEATURES_H_
#define ROVER_BENCH_SCORE_FEATURES_H_

#include <nlohmann/json.hpp>
#include <vector>

#include "rover/bench/report/regions.h"
#include "rover/core/raster.h"
#include "rover/sim/ground_truth.h"
#include "rover/sim/terrain.h"

namespace rover::bench {

// The named features of a terrain as regions: each feature's axis-aligned extent
// (sim::Terrain::extents(), as `rover-bench terrain` labels them), in the scenario's order.
std::vector<Region> FeatureRegions(const sim::Terrain& terrain);

// {"<name>": {"mean_score", "max_score", "known_fraction", "truth_hazard_fraction", "cells",
// "box"}, ...}. Over the cells of the raster whose centre (x, y) lies in the region's
// half-open box x_min <= x < x_max, y_min <= y < y_max (the convention of regions.h and
// `rover-bench terrain`):
// - cells: those cells (truth known or not);
// - known_fraction: the share of them whose score is not NaN (0 when cells = 0);
// - mean_score, max_score: the mean and max of the known scores (null when none is known);
// - truth_hazard_fraction: the share of the cells with known truth that are hazard
//   (truth.hazard >= 0.5; null when the truth knows none of them).
// A later region of the same name replaces an earlier one. Throws std::invalid_argument unless
// score and truth.hazard cover the same box at the same cell size.
nlohmann::json FeatureScores(const std::vector<Region>& regions, const Raster& score,
                             const sim::GroundTruth& truth);

}  // namespace rover::bench

#endif  // ROVER_BENCH_SCORE_FEATURES_H_
