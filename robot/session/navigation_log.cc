#include "robot/session/navigation_log.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>
#include <utility>

#include <opencv2/imgproc.hpp>

#include "robot/session/files.h"
#include "robot/session/pictures.h"

namespace fbn::robot {
namespace {

/// Panels are tiled this many to a row in panels.png.
constexpr int kPanelColumns = 4;
constexpr int kNeedleStep_px = 10;
constexpr double kNeedleScale = 3.0;
constexpr double kDepthPictureMax_m = 5.0;
/// The memory map shows this much around everything drawn, metres.
constexpr double kMemoryMapMargin_m = 0.5;
const cv::Scalar kOdometryColour(0, 0, 220);
const cv::Scalar kPlanColour(0, 140, 255);
const cv::Scalar kAimColour(200, 0, 200);
const cv::Scalar kStartColour(200, 120, 0);
const cv::Scalar kGoalColour(0, 140, 255);
const cv::Vec3b kUnknownColour(215, 215, 215);
const cv::Vec3b kFreeColour(150, 230, 150);
const cv::Vec3b kObstacleColour(60, 60, 230);

cv::Mat ToImageSize(const cv::Mat& picture, const nav::PinholeCamera& camera) {
  cv::Mat out;
  cv::resize(picture, out, cv::Size(camera.width_px(), camera.height_px()), 0, 0,
             cv::INTER_NEAREST);
  return out;
}

cv::Point CellPixel(nav::GridCell c, int factor) {
  return {c.x * factor + factor / 2, c.y * factor + factor / 2};
}

void DrawCellLine(cv::Mat& image, const std::vector<nav::GridCell>& cells, int factor,
                  const cv::Scalar& colour, int thickness) {
  for (size_t i = 1; i < cells.size(); ++i) {
    cv::line(image, CellPixel(cells[i - 1], factor), CellPixel(cells[i], factor), colour, thickness,
             cv::LINE_AA);
  }
}

cv::Mat MotionPathPanel(const CycleRecord& record, int plan_downsample) {
  cv::Mat path;
  cv::cvtColor(record.frame1.image, path, cv::COLOR_GRAY2BGR);
  if (record.plan) {
    DrawCellLine(path, record.plan->field_points, plan_downsample, cv::Scalar(255, 160, 0), 1);
    DrawCellLine(path, record.plan->points, plan_downsample, cv::Scalar(0, 0, 230), 2);
    for (const nav::GridCell& c : record.plan->turning_points) {
      cv::circle(path, CellPixel(c, plan_downsample), 3, cv::Scalar(0, 180, 0), cv::FILLED);
    }
  }
  cv::drawMarker(path, CellPixel(record.goal, plan_downsample), cv::Scalar(0, 0, 255),
                 cv::MARKER_CROSS, 12, 2);
  return path;
}

// A metric's table cell: numbers to three decimals, poses as "(x, y) m, yaw°", null as "–".
std::string Cell(const nlohmann::json& v) {
  if (v.is_null()) return "–";
  if (v.is_number_float()) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.3f", v.get<double>());
    return buf;
  }
  if (v.is_string()) return XmlEscape(v.get<std::string>());
  if (v.is_object() && v.contains("x_m") && v.contains("y_m") && v.contains("yaw_rad")) {
    char buf[80];
    std::snprintf(buf, sizeof buf, "(%.2f, %.2f) m, %.0f°", v["x_m"].get<double>(),
                  v["y_m"].get<double>(), v["yaw_rad"].get<double>() * 180.0 / M_PI);
    return buf;
  }
  return XmlEscape(v.dump());
}

void CycleSections(std::ostringstream& html, const nlohmann::json& cycles) {
  for (const nlohmann::json& c : cycles) {
    const int index = c["cycle"].get<int>();
    html << "<section><h2>Cycle " << index << ": " << Cell(c["kind"]) << "</h2>\n";
    if (c.contains("panels")) {
      html << "<img src=\"" << XmlEscape(c["panels"].get<std::string>()) << "\" alt=\"cycle "
           << index << " panels\">\n";
    }
    html << "<table><tr>";
    for (const auto& [key, value] : c.items()) {
      if (key != "panels" && key != "stage_ms") html << "<th>" << key << "</th>";
    }
    html << "</tr><tr>";
    for (const auto& [key, value] : c.items()) {
      if (key != "panels" && key != "stage_ms") html << "<td>" << Cell(value) << "</td>";
    }
    html << "</tr></table></section>\n";
  }
}

}  // namespace

