#include "nav/opencv_flow.h"

#include <stdexcept>

#include "nav/lk_hs_flow.h"

namespace fbn::nav {
namespace {

/// OpenCV's flows take 8-bit images; float inputs (0…255 grey levels) are rounded.
cv::Mat To8Bit(const cv::Mat& image) {
  if (image.depth() == CV_8U) return image;
  cv::Mat out;
  image.convertTo(out, CV_8U);
  return out;
}

/// A copy of the guess with NaN replaced by 0.
cv::Mat FiniteGuess(const cv::Mat& flow) {
  cv::Mat out = flow.clone();
  cv::patchNaNs(out, 0.0);
  return out;
}

}  // namespace

DisFlow::DisFlow(Preset preset) : preset_(preset) {
  switch (preset) {
    case Preset::kUltrafast:
      dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_ULTRAFAST);
      break;
    case Preset::kFast:
      dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_FAST);
      break;
    case Preset::kMedium:
      dis_ = cv::DISOpticalFlow::create(cv::DISOpticalFlow::PRESET_MEDIUM);
      break;
  }
}

std::string DisFlow::name() const {
  switch (preset_) {
    case Preset::kUltrafast:
      return "dis-ultrafast";
    case Preset::kFast:
      return "dis-fast";
    case Preset::kMedium:
      return "dis-medium";
  }
  return "dis";
}

cv::Mat DisFlow::DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                           const cv::Mat* /*initial_flow*/) {
  // OpenCV 4.6 reads a non-empty output as an initial guess and can read out of bounds with a
  // large one (bug #20185): always start from an empty Mat.
  cv::Mat flow;
  dis_->calc(To8Bit(image1), To8Bit(image2), flow);
  return flow;
}

FarnebackFlow::FarnebackFlow() : farneback_(cv::FarnebackOpticalFlow::create()) {}

cv::Mat FarnebackFlow::DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                                 const cv::Mat* initial_flow) {
  cv::Mat flow;
  int flags = 0;
  if (initial_flow != nullptr) {
    flow = FiniteGuess(*initial_flow);
    flags = cv::OPTFLOW_USE_INITIAL_FLOW;
  }
  farneback_->setFlags(flags);
  farneback_->calc(To8Bit(image1), To8Bit(image2), flow);
  return flow;
}

std::unique_ptr<FlowEstimator> MakeFlowEstimator(const std::string& name) {
  if (name == "fbn") return std::make_unique<LkHsFlow>();
  if (name == "dis-fast") return std::make_unique<DisFlow>(DisFlow::Preset::kFast);
  if (name == "dis-medium") return std::make_unique<DisFlow>(DisFlow::Preset::kMedium);
  if (name == "farneback") return std::make_unique<FarnebackFlow>();
  throw std::invalid_argument("unknown flow method \"" + name +
                              "\" (expected fbn, dis-fast, dis-medium or farneback)");
}

}  // namespace fbn::nav
