#pragma once
/// @file
/// Stage 2 of the FBN pipeline, dense optical flow (paper section 2.2): the one interface every
/// flow method sits behind, so ours and the peers (OpenCV DIS, Farneback) run in the same harness.
///
/// Flow follows nav/flow_io.h: CV_32FC2, (u, v) in pixels from image 1 to image 2, u along
/// columns k, v along rows l, NaN where unknown. Images are single-channel, 8-bit (grey levels
/// 0…255) or 32-bit float (grey levels on the same 0…255 scale).

#include <string>

#include <opencv2/core.hpp>

namespace fbn::nav {

/// The smallest image side every estimator accepts (DIS throws below ~16 px; a pyramid needs a
/// few levels).
inline constexpr int kMinFlowImageSide_px = 16;

class FlowEstimator {
 public:
  virtual ~FlowEstimator() = default;

  /// Dense flow from image1 to image2. initial_flow, if not null, is a CV_32FC2 guess of the
  /// same size (NaN entries are read as 0); estimators that cannot use one ignore it.
  /// Validates at the door and throws std::invalid_argument, saying what is wrong, unless both
  /// images are non-empty, of one size, at least kMinFlowImageSide_px on each side,
  /// single-channel CV_8U or CV_32F (float: finite values), and initial_flow is CV_32FC2 of
  /// that size. Returns CV_32FC2 of the images' size.
  cv::Mat Compute(const cv::Mat& image1, const cv::Mat& image2,
                  const cv::Mat* initial_flow = nullptr);

  /// A short name for tables and the CLI ("fbn", "dis-fast", ...).
  virtual std::string name() const = 0;

 protected:
  FlowEstimator() = default;
  FlowEstimator(const FlowEstimator&) = default;
  FlowEstimator& operator=(const FlowEstimator&) = default;

 private:
  /// Called by Compute with validated inputs.
  virtual cv::Mat DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                            const cv::Mat* initial_flow) = 0;
};

/// Throws std::invalid_argument (with `what` in the message) unless `image` is a usable flow
/// input as FlowEstimator::Compute states.
void ValidateFlowImage(const cv::Mat& image, const std::string& what);

/// Accuracy of a flow field against ground truth, over pixels known (finite) in both and, if
/// mask is non-empty, non-zero in the CV_8UC1 mask.
struct FlowError {
  double mean_epe_px = 0.0;       ///< mean end-point error ‖w − w_gt‖
  double median_epe_px = 0.0;     ///< median end-point error
  double mean_angular_rad = 0.0;  ///< mean angular error of (u, v, 1) vs (u_gt, v_gt, 1)
  long pixel_count = 0;           ///< pixels compared (0: the other figures are 0)
};

/// Compares flow with ground truth (both CV_32FC2 of one size; throws std::invalid_argument
/// otherwise).
FlowError CompareFlow(const cv::Mat& flow_gt, const cv::Mat& flow, const cv::Mat& mask = {});

}  // namespace fbn::nav
