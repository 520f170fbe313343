#pragma once
/// @file
/// The peers of our flow (DESIGN.md): OpenCV's DIS (Kroeger et al., ECCV 2016) and Farneback
/// (SCIA 2003) behind nav::FlowEstimator, with OpenCV's default parameters for each preset.

#include <memory>
#include <string>

#include <opencv2/video/tracking.hpp>

#include "nav/flow.h"

namespace fbn::nav {

/// cv::DISOpticalFlow with a preset. Ignores initial_flow: OpenCV 4.6 takes a guess only through
/// a non-empty output Mat, which can read out of bounds (bug #20185, debian-notes.md), so each
/// call starts from an empty one.
class DisFlow final : public FlowEstimator {
 public:
  enum class Preset { kUltrafast, kFast, kMedium };
  explicit DisFlow(Preset preset);
  std::string name() const override;

 private:
  cv::Mat DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                    const cv::Mat* initial_flow) override;
  Preset preset_;
  cv::Ptr<cv::DISOpticalFlow> dis_;
};

/// cv::FarnebackOpticalFlow with OpenCV's defaults (5 levels, scale 0.5, window 13, 10
/// iterations, poly_n 5, σ 1.1). Uses initial_flow when given.
class FarnebackFlow final : public FlowEstimator {
 public:
  FarnebackFlow();
  std::string name() const override { return "farneback"; }

 private:
  cv::Mat DoCompute(const cv::Mat& image1, const cv::Mat& image2,
                    const cv::Mat* initial_flow) override;
  cv::Ptr<cv::FarnebackOpticalFlow> farneback_;
};

/// The estimators by CLI name: "fbn" (LkHsFlow with default options), "dis-fast",
/// "dis-medium", "farneback". Throws std::invalid_argument for another name.
std::unique_ptr<FlowEstimator> MakeFlowEstimator(const std::string& name);

}  // namespace fbn::nav
