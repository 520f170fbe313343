#pragma once
/// @file
/// The physics world of a scene and the simulated RWI B12 in it (Bullet, double precision).
///
/// Frames (docs/frames.md): world W is REP-103 with the floor the plane z = 0. Robot frame B has
/// its origin on the floor below the robot's axis and x along the steering heading (the top
/// plate, which carries the camera). The base skirt S, which carries the bump switches, does not
/// turn with the steering: it keeps the scene's start yaw for the whole run (hardware notes §3).
///
/// The B12 is a synchronous drive with two axes, each a servo with a trapezoidal velocity
/// profile limited by a velocity and an acceleration limit (DriveLimits are the maxima):
///   - translate: moves the robot along the current heading θ (metres, forward positive);
///   - rotate: turns θ (radians, counter-clockwise positive as REP-103 — the B12's own language
///     counts clockwise positive; that sign flip belongs to the serial driver, not here).
/// Both axes may move at once; the robot then drives an arc. Physically the robot is a dynamic
/// Bullet cylinder restricted to planar translation (the skirt never rotates, the heading is the
/// rotate axis's state), floating just above the floor and not colliding with it; each fixed
/// step its velocity is set from the translate axis and Bullet's contacts stop it at obstacles
/// and walls. A relative move that is not obstructed ends exactly at its target: the profile's
/// last step covers exactly the remaining distance.
///
/// Determinism: fixed step, one Bullet world per World, the odometry noise from a local
/// std::mt19937_64 seeded with scene.noise.seed. The same scene, options, seed and command
/// sequence give bitwise identical trajectories.

#include <array>
#include <cstdint>
#include <memory>
#include <optional>
#include <string_view>
#include <vector>

#include <Eigen/Geometry>

#include "nav/bump_switches.h"
#include "sim/scene.h"

namespace fbn::sim {

/// How the world is stepped. All fields must be positive and finite.
struct WorldOptions {
  double step_s = 1.0 / 240.0;  ///< the fixed physics step
  int solver_iterations = 10;   ///< Bullet sequential-impulse iterations per step
  double gravity_mps2 = 9.81;   ///< acts on the dynamic obstacles (not on the robot)
  /// A bump switch closes when a contact point between the robot and an obstacle or a wall is
  /// at most this far apart (negative distances are penetrations).
  double bump_contact_distance_m = 1e-3;
};

/// The six bump switches on the skirt (nav/bump_switches.h).
using nav::kBumpSwitchCount;
using nav::kBumpSwitchNames;

/// The switch covering a bearing in the skirt frame (radians, CCW from the skirt's x, any range).
int BumpSwitchAtBearing(double bearing_S_rad);

/// A switch closing. Bumps halt both axes at once.
struct BumpEvent {
  int switch_index = 0;          ///< 0 … kBumpSwitchCount−1
  std::string_view switch_name;  ///< kBumpSwitchNames[switch_index]
  double time_s = 0.0;           ///< simulated time at the end of the step that closed it
  Eigen::Vector3d contact_point_W = Eigen::Vector3d::Zero();  ///< on the robot's surface
};

enum class RunOutcome {
  kDone,     ///< both axes came to rest by themselves
  kBumped,   ///< a bump switch closed; both axes are halted
  kTimeout,  ///< still moving when the time ran out (the axes keep their commands)
};

struct RunResult {
  RunOutcome outcome = RunOutcome::kDone;
  std::optional<BumpEvent> bump;  ///< set iff outcome == kBumped
  double time_s = 0.0;            ///< simulated time when the run ended
};

/// A Bullet world built from a Scene, with the simulated B12. Move-only; a moved-from World may
/// only be destroyed or assigned to.
class World {
 public:
  /// Builds the world: the floor, the walls if the room has them (standing outside the room, so
  /// their inner faces are the room's edges), the obstacles resting on the floor (static if
  /// mass_kg == 0) and the robot at the start pose, at rest. Throws std::invalid_argument naming
  /// every bad field and its value if the scene's robot or obstacles or the options are invalid.
  explicit World(const Scene& scene, const WorldOptions& options = {});
  ~World();
  World(World&&) noexcept;
  World& operator=(World&&) noexcept;
  World(const World&) = delete;
  World& operator=(const World&) = delete;

