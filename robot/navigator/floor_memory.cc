#include "robot/navigator/floor_memory.h"

#include <algorithm>
#include <cmath>
#include <deque>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <opencv2/imgproc.hpp>

namespace fbn::robot {
namespace {

FloorCellState StateOf(int score, int obstacle_score) {
  return score >= obstacle_score ? FloorCellState::kObstacle
                                 : (score < 0 ? FloorCellState::kFree : FloorCellState::kUnknown);
}

}  // namespace

std::string FloorMemoryOptions::Problems() const {
  std::ostringstream p;
  if (!(cell_m > 0.0) || !std::isfinite(cell_m)) {
    p << "cell_m must be finite and > 0, is " << cell_m << "\n";
  }
  if (!(extent_m >= cell_m) || !std::isfinite(extent_m)) {
    p << "extent_m must be finite and >= cell_m, is " << extent_m << "\n";
  } else if (cell_m > 0.0 && extent_m / cell_m > 4096.0) {
    p << "extent_m / cell_m must be at most 4096, is " << extent_m / cell_m << "\n";
  }
  if (obstacle_gain < 1) p << "obstacle_gain must be >= 1, is " << obstacle_gain << "\n";
  if (free_gain < 1) p << "free_gain must be >= 1, is " << free_gain << "\n";
  if (max_score < 1) p << "max_score must be >= 1, is " << max_score << "\n";
  if (obstacle_score < 1 || obstacle_score > max_score) {
    p << "obstacle_score must lie in [1, max_score], is " << obstacle_score << "\n";
  }
  return p.str();
}

nav::GridCell FloorWindow::CellOf(const Eigen::Vector2d& p_W) const {
  return {static_cast<int>(std::floor((p_W.x() + half_extent_m) / cell_m)) - origin.x,
          static_cast<int>(std::floor((p_W.y() + half_extent_m) / cell_m)) - origin.y};
}

Eigen::Vector2d FloorWindow::CentreOf(nav::GridCell cell) const {
  return {(origin.x + cell.x + 0.5) * cell_m - half_extent_m,
          (origin.y + cell.y + 0.5) * cell_m - half_extent_m};
}

bool FloorWindow::Contains(nav::GridCell cell) const {
  return cell.x >= 0 && cell.y >= 0 && cell.x < conductivity.cols && cell.y < conductivity.rows;
}

FloorMemory::FloorMemory(const FloorMemoryOptions& options) : options_(options) {
  const std::string problems = options.Problems();
  if (!problems.empty()) throw std::invalid_argument("bad FloorMemoryOptions:\n" + problems);
  size_ = static_cast<int>(std::ceil(options.extent_m / options.cell_m));
  score_ = cv::Mat(size_, size_, CV_32SC1, cv::Scalar(0));
  state_ = cv::Mat(size_, size_, CV_8UC1, cv::Scalar(0));
}

std::optional<FloorCell> FloorMemory::CellOf(const Eigen::Vector2d& p_W) const {
  const double half = 0.5 * size_ * options_.cell_m;
  const double x = std::floor((p_W.x() + half) / options_.cell_m);
  const double y = std::floor((p_W.y() + half) / options_.cell_m);
  if (!(x >= 0.0 && y >= 0.0 && x < size_ && y < size_)) return std::nullopt;
  return FloorCell{static_cast<int>(x), static_cast<int>(y)};
}

Eigen::Vector2d FloorMemory::CentreOf(FloorCell cell) const {
  const double half = 0.5 * size_ * options_.cell_m;
  return {(cell.x + 0.5) * options_.cell_m - half, (cell.y + 0.5) * options_.cell_m - half};
}

void FloorMemory::Touch(FloorCell cell) {
  if (!observed_) {
    min_seen_ = max_seen_ = cell;
    observed_ = true;
    return;
  }
  min_seen_ = {std::min(min_seen_.x, cell.x), std::min(min_seen_.y, cell.y)};
  max_seen_ = {std::max(max_seen_.x, cell.x), std::max(max_seen_.y, cell.y)};
}

void FloorMemory::SetScore(FloorCell cell, int score) {
  score = std::clamp(score, -options_.max_score, options_.max_score);
  score_.at<int>(cell.y, cell.x) = score;
  state_.at<std::uint8_t>(cell.y, cell.x) =
      static_cast<std::uint8_t>(StateOf(score, options_.obstacle_score));
  Touch(cell);
}

void FloorMemory::Observe(const std::vector<Eigen::Vector2d>& free_W,
                          const std::vector<Eigen::Vector2d>& obstacle_W) {
  // 0 no verdict, 1 free, 2 obstacle: this cycle's verdict per cell.
  cv::Mat verdict(size_, size_, CV_8UC1, cv::Scalar(0));
  std::vector<FloorCell> touched;
  auto mark = [&](const Eigen::Vector2d& p, std::uint8_t v) {
    const std::optional<FloorCell> c = CellOf(p);
    if (!c) return;
    std::uint8_t& slot = verdict.at<std::uint8_t>(c->y, c->x);
    if (slot == 0) touched.push_back(*c);
    slot = std::max(slot, v);
  };
  for (const Eigen::Vector2d& p : free_W) mark(p, 1);
  for (const Eigen::Vector2d& p : obstacle_W) mark(p, 2);
  for (const FloorCell& c : touched) {
    const int delta =
        verdict.at<std::uint8_t>(c.y, c.x) == 2 ? options_.obstacle_gain : -options_.free_gain;
    SetScore(c, score_.at<int>(c.y, c.x) + delta);
  }
}

void FloorMemory::MarkBump(const Eigen::Vector2d& contact_W) {
  if (const std::optional<FloorCell> c = CellOf(contact_W)) SetScore(*c, options_.max_score);
}

void FloorMemory::MarkSwept(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W,
                            double radius_m) {
  const Eigen::Vector2d lo = a_W.cwiseMin(b_W).array() - radius_m;
  const Eigen::Vector2d hi = a_W.cwiseMax(b_W).array() + radius_m;
  const std::optional<FloorCell> c0 = CellOf(lo), c1 = CellOf(hi);
  const FloorCell from{c0 ? c0->x : 0, c0 ? c0->y : 0};
  const FloorCell to{c1 ? c1->x : size_ - 1, c1 ? c1->y : size_ - 1};
  for (int y = from.y; y <= to.y; ++y) {
    for (int x = from.x; x <= to.x; ++x) {
      if (SegmentDistance2(a_W, b_W, CentreOf({x, y})) <= radius_m * radius_m) {
        SetScore({x, y}, -options_.max_score);
      }
    }
  }
}

FloorCellState FloorMemory::State(const Eigen::Vector2d& p_W) const {
  const std::optional<FloorCell> c = CellOf(p_W);
  return c ? static_cast<FloorCellState>(state_.at<std::uint8_t>(c->y, c->x))
           : FloorCellState::kUnknown;
}

FloorWindow FloorMemory::ConductivityWindow(const Eigen::Vector2d& a_W, const Eigen::Vector2d& b_W,
                                            double margin_m, double clearance_m,
                                            double unknown_conductivity) const {
  if (!(unknown_conductivity >= nav::kBlockedConductivity && unknown_conductivity <= 1.0)) {
    throw std::invalid_argument("ConductivityWindow: unknown_conductivity outside [0.5, 1]");
  }
  const double half = 0.5 * size_ * options_.cell_m;
  auto index = [&](double v) {
    return std::clamp(static_cast<int>(std::floor((v + half) / options_.cell_m)), 0, size_ - 1);
  };
  const int margin = static_cast<int>(std::ceil(margin_m / options_.cell_m));
  int x0 = std::min(index(a_W.x()), index(b_W.x())), x1 = std::max(index(a_W.x()), index(b_W.x()));
  int y0 = std::min(index(a_W.y()), index(b_W.y())), y1 = std::max(index(a_W.y()), index(b_W.y()));
  if (observed_) {
    x0 = std::min(x0, min_seen_.x);
    y0 = std::min(y0, min_seen_.y);
    x1 = std::max(x1, max_seen_.x);
    y1 = std::max(y1, max_seen_.y);
  }
  x0 = std::max(0, x0 - margin);
  y0 = std::max(0, y0 - margin);
  x1 = std::min(size_ - 1, x1 + margin);
  y1 = std::min(size_ - 1, y1 + margin);

  FloorWindow w;
  w.origin = {x0, y0};
  w.cell_m = options_.cell_m;
  w.half_extent_m = half;
  const cv::Rect rect(x0, y0, x1 - x0 + 1, y1 - y0 + 1);
  const cv::Mat states = state_(rect);
  cv::Mat obstacles = states == static_cast<int>(FloorCellState::kObstacle);
  // The disc of cell offsets whose centres lie within clearance_m.
  const int r = static_cast<int>(std::floor(clearance_m / options_.cell_m));
  cv::Mat kernel(2 * r + 1, 2 * r + 1, CV_8UC1, cv::Scalar(0));
  const double r2 = (clearance_m / options_.cell_m) * (clearance_m / options_.cell_m);
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (double(dx) * dx + double(dy) * dy <= r2) kernel.at<std::uint8_t>(dy + r, dx + r) = 1;
    }
  }
  cv::Mat blocked;
  cv::dilate(obstacles, blocked, kernel, cv::Point(-1, -1), 1, cv::BORDER_CONSTANT, cv::Scalar(0));
  w.conductivity = cv::Mat(rect.size(), CV_64FC1);
  for (int y = 0; y < rect.height; ++y) {
    const std::uint8_t* s = states.ptr<std::uint8_t>(y);
    const std::uint8_t* b = blocked.ptr<std::uint8_t>(y);
    double* out = w.conductivity.ptr<double>(y);
    for (int x = 0; x < rect.width; ++x) {
      out[x] =
          b[x] ? 0.0
               : (s[x] == static_cast<std::uint8_t>(FloorCellState::kFree) ? 1.0
                                                                           : unknown_conductivity);
    }
  }
  return w;
}

