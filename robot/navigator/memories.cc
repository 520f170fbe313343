// Update the memories: the contacts of obstacles and bumps, the floor memory and the enclosure
// memory, from each view, each bump and each drive.
#include <algorithm>
#include <cmath>
#include <map>

#include "nav/bump_switches.h"
#include "nav/pose2.h"
#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {

std::optional<Eigen::Vector2d> Navigator::Impl::CellToFloor_B(nav::GridCell cell) const {
  return cell_floor_B[static_cast<std::size_t>(cell.y) * plan_cols + cell.x];
}

void Navigator::Impl::TabulateCellFloor() {
  const int f = options.plan_downsample;
  const nav::PinholeCamera& model = camera.model();
  plan_cols = (model.width_px() + f - 1) / f;
  const int plan_rows = (model.height_px() + f - 1) / f;
  cell_floor_B.clear();
  for (int y = 0; y < plan_rows; ++y) {
    for (int x = 0; x < plan_cols; ++x) {
      const double k = std::min((x + 0.5) * f - 0.5, model.width_px() - 1.0);
      const double l = std::min((y + 0.5) * f - 0.5, model.height_px() - 1.0);
      const Eigen::Vector3d p = model.Normalized(k, l);
      const double z = floor_C.Depth(p);
      if (z == nav::kInvalidDepth_m) {
        cell_floor_B.emplace_back(std::nullopt);
        continue;
      }
      const Eigen::Vector3d X_B = setup.X_BC * (z * p);
      cell_floor_B.emplace_back(Eigen::Vector2d(X_B.x(), X_B.y()));
    }
  }
}

std::optional<Eigen::Vector2d> Navigator::Impl::FloorPoint_W(const Eigen::Isometry3d& X_WC, int k,
                                                             int l, double range_m) const {
  const Eigen::Vector3d p = camera.model().Normalized(k, l);
  const double z = floor_C.Depth(p);
  if (z == nav::kInvalidDepth_m || z > range_m) return std::nullopt;
  return (X_WC * (z * p)).head<2>();
}

void Navigator::Impl::Remember(const CycleRecord& record, const nav::Pose2& pose1, bool refined) {
  const cv::Mat& o = record.basic_obstacles;
  const Eigen::Isometry3d X_WC = nav::RobotInWorld(pose1) * setup.X_BC;
  std::vector<Eigen::Vector2d> free_W;
  std::vector<std::vector<Eigen::Vector2d>> base_W((o.cols + 1) / 2);  // per searched column
  for (int k = 0; k < o.cols; k += 2) {
    int run = 0;
    for (int l = o.rows - 1 - options.contacts.border_rows_px; l >= 0; --l) {
      const float v = o.at<float>(l, k);
      const bool obstacle = IsObstacle(v);
      run = obstacle ? run + 1 : 0;
      if (std::isfinite(v) && !obstacle && l % 2 == 0) {
        if (const auto p = FloorPoint_W(X_WC, k, l, options.memory_range_m)) free_W.push_back(*p);
      }
      if (run < options.contacts.min_run_px) continue;
      const int contact_l = l + options.contacts.min_run_px - 1;  // the run's lowest pixel
      if (const auto p = FloorPoint_W(X_WC, k, contact_l, options.plan_range_m); p && refined) {
        AddContact(*p);
      }
      if (const auto p = FloorPoint_W(X_WC, k, contact_l, options.memory_range_m)) {
        base_W[k / 2].push_back(*p);
      }
      break;  // above: the obstacle's face
    }
  }
  if (!options.use_floor_memory) return;
  std::vector<Eigen::Vector2d> obstacle_W;
  const double neighbour2_m2 = options.contacts.neighbour_m * options.contacts.neighbour_m;
  for (std::size_t i = 0; i < base_W.size(); ++i) {
    for (const Eigen::Vector2d& p : base_W[i]) {
      bool supported = false;
      for (std::size_t j = i == 0 ? 1 : i - 1; j <= i + 1 && j < base_W.size() && !supported;
           j += 2) {
        for (const Eigen::Vector2d& q : base_W[j]) {
          if ((q - p).squaredNorm() <= neighbour2_m2) {
            supported = true;
            break;
          }
        }
      }
      if (supported) obstacle_W.push_back(p);
    }
  }
  const std::vector<Eigen::Vector2d> faces_W = FaceCells(record, X_WC);
  std::vector<Eigen::Vector2d> enclosure_W = obstacle_W;
  enclosure_W.insert(enclosure_W.end(), faces_W.begin(), faces_W.end());
  enclosure_map.Observe(free_W, enclosure_W);
  enclosure_map.Observe({}, faces_W);  // a face seen whole counts as two views' contact
  ++enclosure_updates;
  if (!refined) return;
  floor_map.Observe(free_W, obstacle_W);
  // A remembered contact where the views have since seen free floor more often than an
  // obstacle was a speck (a tile's grout line seen as an edge from afar): it would keep
  // blocking the first legs and baseline moves that cross it.
  std::erase_if(memory_W, [&](const Eigen::Vector2d& q) {
    return floor_map.State(q) == FloorCellState::kFree;
  });
}

