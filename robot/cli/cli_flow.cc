// fbn flow, fbn flow-eval, fbn depth: the scene-reconstruction stages (paper 2.2, 2.3) on files.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <stdexcept>
#include <string>

#include <nlohmann/json.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "nav/calibration.h"
#include "nav/depth.h"
#include "nav/floor_plane.h"
#include "nav/flow.h"
#include "nav/flow_color.h"
#include "nav/flow_io.h"
#include "nav/flow_prior.h"
#include "nav/input_file.h"
#include "nav/opencv_flow.h"
#include "robot/cli/cli.h"
#include "robot/eval/artifacts.h"
#include "robot/output/output_dir.h"
#include "sim/ground_truth.h"

namespace fbn::robot {
namespace {

namespace fs = std::filesystem;

/// Depth shown white in depth.png (and beyond), metres.
constexpr double kDepthPictureMax_m = 5.0;
constexpr double kRadToDeg = 180.0 / std::numbers::pi;

/// An input image as 8-bit grey: an accepted format of nav/input_file.h, at most
/// nav::kMaxFlowPixels (checked from its header before it is decoded).
cv::Mat ReadGrey(const std::string& path) {
  try {
    return nav::ReadImageFile(path, nav::kMaxFlowPixels, cv::IMREAD_GRAYSCALE);
  } catch (const nav::InputFileError& e) {
    throw InputError(e.what());
  }
}

/// A JSON input file (a regular file of at most nav::kMaxTextFileBytes).
nlohmann::json ReadJson(const std::string& path) {
  std::string text;
  try {
    text = nav::ReadInputFile(path, nav::kMaxTextFileBytes);
  } catch (const nav::InputFileError& e) {
    throw InputError(e.what());
  }
  try {
    return nlohmann::json::parse(text);
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": not valid JSON: " + e.what());
  }
}

Eigen::Isometry3d PoseFromJson(const nlohmann::json& j, const std::string& key,
                               const std::string& path) {
  try {
    const nlohmann::json& rows = j.at(key).at("matrix");
    Eigen::Matrix4d m;
    for (int r = 0; r < 4; ++r) {
      for (int c = 0; c < 4; ++c) m(r, c) = rows.at(r).at(c).get<double>();
    }
    Eigen::Isometry3d X;
    X.matrix() = m;
    return X;
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": no 4x4 pose \"" + key + ".matrix\": " + e.what());
  }
}

nav::PinholeCamera CameraFromJson(const nlohmann::json& j, const std::string& path) {
  try {
    const nlohmann::json& c = j.at("camera");
    return nav::PinholeCamera(c.at("width_px").get<int>(), c.at("height_px").get<int>(),
                              c.at("alpha_x_px").get<double>(), c.at("alpha_y_px").get<double>(),
                              c.at("c_x_px").get<double>(), c.at("c_y_px").get<double>());
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": no camera model: " + e.what());
  } catch (const std::invalid_argument& e) {
    throw InputError(path + ": bad camera model: " + e.what());
  }
}

void CheckSameSize(const cv::Mat& a, const std::string& a_name, const cv::Mat& b,
                   const std::string& b_name) {
  if (a.size() != b.size()) {
    throw InputError(a_name + " is " + std::to_string(a.cols) + "x" + std::to_string(a.rows) +
                     " but " + b_name + " is " + std::to_string(b.cols) + "x" +
                     std::to_string(b.rows));
  }
}

/// Runs the estimator, turning its input check into an InputError naming both files.
cv::Mat RunFlow(nav::FlowEstimator& estimator, const cv::Mat& i1, const std::string& name1,
                const cv::Mat& i2, const std::string& name2, const cv::Mat* prior) {
  CheckSameSize(i1, name1, i2, name2);
  try {
    return estimator.Compute(i1, i2, prior);
  } catch (const std::invalid_argument& e) {
    throw InputError(name1 + ", " + name2 + ": " + e.what());
  }
}

/// The floor prior for image 1: the camera model and X_WC from its pose.json, the motion X_C2C1
/// from motion.json.
cv::Mat FloorPrior(const std::string& pose_path, const std::string& motion_path,
                   const cv::Mat& image1, const std::string& image1_name) {
  const nlohmann::json pose = ReadJson(pose_path);
  const nav::PinholeCamera camera = CameraFromJson(pose, pose_path);
  const Eigen::Isometry3d X_WC1 = PoseFromJson(pose, "X_WC", pose_path);
  const Eigen::Isometry3d X_C2C1 = PoseFromJson(ReadJson(motion_path), "X_C2C1", motion_path);
  if (camera.width_px() != image1.cols || camera.height_px() != image1.rows) {
    throw InputError(pose_path + ": camera is " + std::to_string(camera.width_px()) + "x" +
                     std::to_string(camera.height_px()) + " but " + image1_name + " is " +
                     std::to_string(image1.cols) + "x" + std::to_string(image1.rows));
  }
  return nav::FloorPriorFlow(camera, nav::FloorPlane::FromCameraPose(X_WC1), X_C2C1);
}

