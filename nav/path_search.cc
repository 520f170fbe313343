#include "nav/path_search.h"

#include <algorithm>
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

double CurrentMagnitude(const DynamicField& field, GridCell c) {
  return std::hypot(field.current_x.at<double>(c.y, c.x), field.current_y.at<double>(c.y, c.x));
}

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
    const double here = std::max(CurrentMagnitude(field, c), kNoDirectionCurrent_A);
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
        const double score = j.dot(UnitCurrent(field, n)) + options.alignment_weight * j.dot(step) +
                             options.strength_weight * CurrentMagnitude(field, n) / here;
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

namespace {

/// Bresenham's walk from a to b: visit(c) for every cell c of the digital segment in order, a
/// first and b last (consecutive cells 8-adjacent), until visit returns false. Returns whether
/// the walk reached b.
template <typename Visit>
bool WalkDigitalSegment(GridCell a, GridCell b, const Visit& visit) {
  const int dx = std::abs(b.x - a.x), dy = -std::abs(b.y - a.y);
  const int sx = a.x < b.x ? 1 : -1, sy = a.y < b.y ? 1 : -1;
  int err = dx + dy;
  GridCell c = a;
  for (;;) {
    if (!visit(c)) return false;
    if (c == b) return true;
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
}

}  // namespace

std::vector<GridCell> DigitalSegment(GridCell a, GridCell b) {
  std::vector<GridCell> cells;
  WalkDigitalSegment(a, b, [&](GridCell c) {
    cells.push_back(c);
    return true;
  });
  return cells;
}

bool LineOfSightFree(const cv::Mat& conductivity, GridCell a, GridCell b) {
  // DigitalSegment's walk, each step tested as it is taken (no cell list). Consecutive cells are
  // 8-adjacent and the previous one conducts, so IsValidStep reduces to the new cell conducting
  // and, for a diagonal step, both orthogonal neighbours conducting.
  GridCell from = a;
  return WalkDigitalSegment(a, b, [&](GridCell c) {
    if (!IsConducting(conductivity, c)) return false;
    const bool diagonal = c.x != from.x && c.y != from.y;
    if (diagonal &&
        !(IsConducting(conductivity, {c.x, from.y}) && IsConducting(conductivity, {from.x, c.y}))) {
      return false;
    }
    from = c;
    return true;
  });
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

namespace {

double Octile(GridCell a, GridCell b) {
  const int dx = std::abs(a.x - b.x), dy = std::abs(a.y - b.y);
  return std::max(dx, dy) + (std::sqrt(2.0) - 1.0) * std::min(dx, dy);
}

// Shortening below this (cells) does not count as progress.
constexpr double kMinShortening_cells = 1e-9;
// Cells of a segment tried as p in the pair search (evenly spaced).
constexpr size_t kMaxPairSamples = 48;

}  // namespace

DrivenPath TightenPath(const cv::Mat& conductivity, const std::vector<GridCell>& vertices,
                       int max_passes) {
  std::vector<GridCell> v = vertices;
  for (int pass = 0; pass < max_passes; ++pass) {
    bool changed = false;
    for (size_t i = 1; i + 1 < v.size(); ++i) {
      const GridCell a = v[i - 1], b = v[i], c = v[i + 1];
      const double before = Octile(a, b) + Octile(b, c);
      if (LineOfSightFree(conductivity, a, c)) {
        v.erase(v.begin() + static_cast<long>(i));
        --i;
        changed = true;
        continue;
      }
      const std::vector<GridCell> ab = DigitalSegment(a, b), bc = DigitalSegment(b, c);
      // Pair (p on AB, q on BC): p sampled from A towards B, q the cell of BC nearest C that p
      // sees (with a→p and q→c free too).
      double best = before - kMinShortening_cells;
      GridCell best_p = b, best_q = b;
      const size_t step = std::max<size_t>(1, ab.size() / kMaxPairSamples);
      for (size_t k = 0; k < ab.size(); k += step) {
        const GridCell p = ab[k];
        for (size_t m = bc.size(); m-- > 0;) {
          const GridCell q = bc[m];
          const double len = Octile(a, p) + Octile(p, q) + Octile(q, c);
          if (len >= best) continue;
          // The digital segments a→p and q→c need not be the prefix and suffix of a→b, b→c.
          if (LineOfSightFree(conductivity, p, q) && LineOfSightFree(conductivity, a, p) &&
              LineOfSightFree(conductivity, q, c)) {
            best = len;
            best_p = p;
            best_q = q;
            break;
          }
        }
      }
      if (best_p == b && best_q == b) continue;
      std::vector<GridCell> replacement;
      if (!(best_p == a)) replacement.push_back(best_p);
      if (!(best_q == c) && !(best_q == best_p)) replacement.push_back(best_q);
      v.erase(v.begin() + static_cast<long>(i));
      v.insert(v.begin() + static_cast<long>(i), replacement.begin(), replacement.end());
      changed = true;
    }
    if (!changed) break;
  }
  DrivenPath path;
  path.turning_points = v;
  path.points.push_back(v.front());
  for (size_t i = 1; i < v.size(); ++i) {
    const std::vector<GridCell> seg = DigitalSegment(v[i - 1], v[i]);
    path.points.insert(path.points.end(), seg.begin() + 1, seg.end());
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
