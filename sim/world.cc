#include "sim/world.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>

#include <btBulletDynamicsCommon.h>

#include "sim/camera_mount.h"

namespace fbn::sim {
namespace {

/// Collision margin of every convex shape. Box faces and cylinder sides keep their exact size
/// (Bullet puts the margin inside); only edges are rounded by this radius.
constexpr double kShapeMargin_m = 0.004;
/// Gap between the floor and the robot's underside (the robot never touches the floor).
constexpr double kRobotFloorClearance_m = 0.001;
constexpr double kRobotFriction = 0.3;
constexpr double kObstacleFriction = 0.6;
constexpr double kFloorFriction = 0.8;
/// A relative move's last step is planned when its velocity covers the remaining distance up to
/// this much (metres or radians): far below any physical tolerance, far above rounding.
constexpr double kArrivalSlack = 1e-12;
/// The largest knot index AxisController::StoppableSpeed corrects by whole steps: from 2^52 on,
/// consecutive doubles are 1 or more apart, so n ± 1 may not change n.
constexpr double kLargestCorrectableKnot = 4503599627370496.0;
/// An axis counts a planned last step as done when it actually moved this close to the plan
/// (metres or radians; the robot moves less only when Bullet's contacts hold it back).
constexpr double kArrivalTolerance = 1e-9;

/// Collision groups: the robot ignores the floor; obstacles and walls meet everything.
constexpr int kGroupFloor = 1 << 6;
constexpr int kGroupRobot = 1 << 7;
constexpr int kGroupObstacle = 1 << 8;

/// What a Bullet body is, kept in its user index; user index 2 holds the obstacle's index.
enum BodyKind : int { kBodyFloor = 1, kBodyWall = 2, kBodyObstacle = 3, kBodyRobot = 4 };

double WrapAngle(double angle_rad) {
  constexpr double kTwoPi = 2.0 * std::numbers::pi;
  double wrapped = std::remainder(angle_rad, kTwoPi);
  if (wrapped <= -std::numbers::pi) wrapped += kTwoPi;
  return wrapped;
}

/// One servo axis of the B12 with a discrete trapezoidal profile. Each step holds a constant
/// velocity v_k (Bullet integrates positions with the velocity of the step); consecutive step
/// velocities differ by at most q = a·dt and never exceed the velocity limit.
///
/// Relative moves use the largest step velocity from which the axis can still stop within the
/// remaining distance d by decelerating at q per step: v·dt + S(v) ≤ d, where
/// S(v) = dt·Σ_{j≥1} max(v − j·q, 0) is the discrete braking distance. f(v) = v·dt + S(v) is
/// piecewise linear: on v ∈ [n·q, (n+1)·q] it is dt·((n+1)·v − q·n(n+1)/2). Following that
/// curve, each later step brakes by exactly q and the last one, whose velocity is ≤ q, ends on
/// the target: it is planned to cover exactly the remaining distance.
class AxisController {
 public:
  AxisController(double max_velocity, double max_acceleration)
      : max_velocity_(max_velocity),
        max_acceleration_(max_acceleration),
        velocity_limit_(max_velocity),
        acceleration_(max_acceleration) {}

  void MoveRelative(double delta) {
    remaining_ = delta;
    mode_ = delta == 0.0 ? Mode::kIdle : Mode::kPosition;
    if (mode_ == Mode::kIdle) velocity_ = 0.0;
  }

  void Run(double velocity) {
    target_velocity_ = std::clamp(velocity, -max_velocity_, max_velocity_);
    mode_ = Mode::kVelocity;
  }

  void Halt() {
    if (mode_ == Mode::kIdle) return;
    target_velocity_ = 0.0;
    mode_ = Mode::kVelocity;
  }

  /// Stops at once (bumps).
  void Stop() {
    mode_ = Mode::kIdle;
    velocity_ = 0.0;
    remaining_ = 0.0;
    pending_velocity_ = 0.0;
    pending_last_ = false;
  }

  void SetVelocityLimit(double velocity) {
    if (std::isfinite(velocity)) velocity_limit_ = std::clamp(velocity, 0.0, max_velocity_);
  }

  void SetAcceleration(double acceleration) {
    if (std::isfinite(acceleration) && acceleration > 0.0) {
      acceleration_ = std::min(acceleration, max_acceleration_);
    }
  }