std::unique_ptr<nav::FlowEstimator> Estimator(const std::string& method) {
  try {
    return nav::MakeFlowEstimator(method);
  } catch (const std::invalid_argument& e) {
    throw InputError(std::string("--method: ") + e.what());
  }
}

struct FlowArgs {
  std::string image1, image2, out, method = "fbn", motion_json, camera;
  bool no_prior = false;
};

void Flow(const FlowArgs& a) {
  const auto estimator = Estimator(a.method);
  const cv::Mat i1 = ReadGrey(a.image1), i2 = ReadGrey(a.image2);
  const bool use_prior = a.method == "fbn" && !a.no_prior;
  cv::Mat prior;
  if (use_prior) {
    if (a.motion_json.empty() || a.camera.empty()) {
      throw InputError(
          "the floor prior needs the motion and the camera: pass --motion-json motion.json "
          "and --camera before/pose.json (as fbn render writes them), or --no-prior");
    }
    prior = FloorPrior(a.camera, a.motion_json, i1, a.image1);
  }
  OutputFile out(a.out);
  const cv::Mat flow =
      RunFlow(*estimator, i1, a.image1, i2, a.image2, use_prior ? &prior : nullptr);
  out.Commit(nav::EncodeFlo(flow));
  std::printf("%s flow %s -> %s (%dx%d, %s) written to %s\n", estimator->name().c_str(),
              a.image1.c_str(), a.image2.c_str(), flow.cols, flow.rows,
              use_prior ? "floor prior" : "no prior", a.out.c_str());
}

/// A .flo input (nav::ReadFlo: a regular file whose size matches its header, at most
/// nav::kMaxFlowPixels).
cv::Mat ReadFloInput(const std::string& path) {
  try {
    return nav::ReadFlo(path);
  } catch (const std::runtime_error& e) {
    throw InputError(e.what());
  }
}

void FlowEval(const std::string& gt_path, const std::string& flow_path) {
  const cv::Mat gt = ReadFloInput(gt_path), flow = ReadFloInput(flow_path);
  CheckSameSize(gt, gt_path, flow, flow_path);
  const nav::FlowError e = nav::CompareFlow(gt, flow);
  if (e.pixel_count == 0)
    throw InputError("no pixel is known in both " + gt_path + " and " + flow_path);
  std::printf("pixels %ld\nmean_epe_px %.4f\nmedian_epe_px %.4f\nmean_angular_error_deg %.4f\n",
              e.pixel_count, e.mean_epe_px, e.median_epe_px, e.mean_angular_rad * kRadToDeg);
}

struct DepthArgs {
  std::string pair, out, method = "fbn";
};

cv::Mat DepthPicture(const cv::Mat& depth_m) {
  cv::Mat grey;
  depth_m.convertTo(grey, CV_8U, 255.0 / kDepthPictureMax_m);
  cv::Mat colour;
  cv::applyColorMap(grey, colour, cv::COLORMAP_TURBO);
  colour.setTo(cv::Scalar(0, 0, 0), depth_m == nav::kInvalidDepth_m);
  return colour;
}

