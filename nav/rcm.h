#pragma once
/// @file
/// Stage 6 of the FBN pipeline, the RCM (the paper's Retinotopic Conductivity Map, section 2.5):
/// the (enlarged) obstacle map turned into the conductivity ρ ∈ (0, 1] the planners of
/// nav/planner.h work on, ≈ 0 on obstacles, ≈ 1 on free floor, "by a histogram modification
/// according to a reasonably flexible model of the world". docs/obstacles.md has the details.
///
/// World model. The image shows a flat floor, mostly empty, and obstacles on it; the
/// obstacle-likeness o of the map (nav/obstacle_map.h) is bimodal — a floor population near 0,
/// an obstacle population near 1 — and the boundary between the two lies somewhere in
/// [min_threshold, max_threshold]. Within that range the boundary τ is taken from the map's own
/// histogram of known values: Otsu's threshold (largest between-class variance of the two
/// populations; where empty bins between them make a plateau of equal maxima, its middle). Clamping
/// keeps the model flexible but not gullible: a map that shows only floor has no second population,
/// and its Otsu threshold (somewhere in the floor's noise) is lifted to min_threshold instead of
/// declaring half the floor an obstacle.
///
/// Transfer function (the histogram modification), monotone decreasing in o:
///
///     ρ(o) = clamp( ½·(1 + tanh((τ − o)/transition_width)), min_conductivity, 1 )
///
/// so ρ < kBlockedConductivity (½) exactly where o > τ, and ρ pushes both populations to the ends
/// of (0, 1]: with the defaults, o ≤ τ − 0.2 gives ρ > 0.9993 and o ≥ τ + 0.2 gives ρ < 7e-4.
///
/// Unknown pixels (NaN: no depth) conduct unknown_conductivity. The default, 0.6, follows the
/// same world model — the floor is mostly empty, so what was not seen is more likely floor than
/// obstacle — while staying below every seen floor pixel's ρ, so the current prefers floor that
/// was seen. Set it below kBlockedConductivity to make unseen space an insulator.

#include <string>

#include <opencv2/core.hpp>

namespace fbn::nav {

struct RcmOptions {
  /// The range the obstacle/floor boundary τ of obstacle-likeness may take.
  double min_threshold = 0.3;
  double max_threshold = 0.7;
  /// Bins of the histogram over [0, 1] from which τ is chosen (≥ 2).
  int histogram_bins = 100;
  /// Width of the transition of ρ around τ, in obstacle-likeness (> 0).
  double transition_width = 0.05;
  /// The least conductivity, in (0, kBlockedConductivity).
  double min_conductivity = 1e-4;
  /// Conductivity of unknown (NaN) pixels, in (0, 1].
  double unknown_conductivity = 0.6;

  /// Calls visit(key, field) for every field of `self` (an options object, const or not) in
  /// declaration order, the key being the field's name: the settings file's keys
  /// (robot/navigator/navigator_settings.h).
  template <typename Self, typename Visitor>
  static void VisitFields(Self& self, Visitor&& visit) {
    visit("min_threshold", self.min_threshold);
    visit("max_threshold", self.max_threshold);
    visit("histogram_bins", self.histogram_bins);
    visit("transition_width", self.transition_width);
    visit("min_conductivity", self.min_conductivity);
    visit("unknown_conductivity", self.unknown_conductivity);
  }

  /// Every invalid field with its value, one per line; empty when usable.
  std::string Problems() const;
  /// Throws std::invalid_argument with Problems() unless it is empty.
  void Validate() const;
};

/// τ: the obstacle/floor boundary the RCM uses for this map (Otsu on the histogram of its known
/// values over [0, 1], clamped to [min_threshold, max_threshold]; min_threshold when no value is
/// known or all are equal). Throws std::invalid_argument on an empty or mistyped map.
double RcmThreshold(const cv::Mat& obstacle_map, const RcmOptions& options = {});

/// The RCM of an obstacle map (CV_32FC1, obstacle-likeness in [0, 1], NaN unknown): CV_64FC1,
/// values in [min_conductivity, 1], the transfer function above. Throws std::invalid_argument on
/// an empty or mistyped map or bad options. Threads: rows are split over OpenCV's threads
/// (cv::parallel_for_), so any count gives the same bytes.
cv::Mat RelativeConductivityMap(const cv::Mat& obstacle_map, const RcmOptions& options = {});

}  // namespace fbn::nav
