#pragma once
/// @file
/// Plane geometry of a scene's floor, in world frame W (REP-103, floor z = 0, room centred on
/// the origin). One truth for the scene loader's checks and the occupancy grid.
///
/// An obstacle's footprint is its vertical projection onto the floor:
///   - box: the rectangle size_m.x × size_m.y about position_W, turned by yaw_rad;
///   - upright cylinder, sphere: the disc of radius_m about position_W;
///   - lying cylinder: the rectangle length_m × 2·radius_m, its long side along the obstacle's
///     x after yaw.
/// Walls stand inside the room: their outer faces lie on the room's edges, so the free floor is
/// x ∈ [−size_x/2 + t, size_x/2 − t], y ∈ [−size_y/2 + t, size_y/2 − t] for wall thickness t
/// (t = 0 without walls).

#include <Eigen/Core>

#include "sim/scene.h"

namespace fbn::sim {

/// An axis-aligned rectangle in W, metres.
struct AlignedBox2 {
  Eigen::Vector2d min_W = Eigen::Vector2d::Zero();
  Eigen::Vector2d max_W = Eigen::Vector2d::Zero();

  /// True when p_W lies inside or on the edge.
  bool Contains(const Eigen::Vector2d& p_W) const {
    return (p_W.array() >= min_W.array()).all() && (p_W.array() <= max_W.array()).all();
  }
  /// True when other lies wholly inside this box, edges included.
  bool Contains(const AlignedBox2& other) const {
    return Contains(other.min_W) && Contains(other.max_W);
  }
};

/// Signed distance in metres from p_W to the obstacle's footprint: negative inside, zero on the
/// boundary, the Euclidean distance to the nearest boundary point outside. So the footprint grown
/// by r (a Minkowski sum with a disc) is exactly {p : FootprintSignedDistance_m(o, p) ≤ r}.
double FootprintSignedDistance_m(const ObstacleSpec& obstacle, const Eigen::Vector2d& p_W);

/// The obstacle's full height above the floor it rests on, metres (a lying cylinder's diameter).
double ObstacleHeight_m(const ObstacleSpec& obstacle);

/// The tightest axis-aligned box in W around the obstacle's footprint.
AlignedBox2 FootprintBounds_W(const ObstacleSpec& obstacle);

/// The whole room, walls included: [−size_x/2, size_x/2] × [−size_y/2, size_y/2].
AlignedBox2 RoomBounds_W(const RoomSpec& room);

/// The free floor inside the walls (the whole room when it has none). Empty (min > max) when
/// the walls are thicker than half the room.
AlignedBox2 RoomInterior_W(const RoomSpec& room);

/// The distance from p_W to the nearest obstacle footprint or the room's walls (the edges of
/// RoomInterior_W), metres; negative inside a footprint or beyond the walls.
double Clearance_m(const Scene& scene, const Eigen::Vector2d& p_W);

}  // namespace fbn::sim