  /// The displacement planned for the next step of dt; Advance() must follow.
  double Plan(double dt) {
    const double q = acceleration_ * dt;
    pending_last_ = false;
    switch (mode_) {
      case Mode::kIdle:
        pending_velocity_ = 0.0;
        return 0.0;
      case Mode::kVelocity:
        pending_velocity_ = std::clamp(target_velocity_, velocity_ - q, velocity_ + q);
        return pending_velocity_ * dt;
      case Mode::kPosition: {
        const double direction = remaining_ >= 0.0 ? 1.0 : -1.0;
        const double distance = std::abs(remaining_);
        const double speed = velocity_ * direction;  // negative: moving away from the target
        const double unforced =
            std::min({velocity_limit_, speed + q, StoppableSpeed(distance, dt, q)});
        if (unforced >= speed - q && unforced * dt >= distance - kArrivalSlack) {
          pending_last_ = true;
          pending_velocity_ = remaining_ / dt;
          return remaining_;
        }
        pending_velocity_ = std::max(unforced, speed - q) * direction;
        return pending_velocity_ * dt;
      }
    }
    return 0.0;
  }

  /// Books the displacement the axis actually made in the step just planned.
  void Advance(double actual_displacement) {
    switch (mode_) {
      case Mode::kIdle:
        return;
      case Mode::kVelocity:
        velocity_ = pending_velocity_;
        if (target_velocity_ == 0.0 && velocity_ == 0.0) mode_ = Mode::kIdle;
        return;
      case Mode::kPosition:
        if (pending_last_ && std::abs(actual_displacement - remaining_) <= kArrivalTolerance) {
          remaining_ = 0.0;
          velocity_ = 0.0;
          mode_ = Mode::kIdle;
          return;
        }
        remaining_ -= actual_displacement;
        velocity_ = pending_velocity_;
        return;
    }
  }

  bool moving() const { return mode_ != Mode::kIdle; }
  double velocity() const { return velocity_; }
  double velocity_limit() const { return velocity_limit_; }
  double acceleration() const { return acceleration_; }

 private:
  enum class Mode { kIdle, kPosition, kVelocity };

  /// The largest v ≥ 0 with v·dt + S(v) ≤ distance (see the class comment). The knot index n
  /// comes from the closed form and is corrected for rounding by whole steps. Where n is so
  /// large that n ± 1 == n in double precision, or overflows (a move of 1e308 m), whole steps
  /// cannot correct it and need not: braking takes more than 2^52 steps, and the continuous
  /// profile's v = √(2·(q/dt)·distance) differs from the discrete one by a relative 1/n.
  static double StoppableSpeed(double distance, double dt, double q) {
    const auto f_at_knot = [&](double n) { return dt * q * n * (n + 1.0) / 2.0; };
    double n = std::floor((std::sqrt(1.0 + 8.0 * distance / (dt * q)) - 1.0) / 2.0);
    if (!(n < kLargestCorrectableKnot)) return std::sqrt(2.0 * q / dt) * std::sqrt(distance);
    while (n > 0.0 && f_at_knot(n) > distance) n -= 1.0;
    while (f_at_knot(n + 1.0) <= distance) n += 1.0;
    return (distance / dt + q * n * (n + 1.0) / 2.0) / (n + 1.0);
  }