double SegmentDistance2(const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                        const Eigen::Vector2d& q) {
  const Eigen::Vector2d ab = b - a;
  const double len2 = ab.squaredNorm();
  const double t = len2 > 0.0 ? std::clamp((q - a).dot(ab) / len2, 0.0, 1.0) : 0.0;
  return (a + t * ab - q).squaredNorm();
}

void ForEachReachable(const cv::Mat& grid, nav::GridCell start,
                      const std::function<bool(nav::GridCell)>& visit) {
  if (!nav::IsConducting(grid, start)) return;
  cv::Mat seen(grid.size(), CV_8UC1, cv::Scalar(0));
  std::deque<nav::GridCell> queue{start};
  seen.at<std::uint8_t>(start.y, start.x) = 1;
  while (!queue.empty()) {
    const nav::GridCell c = queue.front();
    queue.pop_front();
    if (!visit(c)) return;
    for (int dy = -1; dy <= 1; ++dy) {
      for (int dx = -1; dx <= 1; ++dx) {
        const nav::GridCell n{c.x + dx, c.y + dy};
        if ((dx == 0 && dy == 0) || !nav::IsConducting(grid, n)) continue;
        if (seen.at<std::uint8_t>(n.y, n.x) || !nav::IsValidStep(grid, c, n)) continue;
        seen.at<std::uint8_t>(n.y, n.x) = 1;
        queue.push_back(n);
      }
    }
  }
}

