#include "nav/trap_maps.h"

#include <opencv2/imgproc.hpp>
#include <random>
#include <utility>

namespace fbn::nav {
namespace {

constexpr double kFree = 1.0;
constexpr double kBlocked = 0.0;

cv::Mat Open(int w, int h) { return cv::Mat(h, w, CV_64FC1, cv::Scalar(kFree)); }

void Block(cv::Mat& m, int x0, int y0, int x1, int y1) {  // inclusive rectangle
  cv::rectangle(m, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(kBlocked), cv::FILLED);
}

// A U opening away from the start (towards +y): start below, goal inside the cup... the classic
// trap is the start inside the cup with the goal beyond its bottom.
TrapMap UShape(int size, int cup, int wall) {
  TrapMap t;
  t.name = "u_shape_" + std::to_string(size) + "_" + std::to_string(cup);
  t.conductivity = Open(size, size);
  const int c = size / 2, top = size / 3;
  Block(t.conductivity, c - cup, top, c + cup, top + wall - 1);        // bottom of the U
  Block(t.conductivity, c - cup, top, c - cup + wall - 1, top + cup);  // left arm
  Block(t.conductivity, c + cup - wall + 1, top, c + cup, top + cup);  // right arm
  t.start = {c, top + cup / 2 + wall};
  t.goal = {c, top / 3};
  t.potential_field_trap = true;
  return t;
}

TrapMap Pocket(int size, int depth) {
  TrapMap t;
  t.name = "concave_pocket_" + std::to_string(size) + "_" + std::to_string(depth);
  t.conductivity = Open(size, size);
  const int c = size / 2;
  // An L-shaped pocket between start and goal: the goal is straight to the right, a wall with a
  // back plate in between.
  Block(t.conductivity, c, c - depth, c + 1, c + depth);
  Block(t.conductivity, c - depth, c - depth, c, c - depth + 1);
  Block(t.conductivity, c - depth, c + depth - 1, c, c + depth);
  t.start = {c - depth / 2, c};
  t.goal = {size - 1 - size / 8, c};
  t.potential_field_trap = true;
  return t;
}

TrapMap Spiral(int size, int gap) {
  TrapMap t;
  t.name = "spiral_" + std::to_string(size);
  t.conductivity = Open(size, size);
  // A square spiral wall, one cell thick, gap free cells between its turns; the way in is at
  // the bottom left, the goal at the centre.
  const int s = gap + 1;
  int l = 2, top = 2, r = size - 3, b = size - 3;
  std::vector<cv::Point> wall{{l, b}};
  while (r - l > 2 * s && b - top > 2 * s) {
    wall.push_back({l, top});
    wall.push_back({r, top});
    wall.push_back({r, b});
    wall.push_back({l + s, b});
    l += s;
    top += s;
    r -= s;
    b -= s;
  }
  cv::polylines(t.conductivity, wall, false, cv::Scalar(kBlocked), 1, cv::LINE_4);
  t.start = {0, size - 1};
  t.goal = {(l + r) / 2, (top + b) / 2};
  t.potential_field_trap = true;
  return t;
}

TrapMap NarrowGap(int size, int gap, int offset) {
  TrapMap t;
  t.name = "narrow_gap_" + std::to_string(size) + "_" + std::to_string(gap) + "_" +
           std::to_string(offset);
  t.conductivity = Open(size, size);
  const int c = size / 2;
  Block(t.conductivity, c, 0, c + 1, size - 1);
  const int gy = c + offset;
  for (int y = gy; y < gy + gap; ++y) {
    t.conductivity.at<double>(y, c) = kFree;
    t.conductivity.at<double>(y, c + 1) = kFree;
  }
  t.start = {size / 8, c};
  t.goal = {size - 1 - size / 8, c};
  t.potential_field_trap = offset != 0;
  return t;
}

TrapMap Maze(int cells, int corridor, std::uint32_t seed) {
  TrapMap t;
  t.name = "maze_" + std::to_string(cells) + "x" + std::to_string(corridor) + "_seed" +
           std::to_string(seed);
  t.conductivity = MakeMaze(cells, cells, corridor, 1, seed);
  t.start = {1, 1};
  t.goal = {t.conductivity.cols - 2, t.conductivity.rows - 2};
  t.potential_field_trap = true;
  return t;
}

TrapMap Corridors(int size, int teeth) {
  TrapMap t;
  t.name = "comb_" + std::to_string(size) + "_" + std::to_string(teeth);
  t.conductivity = Open(size, size);
  // Alternating walls from top and bottom: a serpentine corridor.
  const int spacing = size / (teeth + 1);
  for (int k = 1; k <= teeth; ++k) {
    const int x = k * spacing;
    if (k % 2 == 1) {
      Block(t.conductivity, x, 0, x, size - 4);
    } else {
      Block(t.conductivity, x, 3, x, size - 1);
    }
  }
  t.start = {1, 1};
  t.goal = {size - 2, 1};
  t.potential_field_trap = true;
  return t;
}

TrapMap EnclosedGoal(int size) {
  TrapMap t;
  t.name = "enclosed_goal_" + std::to_string(size);
  t.conductivity = Open(size, size);
  const int c = size / 2;
  Block(t.conductivity, c - 5, c - 5, c + 5, c + 5);
  cv::rectangle(t.conductivity, cv::Point(c - 4, c - 4), cv::Point(c + 4, c + 4), cv::Scalar(kFree),
                cv::FILLED);
  t.start = {2, 2};
  t.goal = {c, c};
  t.solvable = false;
  return t;
}

TrapMap SplitMap(int size, bool diagonal_leak) {
  TrapMap t;
  t.name = std::string("split_") + (diagonal_leak ? "diagonal_" : "") + std::to_string(size);
  t.conductivity = Open(size, size);
  if (diagonal_leak) {
    // A staircase wall whose cells touch only at corners: passable for corner cutters only.
    for (int y = 0; y < size; ++y) t.conductivity.at<double>(y, y) = kBlocked;
  } else {
    Block(t.conductivity, size / 2, 0, size / 2, size - 1);
  }
  t.start = diagonal_leak ? GridCell{size - 2, 1} : GridCell{1, size / 2};
  t.goal = diagonal_leak ? GridCell{1, size - 2} : GridCell{size - 2, size / 2};
  t.solvable = false;
  return t;
}

TrapMap RandomBlocks(int size, double fill, std::uint32_t seed) {
  TrapMap t;
  t.name = "random_blocks_" + std::to_string(size) + "_seed" + std::to_string(seed);
  t.conductivity = Open(size, size);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int y = 0; y < size; ++y) {
    for (int x = 0; x < size; ++x) {
      if (u(rng) < fill) t.conductivity.at<double>(y, x) = kBlocked;
    }
  }
  t.start = {0, 0};
  t.goal = {size - 1, size - 1};
  t.conductivity.at<double>(0, 0) = kFree;
  t.conductivity.at<double>(size - 1, size - 1) = kFree;
  return t;
}

}  // namespace