  double max_velocity_;
  double max_acceleration_;
  double velocity_limit_;
  double acceleration_;
  Mode mode_ = Mode::kIdle;
  double velocity_ = 0.0;         ///< velocity of the last step, signed
  double remaining_ = 0.0;        ///< position mode: signed distance still to go
  double target_velocity_ = 0.0;  ///< velocity mode
  double pending_velocity_ = 0.0;
  bool pending_last_ = false;
};

void CheckPositive(std::vector<std::string>& problems, const std::string& field, double value) {
  if (!(std::isfinite(value) && value > 0.0)) {
    std::ostringstream message;
    message << field << ": expected a positive finite number, found " << value;
    problems.push_back(message.str());
  }
}

void ValidateInputs(const Scene& scene, const WorldOptions& options) {
  std::vector<std::string> problems;
  CheckPositive(problems, "options.step_s", options.step_s);
  if (options.solver_iterations < 1) {
    problems.push_back("options.solver_iterations: expected ≥ 1, found " +
                       std::to_string(options.solver_iterations));
  }
  if (!(std::isfinite(options.gravity_mps2) && options.gravity_mps2 >= 0.0)) {
    problems.push_back("options.gravity_mps2: expected a non-negative finite number, found " +
                       std::to_string(options.gravity_mps2));
  }
  CheckPositive(problems, "options.bump_contact_distance_m", options.bump_contact_distance_m);
  const RobotSpec& robot = scene.robot;
  CheckPositive(problems, "robot.radius_m", robot.radius_m);
  CheckPositive(problems, "robot.height_m", robot.height_m);
  CheckPositive(problems, "robot.mass_kg", robot.mass_kg);
  CheckPositive(problems, "robot.limits.max_translate_velocity_mps",
                robot.limits.max_translate_velocity_mps);
  CheckPositive(problems, "robot.limits.translate_acceleration_mps2",
                robot.limits.translate_acceleration_mps2);
  CheckPositive(problems, "robot.limits.max_rotate_velocity_radps",
                robot.limits.max_rotate_velocity_radps);
  CheckPositive(problems, "robot.limits.rotate_acceleration_radps2",
                robot.limits.rotate_acceleration_radps2);
  for (std::size_t i = 0; i < scene.obstacles.size(); ++i) {
    const ObstacleSpec& o = scene.obstacles[i];
    const std::string prefix = "obstacles[" + std::to_string(i) + "].";
    switch (o.shape) {
      case ShapeType::kBox:
        CheckPositive(problems, prefix + "size_m.x", o.size_m.x());
        CheckPositive(problems, prefix + "size_m.y", o.size_m.y());
        CheckPositive(problems, prefix + "size_m.z", o.size_m.z());
        break;
      case ShapeType::kCylinder:
        CheckPositive(problems, prefix + "radius_m", o.radius_m);
        CheckPositive(problems, prefix + "length_m", o.length_m);
        break;
      case ShapeType::kSphere:
        CheckPositive(problems, prefix + "radius_m", o.radius_m);
        break;
    }
    if (!(std::isfinite(o.mass_kg) && o.mass_kg >= 0.0)) {
      problems.push_back(prefix + "mass_kg: expected ≥ 0, found " + std::to_string(o.mass_kg));
    }
  }
  if (scene.room.walls) {
    CheckPositive(problems, "room.walls.height_m", scene.room.walls->height_m);
    CheckPositive(problems, "room.walls.thickness_m", scene.room.walls->thickness_m);
  }
  if (!problems.empty()) {
    std::string text = "invalid world input:";
    for (const std::string& p : problems) text += "\n  " + p;
    throw std::invalid_argument(text);
  }
}

btTransform PlanarTransform(double x_m, double y_m, double z_m, double yaw_rad) {
  btTransform transform;
  transform.setIdentity();
  transform.setOrigin(btVector3(x_m, y_m, z_m));
  transform.setRotation(btQuaternion(btVector3(0, 0, 1), yaw_rad));
  return transform;
}

}  // namespace

int BumpSwitchAtBearing(double bearing_S_rad) {
  const double turns = std::round(WrapAngle(bearing_S_rad) / nav::kBumpSwitchSpacing_rad);
  return (static_cast<int>(turns) % kBumpSwitchCount + kBumpSwitchCount) % kBumpSwitchCount;
}

struct World::Impl {
  Impl(const Scene& scene_in, const WorldOptions& options_in)
      : scene(scene_in),
        options(options_in),
        dispatcher(&collision_config),
        world(&dispatcher, &broadphase, &solver, &collision_config),
        translate(scene_in.robot.limits.max_translate_velocity_mps,
                  scene_in.robot.limits.translate_acceleration_mps2),
        rotate(scene_in.robot.limits.max_rotate_velocity_radps,
               scene_in.robot.limits.rotate_acceleration_radps2),
        rng(scene_in.noise.seed) {
    world.setGravity(btVector3(0, 0, -options.gravity_mps2));
    world.getSolverInfo().m_numIterations = options.solver_iterations;
    odometry = scene.robot.start;
    odometry_yaw_rad = scene.robot.start.yaw_rad;
    AddFloor();
    if (scene.room.walls) AddWalls(*scene.room.walls);
    for (std::size_t i = 0; i < scene.obstacles.size(); ++i) AddObstacle(i);
    AddRobot();
  }

