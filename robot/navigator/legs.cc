// Check the legs: a plan's turning points as waypoints and commands, the length driven this
// cycle, and whether a straight leg keeps clear of remembered contacts.
#include <algorithm>
#include <cmath>

#include "nav/pose2.h"
#include "robot/navigator/navigator_impl.h"

namespace fbn::robot {
namespace {

/// Squared distance a leg may come nearer a contact already within reach before it counts as
/// approaching it, m².
constexpr double kLegApproachTol_m2 = 1e-6;

}  // namespace

std::vector<nav::MotionCommand> WaypointCommands(const nav::Pose2& pose_W,
                                                 const std::vector<Eigen::Vector2d>& waypoints_W) {
  std::vector<nav::MotionCommand> commands;
  Eigen::Vector2d at(pose_W.x_m, pose_W.y_m);
  double heading = pose_W.yaw_rad;
  for (const Eigen::Vector2d& w : waypoints_W) {
    const Eigen::Vector2d leg = w - at;
    const double length = leg.norm();
    if (length < 1e-6) continue;
    const double turn = nav::WrapAngle(std::atan2(leg.y(), leg.x()) - heading);
    if (std::abs(turn) > 1e-9) commands.push_back({nav::MotionCommand::Kind::kRotate, turn});
    commands.push_back({nav::MotionCommand::Kind::kTranslate, length});
    heading += turn;
    at = w;
  }
  return commands;
}

double Navigator::Impl::LegsToDrive(const nav::PlanResult& plan, bool stand_in,
                                    const nav::Pose2& pose1_W, CycleRecord& record) {
  for (const nav::GridCell& c : plan.turning_points) {
    const std::optional<Eigen::Vector2d> p_B1 = CellToFloor_B(c);
    if (!p_B1) continue;
    const Eigen::Vector3d p_W =
        nav::RobotInWorld(pose1_W) * Eigen::Vector3d(p_B1->x(), p_B1->y(), 0);
    record.waypoints_W.emplace_back(p_W.x(), p_W.y());
  }
  record.commands = WaypointCommands(Pose(), record.waypoints_W);
  double total_m = 0.0;
  for (const nav::MotionCommand& c : record.commands) {
    if (c.kind == nav::MotionCommand::Kind::kTranslate) total_m += c.value;
  }
  const double plan_m = stand_in ? std::max(0.0, total_m - options.stand_in_backoff_m) : total_m;
  return plan_m <= options.max_drive_per_cycle_m + options.finish_drive_m
             ? plan_m
             : options.max_drive_per_cycle_m;
}

bool Navigator::Impl::LegClearOf(const std::vector<Eigen::Vector2d>& contacts,
                                 const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                                 double clearance_m) const {
  const double r = setup.robot_radius_m + clearance_m;
  for (const Eigen::Vector2d& q : contacts) {
    const double closest2 = SegmentDistance2(a, b, q);
    // Too close, and closer than the robot already is (a leg that moves away is fine).
    if (closest2 < r * r && closest2 < (q - a).squaredNorm() - kLegApproachTol_m2) return false;
  }
  return true;
}

bool Navigator::Impl::LegClear(const Eigen::Vector2d& a, const Eigen::Vector2d& b) const {
  return LegClearOf(memory_W, a, b, options.leg_clearance_m);
}
}  // namespace fbn::robot
