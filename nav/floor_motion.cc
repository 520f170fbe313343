#include "nav/floor_motion.h"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include <Eigen/Cholesky>
#include <opencv2/core/utility.hpp>

namespace fbn::nav {
namespace {

struct FloorSample {
  Eigen::Vector3d X_C1;    ///< the floor point seen by the pixel, frame C1, metres
  Eigen::Vector2d target;  ///< the pixel moved by the measured flow
};

std::vector<FloorSample> CollectSamples(const cv::Mat& flow, const PinholeCamera& camera,
                                        const FloorPlane& floor,
                                        const FloorMotionOptions& options) {
  std::vector<FloorSample> samples;
  const int stride = options.sample_stride_px;
  for (int l = stride / 2; l < flow.rows; l += stride) {
    const cv::Vec2f* row = flow.ptr<cv::Vec2f>(l);
    for (int k = stride / 2; k < flow.cols; k += stride) {
      const cv::Vec2f u = row[k];
      if (!std::isfinite(u[0]) || !std::isfinite(u[1])) continue;
      const Eigen::Vector3d p = camera.Normalized(k, l);
      const double z_m = floor.Depth(p);
      if (z_m == kInvalidDepth_m || z_m > options.max_floor_depth_m) continue;
      samples.push_back({z_m * p, Eigen::Vector2d(k + u[0], l + u[1])});
    }
  }
  return samples;
}

}  // namespace

std::string FloorMotionOptions::Problems() const {
  std::ostringstream out;
  auto positive = [&](double v, const char* name) {
    if (!(v > 0.0) || !std::isfinite(v)) out << name << " must be finite and > 0, is " << v << "\n";
  };
  if (sample_stride_px < 1) out << "sample_stride_px must be >= 1, is " << sample_stride_px << "\n";
  positive(max_floor_depth_m, "max_floor_depth_m");
  positive(cauchy_scale_px, "cauchy_scale_px");
  positive(inlier_threshold_px, "inlier_threshold_px");
  if (iterations < 1) out << "iterations must be >= 1, is " << iterations << "\n";
  if (!(convergence_tolerance >= 0.0) || !std::isfinite(convergence_tolerance)) {
    out << "convergence_tolerance must be finite and >= 0, is " << convergence_tolerance << "\n";
  }
  if (!(min_inlier_fraction >= 0.0 && min_inlier_fraction <= 1.0)) {
    out << "min_inlier_fraction must lie in [0, 1], is " << min_inlier_fraction << "\n";
  }
  if (min_inliers < 6) out << "min_inliers must be >= 6 (six unknowns), is " << min_inliers << "\n";
  return out.str();
}

void FloorMotionOptions::Validate() const {
  const std::string problems = Problems();
  if (!problems.empty()) throw std::invalid_argument("bad FloorMotionOptions:\n" + problems);
}

FloorMotion RefineMotionOnFloor(const cv::Mat& flow, const PinholeCamera& camera,
                                const FloorPlane& floor, const Eigen::Isometry3d& X_C2C1_odometry,
                                const FloorMotionOptions& options) {
  options.Validate();
  if (flow.type() != CV_32FC2 || flow.cols != camera.width_px() ||
      flow.rows != camera.height_px()) {
    throw std::invalid_argument("RefineMotionOnFloor: the flow must be CV_32FC2 of the camera's " +
                                std::to_string(camera.width_px()) + "x" +
                                std::to_string(camera.height_px()));
  }
  FloorMotion result;
  result.X_C2C1 = X_C2C1_odometry;
  const std::vector<FloorSample> samples = CollectSamples(flow, camera, floor, options);
  result.samples = static_cast<int>(samples.size());
  if (result.samples < options.min_inliers) return result;

  const double ax = camera.alpha_x_px(), ay = camera.alpha_y_px();
  const double cx = camera.c_x_px(), cy = camera.c_y_px();
  Eigen::Matrix3d R = X_C2C1_odometry.rotation();
  Eigen::Vector3d T = X_C2C1_odometry.translation();
  const double c2 = options.cauchy_scale_px * options.cauchy_scale_px;

  // Residual of one sample under (R, T); false where the point falls behind camera 2.
  auto residual = [&](const FloorSample& s, Eigen::Vector3d& RX, Eigen::Vector2d& r) {
    RX = R * s.X_C1;
    const Eigen::Vector3d X2 = RX + T;
    if (X2.z() <= 0.0) return false;
    r = Eigen::Vector2d(ax * X2.x() / X2.z() + cx, ay * X2.y() / X2.z() + cy) - s.target;
    return true;
  };

  // Cauchy-weighted iterations, then kPolishIterations of plain least squares on the inliers
  // (Cauchy weights still let far outliers pull a little).
  //
  // Each pass sums the samples' terms of the normal equations in blocks of kBlockSamples
  // consecutive samples, in sample order within a block, then the blocks' sums in block order:
  // the same additions whichever thread takes a block, so the same bits with any thread count.
  // Only H's lower triangle is summed: the LDLT reads no other entry.
  constexpr int kPolishIterations = 3;
  constexpr int kHTerms = 21, kTerms = kHTerms + 6;
  // Enough samples a block that a parallel task's overhead stays small against its work, and
  // many more blocks than threads, so that a thread that wakes late still finds work.
  constexpr std::size_t kBlockSamples = 256;
  const std::size_t n = samples.size();
  const int blocks = static_cast<int>((n + kBlockSamples - 1) / kBlockSamples);
  const bool split = cv::getNumThreads() > 1 && blocks > 1;
  // Calls body(begin, end) for the samples of every block: on OpenCV's threads when split.
  auto for_blocks = [&](auto body) {
    auto run = [&](int b0, int b1) {
      for (int b = b0; b < b1; ++b) {
        const std::size_t begin = static_cast<std::size_t>(b) * kBlockSamples;
        body(b, begin, std::min(n, begin + kBlockSamples));
      }
    };
    if (!split) {
      run(0, blocks);
      return;
    }
    cv::parallel_for_(
        cv::Range(0, blocks), [&](const cv::Range& range) { run(range.start, range.end); }, blocks);
  };
  std::vector<double> block_sums(static_cast<std::size_t>(blocks) * kTerms);
  for (int iteration = 0; iteration < options.iterations + kPolishIterations; ++iteration) {
    const bool polishing = iteration >= options.iterations;
    // Adds the terms of sample i to out[0, kTerms); nothing when it takes no part.
    auto add_terms = [&](std::size_t i, double* out) {
      const FloorSample& s = samples[i];
      Eigen::Vector3d RX;
      Eigen::Vector2d r;
      if (!residual(s, RX, r)) return;
      if (polishing && r.norm() > options.inlier_threshold_px) return;
      const Eigen::Vector3d X2 = RX + T;
      const double iz = 1.0 / X2.z();
      Eigen::Matrix<double, 2, 3> dpi_dX;
      dpi_dX << ax * iz, 0.0, -ax * X2.x() * iz * iz, 0.0, ay * iz, -ay * X2.y() * iz * iz;
      // Left perturbation R ← exp([ω]×)·R, T ← T + t: dX₂/dω = −[R·X₁]×, dX₂/dt = I.
      Eigen::Matrix3d skew;
      skew << 0.0, -RX.z(), RX.y(), RX.z(), 0.0, -RX.x(), -RX.y(), RX.x(), 0.0;
      Eigen::Matrix<double, 2, 6> J;
      J.leftCols<3>() = -dpi_dX * skew;
      J.rightCols<3>() = dpi_dX;
      const double w = polishing ? 1.0 : 1.0 / (1.0 + r.squaredNorm() / c2);
      // (w·Jᵀ)·J and (w·Jᵀ)·r entry by entry, each the two-term sum of the matrix products.
      double wj0[6], wj1[6];
      for (int e = 0; e < 6; ++e) {
        wj0[e] = w * J(0, e);
        wj1[e] = w * J(1, e);
      }
      for (int c = 0; c < 6; ++c) {
        for (int rr = c; rr < 6; ++rr) *out++ += wj0[rr] * J(0, c) + wj1[rr] * J(1, c);
      }
      for (int rr = 0; rr < 6; ++rr) *out++ += wj0[rr] * r(0) + wj1[rr] * r(1);
    };
    for_blocks([&](int b, std::size_t begin, std::size_t end) {
      double* sum = block_sums.data() + static_cast<std::size_t>(b) * kTerms;
      std::fill(sum, sum + kTerms, 0.0);
      for (std::size_t i = begin; i < end; ++i) add_terms(i, sum);
    });
    double sums[kTerms] = {};
    for (int b = 0; b < blocks; ++b) {
      const double* t = block_sums.data() + static_cast<std::size_t>(b) * kTerms;
      for (int e = 0; e < kTerms; ++e) sums[e] += t[e];
    }
    Eigen::Matrix<double, 6, 6> H;
    Eigen::Matrix<double, 6, 1> g;
    const double* sum = sums;
    for (int c = 0; c < 6; ++c) {
      for (int rr = c; rr < 6; ++rr) H(rr, c) = H(c, rr) = *sum++;
    }
    for (int rr = 0; rr < 6; ++rr) g(rr) = *sum++;
    const Eigen::Matrix<double, 6, 1> delta = -H.ldlt().solve(g);
    if (!delta.allFinite()) return result;
    const Eigen::Vector3d omega = delta.head<3>();
    if (omega.norm() > 0.0) R = Eigen::AngleAxisd(omega.norm(), omega.normalized()) * R;
    T += delta.tail<3>();
    if (delta.norm() < options.convergence_tolerance) {
      if (polishing) break;
      iteration = options.iterations - 1;  // converged: go on to the polish
    }
  }

  // The inliers and their squared residuals, summed in the same blocks.
  std::vector<int> block_inliers(blocks);
  std::vector<double> block_squares(blocks);
  for_blocks([&](int b, std::size_t begin, std::size_t end) {
    int count = 0;
    double sum_sq = 0.0;
    for (std::size_t i = begin; i < end; ++i) {
      Eigen::Vector3d RX;
      Eigen::Vector2d r;
      if (!residual(samples[i], RX, r) || r.norm() > options.inlier_threshold_px) continue;
      ++count;
      sum_sq += r.squaredNorm();
    }
    block_inliers[b] = count;
    block_squares[b] = sum_sq;
  });
  int inliers = 0;
  double sum_sq = 0.0;
  for (int b = 0; b < blocks; ++b) {
    inliers += block_inliers[b];
    sum_sq += block_squares[b];
  }
  result.inliers = inliers;
  result.inlier_rms_px = inliers > 0 ? std::sqrt(sum_sq / inliers) : 0.0;
  if (inliers < options.min_inliers ||
      inliers < options.min_inlier_fraction * static_cast<double>(result.samples)) {
    return result;
  }
  Eigen::Isometry3d X = Eigen::Isometry3d::Identity();
  X.linear() = R;
  X.translation() = T;
  result.X_C2C1 = X;
  result.refined = true;
  return result;
}

}  // namespace fbn::nav