nlohmann::json CycleJson(const CycleRecord& record) {
  nlohmann::json c = {{"cycle", record.index},
                      {"kind", ToString(record.kind)},
                      {"odometry_start_W", Pose2Json(record.odometry_start_W)},
                      {"pose_start_W", Pose2Json(record.pose_start_W)},
                      {"commands", record.commands.size()},
                      {"commands_driven", record.commands_driven},
                      {"bump", record.bump ? nlohmann::json(record.bump->switch_name) : nullptr}};
  if (record.plan) c["plan_status"] = std::string(nav::StatusName(record.plan->status));
  c["goal_is_final"] = record.goal_is_final;
  c["aim_W"] = {record.aim_W.x(), record.aim_W.y()};
  c["aim_is_goal"] = record.aim_is_goal;
  c["tight_clearance"] = record.tight_clearance;
  if (record.pose_fusion) c["pose_fusion"] = ToString(*record.pose_fusion);
  if (record.view_quality) {
    c["view_noise_grey"] = record.view_quality->noise_grey;
    c["view_contrast_ratio"] = record.view_quality->contrast_ratio;
  }
  if (!record.frame2.image.empty()) {
    c["stage_ms"] = record.stage_ms;
    c["frame_timestamps_s"] = {record.frame1.timestamp_s, record.frame2.timestamp_s};
  }
  return c;
}

std::string CycleLine(const CycleRecord& record) {
  char line[160];
  std::snprintf(line, sizeof line, "cycle %2d: %-13s odometry (%.2f, %.2f) m", record.index,
                ToString(record.kind), record.odometry_start_W.x_m, record.odometry_start_W.y_m);
  return line;
}

std::vector<std::pair<std::string, cv::Mat>> CyclePanels(const CycleRecord& record,
                                                         const nav::PinholeCamera& camera,
                                                         int plan_downsample) {
  std::vector<std::pair<std::string, cv::Mat>> panels;
  panels.emplace_back("1 left image", record.frame1.image);
  panels.emplace_back("2 right image", record.frame2.image);
  panels.emplace_back("3 flow",
                      NeedleMap(record.frame1.image, record.flow, kNeedleStep_px, kNeedleScale));
  panels.emplace_back("4 depth", DepthPicture(record.depth.depth_m, kDepthPictureMax_m));
  panels.emplace_back("5 obstacles", ObstaclePicture(record.obstacles));
  cv::Mat rcm;
  record.conductivity.convertTo(rcm, CV_8UC1, 255.0);
  panels.emplace_back("6 RCM", rcm);
  const bool ends_conduct = nav::IsConducting(record.plan_grid, record.source) &&
                            nav::IsConducting(record.plan_grid, record.goal);
  cv::Mat field = ends_conduct ? CurrentFieldPicture(record.plan_grid, record.source, record.goal)
                               : cv::Mat(record.plan_grid.size(), CV_8UC3, cv::Scalar::all(0));
  panels.emplace_back("7 dynamic field", ToImageSize(field, camera));
  panels.emplace_back("8 motion path", MotionPathPanel(record, plan_downsample));
  return panels;
}

double Median(std::vector<double> values) {
  if (values.empty()) return std::nan("");
  const auto mid = values.begin() + static_cast<std::ptrdiff_t>(values.size() / 2);
  std::nth_element(values.begin(), mid, values.end());
  return *mid;
}

double PolylineLength_m(const std::vector<Eigen::Vector2d>& points) {
  double length = 0.0;
  for (size_t i = 1; i < points.size(); ++i) length += (points[i] - points[i - 1]).norm();
  return length;
}

nlohmann::json NumberOrNull(double value) {
  return std::isfinite(value) ? nlohmann::json(value) : nullptr;
}

TrackingRobot::TrackingRobot(Robot& robot, std::function<void()> after_motion)
    : robot_(robot), after_motion_(std::move(after_motion)) {
  Record();
}
HalStatus TrackingRobot::TranslateRelative(double d) { return robot_.TranslateRelative(d); }
HalStatus TrackingRobot::RotateRelative(double a) { return robot_.RotateRelative(a); }
HalStatus TrackingRobot::SetTranslateVelocity(double v) { return robot_.SetTranslateVelocity(v); }
HalStatus TrackingRobot::SetRotateVelocity(double v) { return robot_.SetRotateVelocity(v); }
HalStatus TrackingRobot::Halt() { return robot_.Halt(); }
MotionResult TrackingRobot::WaitUntilIdle(double timeout_s) {
  MotionResult r = robot_.WaitUntilIdle(timeout_s);
  Record();
  return r;
}
MotionResult TrackingRobot::Wait(double duration_s) {
  MotionResult r = robot_.Wait(duration_s);
  Record();
  return r;
}
HalStatus TrackingRobot::Service() { return robot_.Service(); }
nav::Pose2 TrackingRobot::odometry_pose() const { return robot_.odometry_pose(); }
std::uint8_t TrackingRobot::bump_mask() const { return robot_.bump_mask(); }
bool TrackingRobot::moving() const { return robot_.moving(); }
RobotHealth TrackingRobot::health() const { return robot_.health(); }
HalClock TrackingRobot::clock() const { return robot_.clock(); }
void TrackingRobot::Interrupt() noexcept { robot_.Interrupt(); }
void TrackingRobot::Record() {
  const nav::Pose2 odo = robot_.odometry_pose();
  odometry_W_.emplace_back(odo.x_m, odo.y_m);
  if (after_motion_) after_motion_();
}