std::vector<Eigen::Vector2d> Navigator::Impl::FaceCells(const CycleRecord& record,
                                                        const Eigen::Isometry3d& X_WC) const {
  const cv::Mat& o = record.obstacles;
  const cv::Mat& depth_m = record.depth.depth_m;
  const Eigen::Vector2d camera_W = X_WC.translation().head<2>();
  std::map<std::pair<int, int>, int> points;  // ordered: the same bytes on every run
  const int stride = options.face_stride_px;
  for (int l = 0; l < o.rows; l += stride) {
    for (int k = 0; k < o.cols; k += stride) {
      if (!IsObstacle(o.at<float>(l, k))) continue;
      const float z = depth_m.at<float>(l, k);
      if (z == nav::kInvalidDepth_m || !(z > 0.0f)) continue;
      const Eigen::Vector3d X_W = X_WC * (static_cast<double>(z) * camera.model().Normalized(k, l));
      if (X_W.z() < options.face_min_height_m || X_W.z() > options.face_max_height_m) continue;
      if ((X_W.head<2>() - camera_W).norm() > options.face_range_m) continue;
      if (const std::optional<FloorCell> c = enclosure_map.CellOf(X_W.head<2>())) {
        ++points[{c->x, c->y}];
      }
    }
  }
  std::vector<Eigen::Vector2d> cells_W;
  for (const auto& [cell, n] : points) {
    if (n >= options.face_min_points)
      cells_W.push_back(enclosure_map.CentreOf({cell.first, cell.second}));
  }
  return cells_W;
}

void Navigator::Impl::RememberBump(const BumpReport& bump) {
  const nav::Pose2 at = Pose();
  const double centre = at.yaw_rad + bump.switch_index * nav::kBumpSwitchSpacing_rad;
  const double reach = setup.robot_radius_m + options.contacts.bump_offset_m;
  const int n = options.contacts.bump_arc_points;
  const double span = options.contacts.bump_arc_fraction * nav::kBumpSwitchSpacing_rad;
  for (int i = 0; i < n; ++i) {
    const double angle = centre + (n == 1 ? 0.0 : span * (double(i) / (n - 1) - 0.5));
    const Eigen::Vector2d contact(at.x_m + reach * std::cos(angle),
                                  at.y_m + reach * std::sin(angle));
    AddContact(contact);
    bumps_W.push_back(contact);
    floor_map.MarkBump(contact);
    enclosure_map.MarkBump(contact);
  }
}

void Navigator::Impl::AddContact(const Eigen::Vector2d& p_W) {
  const std::int64_t key =
      (static_cast<std::int64_t>(std::lround(p_W.x() / options.contacts.cell_m)) << 32) ^
      (std::lround(p_W.y() / options.contacts.cell_m) & 0xffffffff);
  if (memory_cells.insert(key).second) memory_W.push_back(p_W);
}

void Navigator::Impl::BlockBumps(cv::Mat& grid, const nav::Pose2& pose1) const {
  if (bumps_W.empty()) return;
  const double r = setup.robot_radius_m + options.leg_clearance_m;
  const Eigen::Isometry3d X_WB = nav::RobotInWorld(pose1);
  for (int y = 0; y < grid.rows; ++y) {
    double* row = grid.ptr<double>(y);
    for (int x = 0; x < grid.cols; ++x) {
      if (row[x] < nav::kBlockedConductivity) continue;
      const std::optional<Eigen::Vector2d> p_B = CellToFloor_B({x, y});
      if (!p_B) continue;
      const Eigen::Vector2d p_W = (X_WB * Eigen::Vector3d(p_B->x(), p_B->y(), 0.0)).head<2>();
      for (const Eigen::Vector2d& q : bumps_W) {
        if ((q - p_W).squaredNorm() < r * r) {
          row[x] = 0.0;
          break;
        }
      }
    }
  }
}

void Navigator::Impl::Forget(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  const double r = setup.robot_radius_m - options.contacts.swept_margin_m;
  std::erase_if(memory_W,
                [&](const Eigen::Vector2d& q) { return SegmentDistance2(a, b, q) < r * r; });
}

void Navigator::Impl::LastViewContacts(const CycleRecord& record, const nav::Pose2& pose1) {
  last_view_W.clear();
  const cv::Mat& o = record.basic_obstacles;
  if (o.empty()) return;
  const Eigen::Isometry3d X_WC = nav::RobotInWorld(pose1) * setup.X_BC;
  const auto obstacle = [&](int l, int k) { return IsObstacle(o.at<float>(l, k)); };
  const int first_row = o.rows - 1 - options.contacts.border_rows_px;
  for (int k = 0; k < o.cols; k += 2) {
    int run = 0;
    for (int l = first_row; l >= 0; --l) {
      run = obstacle(l, k) ? run + 1 : 0;
      if (run < options.contacts.low_run_px) continue;
      const int bottom = l + options.contacts.low_run_px - 1;
      if (bottom == first_row) {
        while (l > 0 && obstacle(l - 1, k)) --l;
        run = 0;
        continue;
      }
      if (const auto p = FloorPoint_W(X_WC, k, bottom, options.plan_range_m)) {
        last_view_W.push_back(*p);
      }
      break;
    }
  }
}
}  // namespace fbn::robot