  /// @name Commands (the B12 language). A new command on an axis replaces the axis's previous
  /// one; the current velocity carries over, so profiles blend without jumps.
  /// @{
  /// T> / T<: move by distance_m along the heading (negative: backwards), relative to where
  /// the axis is now, at the current velocity and acceleration limits. Any finite distance
  /// plans in constant time per step (a move of 1e308 m runs at the velocity limit until a bump
  /// or RunUntilIdle's timeout); a non-finite one throws std::invalid_argument.
  void TranslateRelative(double distance_m);
  /// R> / R<: turn the heading by angle_rad (counter-clockwise positive); finite, as above.
  void RotateRelative(double angle_rad);
  /// T+ / T−: run at a signed velocity until told otherwise; |velocity| is clamped to the
  /// robot's maximum. Accelerates at the current acceleration limit.
  void RunTranslate(double velocity_mps);
  /// R+ / R−: turn at a signed angular velocity (CCW positive), clamped to the maximum.
  void RunRotate(double velocity_radps);
  /// TV / TA / RV / RA: the velocity and acceleration limits used by later motion, clamped to
  /// [0, maximum] (velocity) and (0, maximum] (acceleration; non-positive values are ignored).
  void SetTranslateVelocity(double velocity_mps);
  void SetTranslateAcceleration(double acceleration_mps2);
  void SetRotateVelocity(double velocity_radps);
  void SetRotateAcceleration(double acceleration_radps2);
  /// TH / RH: decelerate the axis to rest at its acceleration limit. Halt() does both.
  void HaltTranslate();
  void HaltRotate();
  void Halt();
  /// @}

  /// Advances one fixed step. Returns the bump event if a switch closed during it (switches are
  /// edge-triggered: one that stays closed does not fire again until it has opened).
  std::optional<BumpEvent> Step();
  /// Steps until both axes rest (kDone, also returned at once if they already rest), a switch
  /// closes (kBumped) or timeout_s of simulated time have passed (kTimeout).
  RunResult RunUntilIdle(double timeout_s);

  /// @name State
  /// @{
  double time_s() const;  ///< simulated time, steps taken × step_s
  double step_s() const;
  /// The true pose of B in W; yaw wrapped to (−π, π].
  Pose2 ground_truth_pose() const;
  Eigen::Isometry3d X_WB() const;
  /// Dead reckoning from the (noisy) axis encoders, started at the scene's start pose; yaw
  /// wrapped to (−π, π]. Per step the encoder increments are Δs + N(0, σ_t²·|Δs|/1 m) and
  /// Δθ + N(0, σ_r²·|Δθ|/1 rad) (scene.noise.odometry), Δs being the robot's actual displacement
  /// along the mid-step heading and Δθ the heading change; integrated at the mid-step heading.
  Pose2 odometry_pose() const;
  /// The raw encoders behind odometry_pose(): signed totals of the noisy increments.
  double translate_counter_m() const;
  double rotate_counter_rad() const;
  bool translating() const;  ///< the translate axis has a command it has not finished
  bool rotating() const;
  bool idle() const;  ///< neither axis moving
  /// The axes' current velocities (the last step's profile values).
  double translate_velocity_mps() const;
  double rotate_velocity_radps() const;
  double translate_velocity_limit_mps() const;
  double translate_acceleration_limit_mps2() const;
  double rotate_velocity_limit_radps() const;
  double rotate_acceleration_limit_radps2() const;
  /// Closed switches: bit i set iff switch i is closed.
  std::uint8_t bump_mask() const;
  /// Every bump so far, in order.
  const std::vector<BumpEvent>& bump_events() const;
  /// Distinct contact episodes: the times the robot started touching an obstacle or a wall it
  /// was not touching the step before (within bump_contact_distance_m).
  int collision_count() const;
  /// X_WO of each obstacle, in scene order. O's origin is the shape's geometric centre (at rest
  /// (position_W, half the height)); its axes are the box's edges, or for a cylinder z along the
  /// axis when upright and x along the axis when lying, rotated by yaw about z. Dynamic obstacles
  /// move when pushed.
  std::vector<Eigen::Isometry3d> obstacle_poses_W() const;
  const Scene& scene() const;
  const WorldOptions& options() const;
  /// @}

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::sim