void Depth(const DepthArgs& a) {
  const fs::path dir(a.pair);
  const std::string image1_path = (dir / "before" / "image.png").string();
  const std::string image2_path = (dir / "after" / "image.png").string();
  const std::string pose_path = (dir / "before" / "pose.json").string();
  const std::string motion_path = (dir / "motion.json").string();
  if (!fs::is_directory(dir)) throw InputError(a.pair + ": not a folder");
  const auto estimator = Estimator(a.method);
  const cv::Mat i1 = ReadGrey(image1_path), i2 = ReadGrey(image2_path);
  const nlohmann::json pose = ReadJson(pose_path);
  const nav::PinholeCamera camera = CameraFromJson(pose, pose_path);
  const Eigen::Isometry3d X_C2C1 = PoseFromJson(ReadJson(motion_path), "X_C2C1", motion_path);
  const cv::Mat prior = FloorPrior(pose_path, motion_path, i1, image1_path);
  OutputDir out(a.out);
  const cv::Mat flow =
      RunFlow(*estimator, i1, image1_path, i2, image2_path, a.method == "fbn" ? &prior : nullptr);
  const nav::DepthMap depth = nav::DepthFromFlow(flow, i1, camera, X_C2C1);
  WriteImage(out, "depth_mm.png", sim::DepthToMillimetres(depth.depth_m));
  WriteImage(out, "depth_m.tiff", depth.depth_m);
  WriteImage(out, "confidence.tiff", depth.confidence);
  WriteImage(out, "depth.png", DepthPicture(depth.depth_m));
  out.Write("flow.flo", nav::EncodeFlo(flow));
  WriteImage(out, "flow.png", nav::FlowToColor(flow));
  out.Commit();
  const int valid = cv::countNonZero(depth.depth_m != nav::kInvalidDepth_m);
  std::printf("depth of %s (%s flow, baseline %.4f m): %d of %d pixels valid, written to %s\n",
              a.pair.c_str(), estimator->name().c_str(), X_C2C1.translation().norm(), valid,
              depth.depth_m.cols * depth.depth_m.rows, out.target().c_str());
}

}  // namespace

void AddFlowCommands(CLI::App& app) {
  auto flow = std::make_shared<FlowArgs>();
  CLI::App* cmd = app.add_subcommand("flow", "Dense optical flow between two images (.flo)");
  cmd->footer(
      "Method fbn (ours: Lucas-Kanade data term + Horn-Schunck smoothness, CG) starts from the "
      "floor prior (the flow the floor would show under the motion): give --motion-json "
      "(motion.json of fbn render: X_C2C1) and --camera (pose.json of the first image: camera "
      "model and X_WC), or --no-prior to start from zero. The peers (dis-fast, dis-medium, "
      "farneback) take no prior.\nExit status: 0 success, 2 bad input, 1 internal failure.");
  cmd->add_option("image1", flow->image1, "First image")->required();
  cmd->add_option("image2", flow->image2, "Second image")->required();
  cmd->add_option("--out", flow->out,
                  "Output flow file (.flo, Middlebury), written whole or not at all")
      ->required();
  cmd->add_option("--method", flow->method, "fbn (default), dis-fast, dis-medium or farneback");
  cmd->add_flag("--no-prior", flow->no_prior, "fbn: start from zero flow, not the floor prior");
  cmd->add_option("--motion-json", flow->motion_json, "motion.json with X_C2C1 (for the prior)");
  cmd->add_option("--camera", flow->camera, "pose.json of image 1 (for the prior)");
  cmd->callback([flow] { Flow(*flow); });

  auto eval = std::make_shared<std::pair<std::string, std::string>>();
  CLI::App* ecmd = app.add_subcommand("flow-eval", "Compare a flow with ground truth");
  ecmd->footer(
      "Prints mean and median end-point error (px) and mean angular error (deg) over the pixels "
      "known in both files.\nExit status: 0 success, 2 bad input, 1 internal failure.");
  ecmd->add_option("ground_truth", eval->first, "Ground-truth flow (.flo)")->required();
  ecmd->add_option("flow", eval->second, "Estimated flow (.flo)")->required();
  ecmd->callback([eval] { FlowEval(eval->first, eval->second); });

  auto depth = std::make_shared<DepthArgs>();
  CLI::App* dcmd = app.add_subcommand("depth", "Depth from a rendered pair (paper eq. 2.4)");
  dcmd->footer(
      "Reads PAIR/before/image.png, PAIR/after/image.png, PAIR/before/pose.json and "
      "PAIR/motion.json (as fbn render --motion writes them); computes the flow (fbn: with the "
      "floor prior) and depth by eq. 2.4 with the motion of motion.json. Writes depth_mm.png "
      "(16-bit mm, 0 = invalid), depth_m.tiff, confidence.tiff (smaller structure-tensor "
      "eigenvalue), depth.png (picture, black = invalid), flow.flo and flow.png.\n"
      "Exit status: 0 success, 2 bad input (nothing is written), 1 internal failure.");
  dcmd->add_option("pair", depth->pair, "Folder of a rendered pair")->required();
  dcmd->add_option("--out", depth->out, kOutFolderHelp)->required();
  dcmd->add_option("--method", depth->method, "fbn (default), dis-fast, dis-medium or farneback");
  dcmd->callback([depth] { Depth(*depth); });
}

}  // namespace fbn::robot
