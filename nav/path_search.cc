#include "nav/path_search.h"

#include <cmath>
#include <cstdlib>
#include <numbers>

namespace fbn::nav {
namespace {

// The eight neighbours counter-clockwise in image axes from +x (0 = +x, 2 = +y).
constexpr int kDx[8] = {1, 1, 0, -1, -1, -1, 0, 1};
constexpr int kDy[8] = {0, 1, 1, 1, 0, -1, -1, -1};
// |J| below this fraction of the source's current counts as no direction.
constexpr double kNoDirectionCurrent_A = 1e-14;
// The line follows only cells carrying more than this current (the source injects 1 A): dead
// ends carry none but the solver's error, and following it would lead into them.
constexpr double kMinFollowedCurrent_A = 1e-6;

Eigen::Vector2d UnitCurrent(const DynamicField& field, GridCell c) {
  const Eigen::Vector2d j(field.current_x.at<double>(c.y, c.x),
                          field.current_y.at<double>(c.y, c.x));
  const double n = j.norm();
  return n > kNoDirectionCurrent_A ? Eigen::Vector2d(j / n) : Eigen::Vector2d::Zero();
}

}  // namespace

FieldLine TraceFieldLine(const DynamicField& field, const cv::Mat& conductivity, GridCell source,
                         GridCell drain, const PathSearchOptions& options) {
  FieldLine line;
  line.cells.push_back(source);
  const auto phi = [&](GridCell c) { return field.potential.at<double>(c.y, c.x); };
  const auto usable = [&](GridCell from, GridCell to) {
    if (!IsValidStep(conductivity, from, to) || !field.in_field.at<std::uint8_t>(to.y, to.x)) {
      return false;
    }
    const double j =
        std::hypot(field.current_x.at<double>(to.y, to.x), field.current_y.at<double>(to.y, to.x));
    return phi(to) < phi(from) && (to == drain || j > kMinFollowedCurrent_A);
  };
  GridCell c = source;
  const size_t max_steps = static_cast<size_t>(conductivity.total());
  while (!(c == drain)) {
    if (line.cells.size() > max_steps) {
      line.status = PlanStatus::kNotConverged;
      return line;
    }
    const Eigen::Vector2d j = UnitCurrent(field, c);
    int best = -1;
    double best_score = -1e300;
    if (j.squaredNorm() > 0.0) {
      const double angle = std::atan2(j.y(), j.x());
      const int sector =
          (static_cast<int>(std::lround(angle / (std::numbers::pi / 4.0))) % 8 + 8) % 8;
      for (int k = sector - 1; k <= sector + 1; ++k) {
        const int m = (k + 8) % 8;
        const GridCell n{c.x + kDx[m], c.y + kDy[m]};
        if (!usable(c, n)) continue;
        const Eigen::Vector2d step = Eigen::Vector2d(kDx[m], kDy[m]).normalized();
        const double score = j.dot(UnitCurrent(field, n)) + options.alignment_weight * j.dot(step);
        if (score > best_score) {
          best_score = score;
          best = m;
        }
      }
    }
    if (best < 0) {  // steepest descent of φ
      for (int m = 0; m < 8; ++m) {
        const GridCell n{c.x + kDx[m], c.y + kDy[m]};
        if (!usable(c, n)) continue;
        const double slope = (phi(c) - phi(n)) / std::hypot(kDx[m], kDy[m]);
        if (slope > best_score) {
          best_score = slope;
          best = m;
        }
      }
    }
    if (best < 0) {
      line.status = PlanStatus::kNotConverged;
      return line;
    }
    c = {c.x + kDx[best], c.y + kDy[best]};
    line.cells.push_back(c);
  }
  line.status = PlanStatus::kOk;
  return line;
}

std::vector<size_t> SegmentTurningIndices(const std::vector<GridCell>& line,
                                          double deviation_threshold_cells) {
  std::vector<size_t> turns;
  if (line.empty()) return turns;
  turns.push_back(0);
  size_t start = 0;
  for (size_t i = start + 2; i < line.size(); ++i) {
    // RMS distance of the segment's points from the chord start → i.
    const Eigen::Vector2d a(line[start].x, line[start].y), b(line[i].x, line[i].y);
    const Eigen::Vector2d d = (b - a).normalized();
    double sum2 = 0.0;
    for (size_t k = start; k <= i; ++k) {
      const Eigen::Vector2d p = Eigen::Vector2d(line[k].x, line[k].y) - a;
      const double dist = d.x() * p.y() - d.y() * p.x();
      sum2 += dist * dist;
    }
    if (std::sqrt(sum2 / static_cast<double>(i - start + 1)) > deviation_threshold_cells) {
      start = i - 1;
      turns.push_back(start);
    }
  }
  if (turns.back() != line.size() - 1) turns.push_back(line.size() - 1);
  return turns;
}

std::vector<GridCell> DigitalSegment(GridCell a, GridCell b) {
  std::vector<GridCell> cells;
  const int dx = std::abs(b.x - a.x), dy = -std::abs(b.y - a.y);
  const int sx = a.x < b.x ? 1 : -1, sy = a.y < b.y ? 1 : -1;
  int err = dx + dy;
  GridCell c = a;
  for (;;) {
    cells.push_back(c);
    if (c == b) break;
    const int e2 = 2 * err;
    if (e2 >= dy) {
      err += dy;
      c.x += sx;
    }
    if (e2 <= dx) {
      err += dx;
      c.y += sy;
    }
  }
  return cells;
}

bool LineOfSightFree(const cv::Mat& conductivity, GridCell a, GridCell b) {
  const std::vector<GridCell> cells = DigitalSegment(a, b);
  if (!IsConducting(conductivity, cells.front())) return false;
  for (size_t i = 1; i < cells.size(); ++i) {
    if (!IsValidStep(conductivity, cells[i - 1], cells[i])) return false;
  }
  return true;
}

DrivenPath StraightenPath(const cv::Mat& conductivity, const std::vector<GridCell>& line,
                          const std::vector<size_t>& turning_indices) {
  DrivenPath path;
  if (line.empty()) return path;
  // Candidates: the turning points and every field-line point, farthest first; a turning point
  // wins over a plain point at the same index. Scanning back from the goal finds the farthest
  // visible point, which also cuts the detours of a field line that runs on past an obstacle.
  std::vector<std::uint8_t> is_turn(line.size(), 0);
  for (size_t t : turning_indices) is_turn[t] = 1;
  size_t cur = 0;
  path.turning_points.push_back(line.front());
  path.points.push_back(line.front());
  while (cur + 1 < line.size()) {
    size_t target = cur + 1;  // adjacent on a valid path: always visible
    for (size_t k = line.size() - 1; k > cur + 1; --k) {
      if (LineOfSightFree(conductivity, line[cur], line[k])) {
        target = k;
        break;
      }
    }
    const std::vector<GridCell> seg = DigitalSegment(line[cur], line[target]);
    path.points.insert(path.points.end(), seg.begin() + 1, seg.end());
    path.turning_points.push_back(line[target]);
    cur = target;
  }
  return path;
}

std::optional<std::vector<MotionCommand>> TurningPointsToCommands(
    const std::vector<GridCell>& turning_points, const PixelToFloor& pixel_to_floor,
    double initial_heading_rad) {
  std::vector<Eigen::Vector2d> floor_B;
  for (const GridCell& c : turning_points) {
    const std::optional<Eigen::Vector2d> p = pixel_to_floor(Eigen::Vector2d(c.x, c.y));
    if (!p) return std::nullopt;
    floor_B.push_back(*p);
  }
  std::vector<MotionCommand> commands;
  double heading = initial_heading_rad;
  for (size_t i = 1; i < floor_B.size(); ++i) {
    const Eigen::Vector2d d = floor_B[i] - floor_B[i - 1];
    const double distance_m = d.norm();
    if (distance_m == 0.0) continue;
    const double target = std::atan2(d.y(), d.x());
    const double turn = std::remainder(target - heading, 2.0 * std::numbers::pi);
    if (turn != 0.0) commands.push_back({MotionCommand::Kind::kRotate, turn});
    commands.push_back({MotionCommand::Kind::kTranslate, distance_m});
    heading = target;
  }
  return commands;
}

}  // namespace fbn::nav