NavigationLog::NavigationLog(OutputDir* out, const nav::PinholeCamera& camera, int plan_downsample,
                             bool panels)
    : out_(out), camera_(camera), plan_downsample_(plan_downsample), panels_(panels) {}

nlohmann::json& NavigationLog::Add(const CycleRecord& record) {
  nlohmann::json c = CycleJson(record);
  last_panels_png_.clear();
  if (!record.aim_is_goal) aims_W_.push_back(record.aim_W);
  if (!record.frame2.image.empty()) {
    for (const auto& [stage, ms] : record.stage_ms) stage_samples_[stage].push_back(ms);
    if (panels_ && out_ != nullptr) {
      char folder[32];
      std::snprintf(folder, sizeof folder, "cycles/%02d", record.index);
      std::vector<cv::Mat> images;
      std::vector<std::string> captions;
      for (const auto& [caption, image] : CyclePanels(record, camera_, plan_downsample_)) {
        std::string file = caption;
        std::replace(file.begin(), file.end(), ' ', '_');
        const std::string relative = std::string(folder) + "/" + file + ".png";
        std::string png = EncodeImage(relative, image);
        out_->Write(relative, png);
        last_panels_png_.emplace_back(caption, std::move(png));
        images.push_back(image);
        captions.push_back(caption);
      }
      const std::string sheet = std::string(folder) + "/panels.png";
      WriteImage(*out_, sheet, ContactSheet(images, captions, kPanelColumns));
      c["panels"] = sheet;
    }
  }
  planned_W_.insert(planned_W_.end(), record.waypoints_W.begin(), record.waypoints_W.end());
  cycles_.push_back(std::move(c));
  return cycles_.back();
}

nlohmann::json NavigationLog::Metrics(const NavigationResult& result, const TrackingRobot& robot,
                                      double wall_time_s) const {
  nlohmann::json stage_time_ms = nlohmann::json::object();
  for (const auto& [stage, samples] : stage_samples_) stage_time_ms[stage] = Median(samples);
  nlohmann::json metrics = {{"outcome", ToString(result.outcome)},
                            {"cycles", result.cycles},
                            {"bumps", result.bumps},
                            {"odometry_path_length_m", PolylineLength_m(robot.odometry_W())},
                            {"final_odometry_W", Pose2Json(robot.odometry_pose())},
                            {"final_pose_W", Pose2Json(result.final_pose_W)},
                            {"wall_time_s", wall_time_s},
                            {"stage_time_ms", stage_time_ms},
                            {"cycle_metrics", cycles_}};
  if (!result.status.ok()) metrics["fault"] = result.status.message;
  return metrics;
}