bool Connected(const cv::Mat& grid, nav::GridCell start, nav::GridCell goal) {
  if (!nav::IsConducting(grid, goal)) return false;
  bool found = false;
  ForEachReachable(grid, start, [&](nav::GridCell c) { return !(found = c == goal); });
  return found;
}

FloorMemory FloorMemory::KeepingObstacles(
    const std::function<bool(const Eigen::Vector2d&)>& keep) const {
  FloorMemory copy = *this;
  copy.score_ = score_.clone();
  copy.state_ = state_.clone();
  for (int y = 0; y < size_; ++y) {
    for (int x = 0; x < size_; ++x) {
      if (copy.state_.at<std::uint8_t>(y, x) !=
          static_cast<std::uint8_t>(FloorCellState::kObstacle))
        continue;
      if (keep(CentreOf({x, y}))) continue;
      copy.score_.at<std::int32_t>(y, x) = 0;
      copy.state_.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(FloorCellState::kUnknown);
    }
  }
  return copy;
}

MemoryGrid MemoryGridBetween(const FloorMemory& memory, const Eigen::Vector2d& a_W,
                             const Eigen::Vector2d& b_W, double clearance_m, double margin_m,
                             double unknown_conductivity, double b_radius_m) {
  MemoryGrid g{memory.ConductivityWindow(a_W, b_W, margin_m, clearance_m, unknown_conductivity),
               std::nullopt, std::nullopt};
  const FloorWindow& w = g.window;
  const int reach = static_cast<int>(std::ceil(std::max(clearance_m, 0.0) / w.cell_m)) + 1;
  g.start = NearestConducting(w.conductivity, w.CellOf(a_W), reach);
  g.goal = NearestConducting(w.conductivity, w.CellOf(b_W),
                             static_cast<int>(std::ceil(b_radius_m / w.cell_m)));
  return g;
}

MemoryVerdict JudgeEnclosure(const FloorMemory& memory, const Eigen::Vector2d& a_W,
                             const Eigen::Vector2d& b_W, double clearance_m, double margin_m,
                             double unknown_conductivity, double b_radius_m) {
  const MemoryGrid g =
      MemoryGridBetween(memory, a_W, b_W, clearance_m, margin_m, unknown_conductivity, b_radius_m);
  if (!g.start || !g.goal) return MemoryVerdict::kNoJudgement;
  return Connected(g.window.conductivity, *g.start, *g.goal) ? MemoryVerdict::kWay
                                                             : MemoryVerdict::kEnclosed;
}

std::optional<nav::GridCell> NearestConducting(const cv::Mat& grid, nav::GridCell cell,
                                               int max_cells) {
  std::optional<nav::GridCell> best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (int dy = -max_cells; dy <= max_cells; ++dy) {
    for (int dx = -max_cells; dx <= max_cells; ++dx) {
      const double d2 = double(dx) * dx + double(dy) * dy;
      if (d2 > double(max_cells) * max_cells || d2 >= best_d2) continue;
      const nav::GridCell c{cell.x + dx, cell.y + dy};
      if (!nav::IsConducting(grid, c)) continue;
      best = c;
      best_d2 = d2;
    }
  }
  return best;
}

}  // namespace fbn::robot
