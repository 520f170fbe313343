#pragma once
/// @file
/// The obstacle map (paper section 2.4) scored against the renderer's label image: the one
/// definition behind the obstacle tests' bounds (tests/sim/obstacle_map_scene_test.cc) and the
/// metrics of `fbn run` (docs/obstacles.md, "What is measured").
///
/// Scored pixels: ground-truth depth in (0, range_m]; labelled floor, wall, or an obstacle at
/// least min_obstacle_height_m tall; not within band_px of a label boundary (a pixel whose
/// (2·band_px + 1)² neighbourhood holds another label: depth edges are ambiguous there).
/// Truth: wall or obstacle. Detected: map ≥ nav::kDefaultObstacleThreshold. Unknown (NaN) is not
/// detected: an unknown obstacle pixel is a miss, unknown floor no false alarm (the RCM lets it
/// conduct).

#include <opencv2/core.hpp>

#include "sim/scene.h"

namespace fbn::sim {

struct ObstacleScoreOptions {
  double range_m = 3.0;  ///< the range the obstacle stage is specified for
  int band_px = 2;       ///< ≥ 0; 0: every pixel
  /// Lower obstacles (the 2 cm marker) and their pixels are not scored; 0: every obstacle.
  double min_obstacle_height_m = 0.05;
};

struct ObstacleScore {
  long true_positive = 0, false_positive = 0, false_negative = 0, true_negative = 0;
  long unknown_obstacle = 0, unknown_floor = 0;  ///< of the scored pixels, NaN in the map
  /// TP / (TP + FP); NaN when nothing scored was detected.
  double precision() const;
  /// TP / (TP + FN); NaN when no scored pixel is an obstacle.
  double recall() const;
  long obstacle_pixels() const { return true_positive + false_negative; }
};

/// Scores `map` (CV_32FC1, 1 obstacle, NaN unknown) of the view whose ground truth is `labels`
/// (CV_8UC1, kLabel*) and `depth_m` (CV_32FC1), in `scene`. With `picture`, also draws the score
/// (CV_8UC3, BGR): white hit, blue miss, red false alarm, black correct floor, grey not scored.
/// Throws std::invalid_argument on mismatched sizes or types, or a label of an obstacle the
/// scene does not have.
ObstacleScore ScoreObstacleMap(const cv::Mat& map, const cv::Mat& labels, const cv::Mat& depth_m,
                               const Scene& scene, const ObstacleScoreOptions& options = {},
                               cv::Mat* picture = nullptr);

}  // namespace fbn::sim