cv::Mat MemoryMapPicture(const FloorMemory& memory, const std::vector<Eigen::Vector2d>& odometry_W,
                         const std::vector<Eigen::Vector2d>& planned_W,
                         const std::vector<Eigen::Vector2d>& aims_W, const Eigen::Vector2d& goal_W,
                         double pixels_per_m) {
  Eigen::AlignedBox2d box(goal_W);
  for (const auto* points : {&odometry_W, &planned_W, &aims_W}) {
    for (const Eigen::Vector2d& p : *points) box.extend(p);
  }
  const cv::Mat& states = memory.states();
  for (int y = 0; y < states.rows; ++y) {
    for (int x = 0; x < states.cols; ++x) {
      if (states.at<std::uint8_t>(y, x) != static_cast<std::uint8_t>(FloorCellState::kUnknown)) {
        box.extend(memory.CentreOf(FloorCell{x, y}));
      }
    }
  }
  box.min().array() -= kMemoryMapMargin_m;
  box.max().array() += kMemoryMapMargin_m;
  const cv::Size size(static_cast<int>(std::ceil(box.sizes().x() * pixels_per_m)),
                      static_cast<int>(std::ceil(box.sizes().y() * pixels_per_m)));
  cv::Mat out(size, CV_8UC3, cv::Scalar(kUnknownColour));
  auto to_px = [&](const Eigen::Vector2d& p) {
    return cv::Point(static_cast<int>(std::lround((p.x() - box.min().x()) * pixels_per_m)),
                     static_cast<int>(std::lround((box.max().y() - p.y()) * pixels_per_m)));
  };
  const double half_cell_m = 0.5 * memory.options().cell_m;
  for (int y = 0; y < states.rows; ++y) {
    for (int x = 0; x < states.cols; ++x) {
      const auto state = static_cast<FloorCellState>(states.at<std::uint8_t>(y, x));
      if (state == FloorCellState::kUnknown) continue;
      const Eigen::Vector2d c = memory.CentreOf(FloorCell{x, y});
      const cv::Rect cell(to_px(c + Eigen::Vector2d(-half_cell_m, half_cell_m)),
                          to_px(c + Eigen::Vector2d(half_cell_m, -half_cell_m)));
      out(cell & cv::Rect(0, 0, out.cols, out.rows)) =
          state == FloorCellState::kFree ? kFreeColour : kObstacleColour;
    }
  }
  for (size_t i = 1; i < odometry_W.size(); ++i) {
    cv::line(out, to_px(odometry_W[i - 1]), to_px(odometry_W[i]), kOdometryColour, 2, cv::LINE_AA);
  }
  for (const Eigen::Vector2d& p : planned_W) cv::circle(out, to_px(p), 2, kPlanColour, cv::FILLED);
  for (const Eigen::Vector2d& a : aims_W) {
    cv::drawMarker(out, to_px(a), kAimColour, cv::MARKER_DIAMOND, 10, 2);
  }
  if (!odometry_W.empty()) cv::circle(out, to_px(odometry_W.front()), 5, kStartColour, 2);
  cv::drawMarker(out, to_px(goal_W), kGoalColour, cv::MARKER_CROSS, 14, 2);
  return out;
}

std::string XmlEscape(std::string_view text) {
  std::string out;
  out.reserve(text.size());
  for (const char c : text) {
    switch (c) {
      case '&':
        out += "&amp;";
        break;
      case '<':
        out += "&lt;";
        break;
      case '>':
        out += "&gt;";
        break;
      case '"':
        out += "&quot;";
        break;
      case '\'':
        out += "&apos;";
        break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 && c != '\t' && c != '\n' && c != '\r') {
          out += '?';
        } else {
          out += c;
        }
    }
  }
  return out;
}

std::string RunReportHtml(const nlohmann::json& metrics, const std::string& title,
                          const std::string& headline, const std::vector<std::string>& summary_keys,
                          const std::string& figures) {
  std::ostringstream html;
  html << "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">\n<title>"
       << XmlEscape(title) << "</title>\n<style>\n"
       << "body{font-family:sans-serif;margin:1.5em;background:#fafafa;color:#222}\n"
       << "table{border-collapse:collapse;margin:0.5em 0}td,th{border:1px solid #bbb;"
          "padding:2px 8px;text-align:right}th{background:#eee}\n"
       << ".ok{color:#070}.bad{color:#b00}img{max-width:100%;image-rendering:pixelated}\n"
       << "section{margin:1.5em 0;padding-top:0.5em;border-top:1px solid #ccc}\n"
       << ".maps{display:flex;gap:1em}.maps figure{margin:0;flex:1}figcaption{font-size:90%}\n"
          "</style></head>"
          "<body>\n";
  html << "<h1>" << XmlEscape(title) << "</h1>\n" << headline << "\n<table>\n";
  for (const std::string& key : summary_keys) {
    html << "<tr><th>" << key << "</th><td>"
         << Cell(metrics.contains(key) ? metrics[key] : nlohmann::json()) << "</td></tr>\n";
  }
  html << "</table>\n" << figures;
  html << "<h2>Stage times (median per imaging cycle, ms)</h2>\n<table><tr>";
  for (const auto& [stage, ms] : metrics["stage_time_ms"].items())
    html << "<th>" << stage << "</th>";
  html << "</tr><tr>";
  for (const auto& [stage, ms] : metrics["stage_time_ms"].items())
    html << "<td>" << Cell(ms) << "</td>";
  html << "</tr></table>\n";
  CycleSections(html, metrics["cycle_metrics"]);
  html << "</body></html>\n";
  return html.str();
}

}  // namespace fbn::robot