  ~Impl() {
    for (auto it = bodies.rbegin(); it != bodies.rend(); ++it) world.removeRigidBody(it->get());
  }

  Impl(const Impl&) = delete;
  Impl& operator=(const Impl&) = delete;

  btRigidBody* AddBody(std::unique_ptr<btCollisionShape> shape, double mass_kg,
                       const btTransform& X_W, double friction, BodyKind kind, int index, int group,
                       int mask) {
    btVector3 inertia(0, 0, 0);
    if (mass_kg > 0.0) shape->calculateLocalInertia(mass_kg, inertia);
    btRigidBody::btRigidBodyConstructionInfo info(mass_kg, nullptr, shape.get(), inertia);
    info.m_startWorldTransform = X_W;
    info.m_friction = friction;
    info.m_restitution = 0.0;
    auto body = std::make_unique<btRigidBody>(info);
    body->setUserIndex(kind);
    body->setUserIndex2(index);
    btRigidBody* raw = body.get();
    shapes.push_back(std::move(shape));
    bodies.push_back(std::move(body));
    world.addRigidBody(raw, group, mask);
    return raw;
  }

  void AddFloor() {
    AddBody(std::make_unique<btStaticPlaneShape>(btVector3(0, 0, 1), 0.0), 0.0,
            PlanarTransform(0, 0, 0, 0), kFloorFriction, kBodyFloor, -1, kGroupFloor,
            kGroupObstacle);
  }

  void AddWalls(const WallSpec& walls) {
    const double half_x = scene.room.size_x_m / 2.0;
    const double half_y = scene.room.size_y_m / 2.0;
    const double t = walls.thickness_m;
    const double h = walls.height_m;
    struct Slab {
      double x, y, size_x, size_y;
    };
    // Walls stand inside the room, outer faces on its edges (sim/scene_geometry.h). The walls
    // along x run the room's full length; those along y fit between them.
    const Slab slabs[] = {{0.0, half_y - t / 2.0, 2.0 * half_x, t},
                          {0.0, -half_y + t / 2.0, 2.0 * half_x, t},
                          {half_x - t / 2.0, 0.0, t, 2.0 * half_y - 2.0 * t},
                          {-half_x + t / 2.0, 0.0, t, 2.0 * half_y - 2.0 * t}};
    int index = 0;
    for (const Slab& slab : slabs) {
      auto shape =
          std::make_unique<btBoxShape>(btVector3(slab.size_x / 2.0, slab.size_y / 2.0, h / 2.0));
      shape->setMargin(kShapeMargin_m);
      AddBody(std::move(shape), 0.0, PlanarTransform(slab.x, slab.y, h / 2.0, 0.0),
              kObstacleFriction, kBodyWall, index++, kGroupObstacle, btBroadphaseProxy::AllFilter);
    }
  }

  void AddObstacle(std::size_t i) {
    const ObstacleSpec& o = scene.obstacles[i];
    std::unique_ptr<btCollisionShape> shape;
    double centre_z_m = 0.0;
    switch (o.shape) {
      case ShapeType::kBox:
        shape = std::make_unique<btBoxShape>(
            btVector3(o.size_m.x() / 2.0, o.size_m.y() / 2.0, o.size_m.z() / 2.0));
        centre_z_m = o.size_m.z() / 2.0;
        break;
      case ShapeType::kCylinder:
        if (o.lying) {
          shape = std::make_unique<btCylinderShapeX>(
              btVector3(o.length_m / 2.0, o.radius_m, o.radius_m));
          centre_z_m = o.radius_m;
        } else {
          shape = std::make_unique<btCylinderShapeZ>(
              btVector3(o.radius_m, o.radius_m, o.length_m / 2.0));
          centre_z_m = o.length_m / 2.0;
        }
        break;
      case ShapeType::kSphere:
        shape = std::make_unique<btSphereShape>(o.radius_m);
        centre_z_m = o.radius_m;
        break;
    }
    if (o.shape != ShapeType::kSphere) shape->setMargin(kShapeMargin_m);
    btRigidBody* body =
        AddBody(std::move(shape), o.mass_kg,
                PlanarTransform(o.position_W.x(), o.position_W.y(), centre_z_m, o.yaw_rad),
                kObstacleFriction, kBodyObstacle, static_cast<int>(i), kGroupObstacle,
                btBroadphaseProxy::AllFilter);
    obstacle_bodies.push_back(body);
  }

