#include "nav/rcm.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include <opencv2/core/utility.hpp>

#include "nav/planner.h"

namespace fbn::nav {
namespace {

/// Between-class variances this close (relative) count as one plateau.
constexpr double kPlateauRelTol = 1e-9;

void CheckMap(const cv::Mat& map, const char* function) {
  if (map.empty() || map.type() != CV_32FC1) {
    throw std::invalid_argument(std::string(function) +
                                ": the obstacle map must be a non-empty CV_32FC1 image");
  }
}

}  // namespace

std::string RcmOptions::Problems() const {
  std::ostringstream out;
  if (!(min_threshold >= 0.0 && min_threshold <= max_threshold && max_threshold <= 1.0)) {
    out << "thresholds must satisfy 0 <= min_threshold <= max_threshold <= 1, are " << min_threshold
        << " and " << max_threshold << "\n";
  }
  if (histogram_bins < 2) out << "histogram_bins must be >= 2, is " << histogram_bins << "\n";
  if (!std::isfinite(transition_width) || !(transition_width > 0.0)) {
    out << "transition_width must be finite and > 0, is " << transition_width << "\n";
  }
  if (!(min_conductivity > 0.0 && min_conductivity < kBlockedConductivity)) {
    out << "min_conductivity must be in (0, " << kBlockedConductivity << "), is "
        << min_conductivity << "\n";
  }
  if (!(unknown_conductivity > 0.0 && unknown_conductivity <= 1.0)) {
    out << "unknown_conductivity must be in (0, 1], is " << unknown_conductivity << "\n";
  }
  return out.str();
}

void RcmOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad RcmOptions:\n" + problems);
}

double RcmThreshold(const cv::Mat& obstacle_map, const RcmOptions& options) {
  options.Validate();
  CheckMap(obstacle_map, "RcmThreshold");
  const int bins = options.histogram_bins;
  std::vector<double> count(bins, 0.0);
  for (int l = 0; l < obstacle_map.rows; ++l) {
    const float* row = obstacle_map.ptr<float>(l);
    for (int k = 0; k < obstacle_map.cols; ++k) {
      if (std::isnan(row[k])) continue;
      const double o = std::clamp(static_cast<double>(row[k]), 0.0, 1.0);
      ++count[std::min(bins - 1, static_cast<int>(o * bins))];
    }
  }
  double total = 0.0, total_moment = 0.0;
  for (int b = 0; b < bins; ++b) {
    total += count[b];
    total_moment += count[b] * (b + 0.5);
  }
  // Otsu: the split after bin t maximising w₀·w₁·(μ₀ − μ₁)². Empty bins between the populations
  // give a plateau of equal maxima; its middle is taken, half-way between the populations.
  double best_variance = 0.0;
  int first_best = -1, last_best = -1;
  bool on_plateau = false;
  double w0 = 0.0, moment0 = 0.0;
  for (int t = 0; t + 1 < bins; ++t) {
    w0 += count[t];
    moment0 += count[t] * (t + 0.5);
    const double w1 = total - w0;
    if (w0 == 0.0 || w1 == 0.0) continue;
    const double mu0 = moment0 / w0, mu1 = (total_moment - moment0) / w1;
    const double variance = w0 * w1 * (mu0 - mu1) * (mu0 - mu1);
    if (variance > best_variance * (1.0 + kPlateauRelTol)) {
      best_variance = variance;
      first_best = last_best = t;
      on_plateau = true;
    } else if (on_plateau && variance >= best_variance * (1.0 - kPlateauRelTol)) {
      last_best = t;
    } else {
      on_plateau = false;
    }
  }
  const double tau =
      first_best < 0 ? options.min_threshold : 0.5 * (first_best + last_best + 2) / bins;
  return std::clamp(tau, options.min_threshold, options.max_threshold);
}

cv::Mat RelativeConductivityMap(const cv::Mat& obstacle_map, const RcmOptions& options) {
  const double tau = RcmThreshold(obstacle_map, options);
  cv::Mat rcm(obstacle_map.size(), CV_64FC1);
  // Every pixel on its own: rows may go to different threads, the same bytes. Many small ranges
  // (cv::parallel_for_'s default): a second thread that wakes late holds nothing up.
  cv::parallel_for_(cv::Range(0, obstacle_map.rows), [&](const cv::Range& rows) {
    // Maps are mostly runs of one value (0 on free floor, 1 on obstacles): the last value's ρ is
    // reused, which leaves every result as it is.
    float last_o = std::numeric_limits<float>::quiet_NaN();
    double last_rho = 0.0;
    for (int l = rows.start; l < rows.end; ++l) {
      const float* in = obstacle_map.ptr<float>(l);
      double* out = rcm.ptr<double>(l);
      for (int k = 0; k < obstacle_map.cols; ++k) {
        if (std::isnan(in[k])) {
          out[k] = options.unknown_conductivity;
          continue;
        }
        if (in[k] != last_o) {
          const double rho = 0.5 * (1.0 + std::tanh((tau - in[k]) / options.transition_width));
          last_o = in[k];
          last_rho = std::clamp(rho, options.min_conductivity, 1.0);
        }
        out[k] = last_rho;
      }
    }
  });
  return rcm;
}

}  // namespace fbn::nav