cv::Mat MakeMaze(int cells_x, int cells_y, int corridor_cells, int wall_cells, std::uint32_t seed) {
  const int pitch = corridor_cells + wall_cells;
  const int w = cells_x * pitch + wall_cells, h = cells_y * pitch + wall_cells;
  cv::Mat m(h, w, CV_64FC1, cv::Scalar(kBlocked));
  const auto open_cell = [&](int cx, int cy) {
    cv::rectangle(m, cv::Point(wall_cells + cx * pitch, wall_cells + cy * pitch),
                  cv::Point(wall_cells + cx * pitch + corridor_cells - 1,
                            wall_cells + cy * pitch + corridor_cells - 1),
                  cv::Scalar(kFree), cv::FILLED);
  };
  std::vector<std::uint8_t> visited(static_cast<size_t>(cells_x) * cells_y, 0);
  std::mt19937 rng(seed);
  std::vector<std::pair<int, int>> stack{{0, 0}};
  visited[0] = 1;
  open_cell(0, 0);
  constexpr int kDx[4] = {1, -1, 0, 0}, kDy[4] = {0, 0, 1, -1};
  while (!stack.empty()) {
    const auto [cx, cy] = stack.back();
    int options[4], n = 0;
    for (int k = 0; k < 4; ++k) {
      const int nx = cx + kDx[k], ny = cy + kDy[k];
      if (nx >= 0 && ny >= 0 && nx < cells_x && ny < cells_y && !visited[ny * cells_x + nx]) {
        options[n++] = k;
      }
    }
    if (n == 0) {
      stack.pop_back();
      continue;
    }
    const int k = options[std::uniform_int_distribution<int>(0, n - 1)(rng)];
    const int nx = cx + kDx[k], ny = cy + kDy[k];
    visited[ny * cells_x + nx] = 1;
    open_cell(nx, ny);
    // Knock down the wall between the two corridor cells.
    const int x0 = wall_cells + std::min(cx, nx) * pitch,
              y0 = wall_cells + std::min(cy, ny) * pitch;
    const int x1 = wall_cells + std::max(cx, nx) * pitch + corridor_cells - 1;
    const int y1 = wall_cells + std::max(cy, ny) * pitch + corridor_cells - 1;
    cv::rectangle(m, cv::Point(x0, y0), cv::Point(x1, y1), cv::Scalar(kFree), cv::FILLED);
    stack.push_back({nx, ny});
  }
  return m;
}

std::vector<TrapMap> MakeTrapSuite() {
  std::vector<TrapMap> suite;
  suite.push_back(UShape(64, 12, 2));
  suite.push_back(UShape(96, 20, 2));
  suite.push_back(UShape(128, 30, 3));
  suite.push_back(Pocket(64, 10));
  suite.push_back(Pocket(96, 18));
  suite.push_back(Pocket(128, 28));
  suite.push_back(Spiral(64, 5));
  suite.push_back(Spiral(96, 6));
  suite.push_back(NarrowGap(64, 1, 20));
  suite.push_back(NarrowGap(96, 2, -30));
  suite.push_back(NarrowGap(96, 1, 0));
  suite.push_back(Maze(10, 3, 1));
  suite.push_back(Maze(16, 2, 2));
  suite.push_back(Maze(20, 1, 3));
  suite.push_back(Maze(31, 1, 4));
  suite.push_back(Corridors(64, 5));
  suite.push_back(Corridors(96, 9));
  suite.push_back(RandomBlocks(64, 0.2, 5));
  suite.push_back(RandomBlocks(96, 0.25, 6));
  suite.push_back(EnclosedGoal(64));
  suite.push_back(SplitMap(64, false));
  suite.push_back(SplitMap(48, true));
  return suite;
}

std::vector<TrapMap> MakeLargeSuite() {
  std::vector<TrapMap> suite;
  suite.push_back(Maze(64, 3, 11));
  suite.push_back(Maze(128, 1, 12));
  suite.push_back(Maze(255, 1, 13));
  suite.push_back(Corridors(256, 31));
  suite.push_back(Corridors(512, 63));
  suite.push_back(RandomBlocks(256, 0.3, 14));
  return suite;
}

}  // namespace fbn::nav