  void AddRobot() {
    const RobotSpec& spec = scene.robot;
    auto shape = std::make_unique<btCylinderShapeZ>(
        btVector3(spec.radius_m, spec.radius_m, spec.height_m / 2.0));
    shape->setMargin(kShapeMargin_m);
    // The skirt keeps the start yaw; the Bullet body never rotates.
    robot =
        AddBody(std::move(shape), spec.mass_kg,
                PlanarTransform(spec.start.x_m, spec.start.y_m,
                                spec.height_m / 2.0 + kRobotFloorClearance_m, spec.start.yaw_rad),
                kRobotFriction, kBodyRobot, -1, kGroupRobot, kGroupObstacle);
    robot->setFlags(robot->getFlags() | BT_DISABLE_WORLD_GRAVITY);
    robot->setGravity(btVector3(0, 0, 0));
    robot->setLinearFactor(btVector3(1, 1, 0));
    robot->setAngularFactor(btVector3(0, 0, 0));
    robot->setActivationState(DISABLE_DEACTIVATION);
  }

  /// Draws the encoder noise for an increment: N(0, σ²·|Δ|/unit).
  double Noisy(double increment, double sigma_per_sqrt_unit) {
    if (sigma_per_sqrt_unit == 0.0 || increment == 0.0) return increment;
    return increment + sigma_per_sqrt_unit * std::sqrt(std::abs(increment)) * normal(rng);
  }

  /// Reads the robot's contacts: the closed switches, the touched bodies and, per switch, the
  /// closest contact point.
  struct ContactScan {
    std::uint8_t mask = 0;
    std::array<double, kBumpSwitchCount> distance_m{};
    std::array<Eigen::Vector3d, kBumpSwitchCount> point_W{};
    std::vector<std::pair<int, int>> touched;  ///< (kind, index) of each touched body
  };

  ContactScan ScanContacts() {
    ContactScan scan;
    scan.distance_m.fill(std::numeric_limits<double>::infinity());
    const btVector3 axis_W = robot->getWorldTransform().getOrigin();
    const int count = dispatcher.getNumManifolds();
    for (int m = 0; m < count; ++m) {
      btPersistentManifold* manifold = dispatcher.getManifoldByIndexInternal(m);
      const btCollisionObject* a = manifold->getBody0();
      const btCollisionObject* b = manifold->getBody1();
      if (a != robot && b != robot) continue;
      const bool robot_is_a = a == robot;
      const btCollisionObject* other = robot_is_a ? b : a;
      manifold->refreshContactPoints(a->getWorldTransform(), b->getWorldTransform());
      bool touching = false;
      for (int p = 0; p < manifold->getNumContacts(); ++p) {
        const btManifoldPoint& point = manifold->getContactPoint(p);
        const double distance_m = point.getDistance();
        if (distance_m > options.bump_contact_distance_m) continue;
        touching = true;
        const btVector3& on_robot =
            robot_is_a ? point.getPositionWorldOnA() : point.getPositionWorldOnB();
        const double bearing_S_rad =
            std::atan2(on_robot.y() - axis_W.y(), on_robot.x() - axis_W.x()) -
            scene.robot.start.yaw_rad;
        const int sw = BumpSwitchAtBearing(bearing_S_rad);
        scan.mask = static_cast<std::uint8_t>(scan.mask | (1u << sw));
        if (distance_m < scan.distance_m[sw]) {
          scan.distance_m[sw] = distance_m;
          scan.point_W[sw] = Eigen::Vector3d(on_robot.x(), on_robot.y(), on_robot.z());
        }
      }
      if (touching) scan.touched.emplace_back(other->getUserIndex(), other->getUserIndex2());
    }
    std::sort(scan.touched.begin(), scan.touched.end());
    scan.touched.erase(std::unique(scan.touched.begin(), scan.touched.end()), scan.touched.end());
    return scan;
  }

