#include "nav/flow.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace fbn::nav {

void ValidateFlowImage(const cv::Mat& image, const std::string& what) {
  if (image.empty()) throw std::invalid_argument(what + " is empty");
  if (image.channels() != 1 || (image.depth() != CV_8U && image.depth() != CV_32F)) {
    throw std::invalid_argument(what + " must be single-channel 8-bit or 32-bit float");
  }
  if (image.cols < kMinFlowImageSide_px || image.rows < kMinFlowImageSide_px) {
    throw std::invalid_argument(what + " is " + std::to_string(image.cols) + "x" +
                                std::to_string(image.rows) + "; flow needs at least " +
                                std::to_string(kMinFlowImageSide_px) + " px on each side");
  }
  if (image.depth() == CV_32F && !cv::checkRange(image)) {
    throw std::invalid_argument(what + " has non-finite values");
  }
}

cv::Mat FlowEstimator::Compute(const cv::Mat& image1, const cv::Mat& image2,
                               const cv::Mat* initial_flow) {
  ValidateFlowImage(image1, "image 1");
  ValidateFlowImage(image2, "image 2");
  if (image1.size() != image2.size()) {
    throw std::invalid_argument("images differ in size: " + std::to_string(image1.cols) + "x" +
                                std::to_string(image1.rows) + " and " +
                                std::to_string(image2.cols) + "x" + std::to_string(image2.rows));
  }
  if (initial_flow != nullptr &&
      (initial_flow->type() != CV_32FC2 || initial_flow->size() != image1.size())) {
    throw std::invalid_argument("initial flow must be CV_32FC2 of the images' size");
  }
  cv::Mat flow = DoCompute(image1, image2, initial_flow);
  if (flow.type() != CV_32FC2 || flow.size() != image1.size()) {
    throw std::logic_error(name() + " returned a flow of the wrong type or size");
  }
  return flow;
}

FlowError CompareFlow(const cv::Mat& flow_gt, const cv::Mat& flow, const cv::Mat& mask) {
  if (flow_gt.type() != CV_32FC2 || flow.type() != CV_32FC2 || flow_gt.size() != flow.size()) {
    throw std::invalid_argument("CompareFlow needs two CV_32FC2 flows of one size");
  }
  if (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != flow.size())) {
    throw std::invalid_argument("CompareFlow mask must be CV_8UC1 of the flows' size");
  }
  std::vector<double> epe;
  epe.reserve(flow.total());
  double angular_sum = 0.0;
  for (int l = 0; l < flow.rows; ++l) {
    const cv::Vec2f* g = flow_gt.ptr<cv::Vec2f>(l);
    const cv::Vec2f* f = flow.ptr<cv::Vec2f>(l);
    const unsigned char* m = mask.empty() ? nullptr : mask.ptr<unsigned char>(l);
    for (int k = 0; k < flow.cols; ++k) {
      if (m != nullptr && m[k] == 0) continue;
      const double ug = g[k][0], vg = g[k][1], u = f[k][0], v = f[k][1];
      if (!std::isfinite(ug) || !std::isfinite(vg) || !std::isfinite(u) || !std::isfinite(v)) {
        continue;
      }
      epe.push_back(std::hypot(u - ug, v - vg));
      const double cos_angle =
          (u * ug + v * vg + 1.0) / std::sqrt((u * u + v * v + 1.0) * (ug * ug + vg * vg + 1.0));
      angular_sum += std::acos(std::clamp(cos_angle, -1.0, 1.0));
    }
  }
  FlowError e;
  e.pixel_count = static_cast<long>(epe.size());
  if (epe.empty()) return e;
  double sum = 0.0;
  for (double x : epe) sum += x;
  e.mean_epe_px = sum / static_cast<double>(epe.size());
  e.mean_angular_rad = angular_sum / static_cast<double>(epe.size());
  const auto mid = epe.begin() + static_cast<std::ptrdiff_t>(epe.size() / 2);
  std::nth_element(epe.begin(), mid, epe.end());
  e.median_epe_px = *mid;
  return e;
}

}  // namespace fbn::nav