  std::optional<BumpEvent> Step() {
    const double dt = options.step_s;
    const double delta_heading_rad = rotate.Plan(dt);
    const double planned_s_m = translate.Plan(dt);
    const double mid_heading_rad =
        scene.robot.start.yaw_rad + heading_rad + delta_heading_rad / 2.0;
    const btVector3 direction_W(std::cos(mid_heading_rad), std::sin(mid_heading_rad), 0.0);
    const btVector3 before_W = robot->getWorldTransform().getOrigin();
    robot->setLinearVelocity(direction_W * (planned_s_m / dt));
    robot->setAngularVelocity(btVector3(0, 0, 0));
    world.stepSimulation(dt, 0, dt);
    ++steps;
    const btVector3 after_W = robot->getWorldTransform().getOrigin();
    const double actual_s_m = (after_W - before_W).dot(direction_W);
    translate.Advance(actual_s_m);
    rotate.Advance(delta_heading_rad);
    heading_rad += delta_heading_rad;

    const double encoder_s_m = Noisy(actual_s_m, scene.noise.odometry.translation_sigma_m);
    const double encoder_heading_rad =
        Noisy(delta_heading_rad, scene.noise.odometry.rotation_sigma_rad);
    translate_counter_m += encoder_s_m;
    rotate_counter_rad += encoder_heading_rad;
    const double odometry_mid_rad = odometry_yaw_rad + encoder_heading_rad / 2.0;
    odometry.x_m += encoder_s_m * std::cos(odometry_mid_rad);
    odometry.y_m += encoder_s_m * std::sin(odometry_mid_rad);
    odometry_yaw_rad += encoder_heading_rad;

    const ContactScan scan = ScanContacts();
    for (const auto& body : scan.touched) {
      if (!std::binary_search(touched.begin(), touched.end(), body)) ++collisions;
    }
    touched = scan.touched;
    const std::uint8_t closing = static_cast<std::uint8_t>(scan.mask & ~bump_mask);
    bump_mask = scan.mask;
    if (closing == 0) return std::nullopt;
    int first = -1;
    for (int sw = 0; sw < kBumpSwitchCount; ++sw) {
      if ((closing & (1u << sw)) && (first < 0 || scan.distance_m[sw] < scan.distance_m[first])) {
        first = sw;
      }
    }
    translate.Stop();
    rotate.Stop();
    robot->setLinearVelocity(btVector3(0, 0, 0));
    BumpEvent event;
    event.switch_index = first;
    event.switch_name = kBumpSwitchNames[static_cast<std::size_t>(first)];
    event.time_s = time_s();
    event.contact_point_W = scan.point_W[static_cast<std::size_t>(first)];
    bump_events.push_back(event);
    return event;
  }

  double time_s() const { return static_cast<double>(steps) * options.step_s; }

  Scene scene;
  WorldOptions options;
  btDefaultCollisionConfiguration collision_config;
  btCollisionDispatcher dispatcher;
  btDbvtBroadphase broadphase;
  btSequentialImpulseConstraintSolver solver;
  btDiscreteDynamicsWorld world;
  std::vector<std::unique_ptr<btCollisionShape>> shapes;
  std::vector<std::unique_ptr<btRigidBody>> bodies;
  std::vector<btRigidBody*> obstacle_bodies;
  btRigidBody* robot = nullptr;

  AxisController translate;
  AxisController rotate;
  double heading_rad = 0.0;  ///< rotate axis position, relative to the start yaw, unwrapped
  std::int64_t steps = 0;

  std::mt19937_64 rng;
  std::normal_distribution<double> normal{0.0, 1.0};
  Pose2 odometry;  ///< x, y integrated; yaw kept unwrapped in odometry_yaw_rad
  double odometry_yaw_rad = 0.0;
  double translate_counter_m = 0.0;
  double rotate_counter_rad = 0.0;

  std::uint8_t bump_mask = 0;
  std::vector<BumpEvent> bump_events;
  std::vector<std::pair<int, int>> touched;
  int collisions = 0;
};

World::World(const Scene& scene, const WorldOptions& options) {
  ValidateInputs(scene, options);
  impl_ = std::make_unique<Impl>(scene, options);
}

World::~World() = default;
World::World(World&&) noexcept = default;
World& World::operator=(World&&) noexcept = default;

void World::TranslateRelative(double distance_m) {
  if (!std::isfinite(distance_m)) {
    throw std::invalid_argument("World::TranslateRelative: distance_m must be finite");
  }
  impl_->translate.MoveRelative(distance_m);
}
void World::RotateRelative(double angle_rad) {
  if (!std::isfinite(angle_rad)) {
    throw std::invalid_argument("World::RotateRelative: angle_rad must be finite");
  }
  impl_->rotate.MoveRelative(angle_rad);
}
void World::RunTranslate(double velocity_mps) { impl_->translate.Run(velocity_mps); }
void World::RunRotate(double velocity_radps) { impl_->rotate.Run(velocity_radps); }
void World::SetTranslateVelocity(double velocity_mps) {
  impl_->translate.SetVelocityLimit(velocity_mps);
}
void World::SetTranslateAcceleration(double acceleration_mps2) {
  impl_->translate.SetAcceleration(acceleration_mps2);
}
void World::SetRotateVelocity(double velocity_radps) {
  impl_->rotate.SetVelocityLimit(velocity_radps);
}
void World::SetRotateAcceleration(double acceleration_radps2) {
  impl_->rotate.SetAcceleration(acceleration_radps2);
}
void World::HaltTranslate() { impl_->translate.Halt(); }
void World::HaltRotate() { impl_->rotate.Halt(); }
void World::Halt() {
  HaltTranslate();
  HaltRotate();
}

std::optional<BumpEvent> World::Step() { return impl_->Step(); }

RunResult World::RunUntilIdle(double timeout_s) {
  const double start_s = time_s();
  RunResult result;
  while (!idle()) {
    if (time_s() - start_s >= timeout_s) {
      result.outcome = RunOutcome::kTimeout;
      result.time_s = time_s();
      return result;
    }
    if (std::optional<BumpEvent> bump = Step()) {
      result.outcome = RunOutcome::kBumped;
      result.bump = bump;
      result.time_s = time_s();
      return result;
    }
  }
  result.outcome = RunOutcome::kDone;
  result.time_s = time_s();
  return result;
}

double World::time_s() const { return impl_->time_s(); }
double World::step_s() const { return impl_->options.step_s; }

Pose2 World::ground_truth_pose() const {
  const btVector3& origin = impl_->robot->getWorldTransform().getOrigin();
  return Pose2{origin.x(), origin.y(),
               WrapAngle(impl_->scene.robot.start.yaw_rad + impl_->heading_rad)};
}

Eigen::Isometry3d World::X_WB() const { return RobotInWorld(ground_truth_pose()); }

Pose2 World::odometry_pose() const {
  Pose2 pose = impl_->odometry;
  pose.yaw_rad = WrapAngle(impl_->odometry_yaw_rad);
  return pose;
}

double World::translate_counter_m() const { return impl_->translate_counter_m; }
double World::rotate_counter_rad() const { return impl_->rotate_counter_rad; }
bool World::translating() const { return impl_->translate.moving(); }
bool World::rotating() const { return impl_->rotate.moving(); }
bool World::idle() const { return !translating() && !rotating(); }
double World::translate_velocity_mps() const { return impl_->translate.velocity(); }
double World::rotate_velocity_radps() const { return impl_->rotate.velocity(); }
double World::translate_velocity_limit_mps() const { return impl_->translate.velocity_limit(); }
double World::translate_acceleration_limit_mps2() const { return impl_->translate.acceleration(); }
double World::rotate_velocity_limit_radps() const { return impl_->rotate.velocity_limit(); }
double World::rotate_acceleration_limit_radps2() const { return impl_->rotate.acceleration(); }
std::uint8_t World::bump_mask() const { return impl_->bump_mask; }
const std::vector<BumpEvent>& World::bump_events() const { return impl_->bump_events; }
int World::collision_count() const { return impl_->collisions; }

std::vector<Eigen::Isometry3d> World::obstacle_poses_W() const {
  std::vector<Eigen::Isometry3d> poses;
  poses.reserve(impl_->obstacle_bodies.size());
  for (const btRigidBody* body : impl_->obstacle_bodies) {
    const btTransform& X = body->getWorldTransform();
    const btQuaternion q = X.getRotation();
    Eigen::Isometry3d X_WO = Eigen::Isometry3d::Identity();
    X_WO.linear() = Eigen::Quaterniond(q.w(), q.x(), q.y(), q.z()).toRotationMatrix();
    X_WO.translation() = Eigen::Vector3d(X.getOrigin().x(), X.getOrigin().y(), X.getOrigin().z());
    poses.push_back(X_WO);
  }
  return poses;
}

const Scene& World::scene() const { return impl_->scene; }
const WorldOptions& World::options() const { return impl_->options; }

}  // namespace fbn::sim
