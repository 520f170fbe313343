#pragma once
/// @file
/// The messages of the FBN links (robot/remote/fbn_link.proto, docs/remote.md) as C++ values, and
/// their encoding to and decoding from the bytes of one ZeroMQ message.
///
/// Decoding is the door every received byte passes: it never throws or aborts, whatever the
/// bytes. It returns a DecodeResult naming what is wrong — unparsable bytes, another protocol
/// version, a missing field, image bytes that are not width × height, a value beyond the limits
/// below, a non-finite number, an unknown enum value — or a LinkMessage whose every field holds
/// (finite, within limits, consistent). tests/fuzz/link_message_fuzz.cc drives it.
///
/// Encoding writes kProtocolVersion and trusts its input (the servers check what a backend gave
/// before they encode it); a Frame's image must be CV_8UC1 (aborts otherwise).

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include <Eigen/Core>

#include "nav/calibration.h"
#include "nav/pose2.h"
#include "robot/hal/hal.h"
#include "robot/remote/sim_truth.h"

namespace fbn::robot::remote {

/// The version this build speaks. Peers of another version get an error, never a guess.
inline constexpr std::uint32_t kProtocolVersion = 1;

/// Limits decoding enforces.
inline constexpr int kMaxImageSide_px = 4096;  ///< a frame's width and height: 1 … 4096
/// One message: the largest frame (4096 × 4096 bytes) and room for the rest.
inline constexpr std::size_t kMaxMessageBytes = std::size_t{17} << 20;
inline constexpr std::size_t kMaxTextBytes = 4096;  ///< status messages, health details
inline constexpr std::size_t kMaxNameBytes = 64;    ///< panel names, cycle kinds and outcomes
inline constexpr int kMaxPanels = 32;               ///< panels in one CycleStatus
inline constexpr std::size_t kMaxPanelBytes = std::size_t{4} << 20;  ///< one panel's PNG
/// |distance|, |angle| and |velocity| of a robot command, in SI units.
inline constexpr double kMaxCommandMagnitude = 1e3;
/// A Wait or WaitSlice duration: 0 … this.
inline constexpr double kMaxWaitDuration_s = 1e5;

enum class Role { kCamera, kRobot };
const char* ToString(Role role);  ///< "camera", "robot"

/// What the HAL's const getters answer: the state after every robot command.
struct RobotState {
  nav::Pose2 odometry_W;
  std::uint8_t bump_mask = 0;  ///< bit i: switch i closed; i < nav::kBumpSwitchCount
  bool moving = false;
  RobotHealth health;
};

struct Hello {
  Role role = Role::kCamera;
};

struct HelloReply {
  Role role = Role::kCamera;
  HalClock clock = HalClock::kSystem;
  std::optional<nav::PinholeCamera> camera;  ///< set iff role is kCamera
  std::optional<RobotState> state;           ///< set iff role is kRobot
};

struct GrabRequest {};

/// A camera server's answer to a GrabRequest. When status is ok: model is set and the image is
/// CV_8UC1 of the model's size; otherwise the image is empty.
struct Frame {
  HalStatus status;
  CameraFrame frame;
  std::optional<nav::PinholeCamera> model;
  std::uint64_t sequence = 0;  ///< frames the server grabbed before this one
};

struct TranslateCommand {
  double distance_m = 0.0;
};
struct RotateCommand {
  double angle_rad = 0.0;
};
struct TranslateVelocityCommand {
  double velocity_mps = 0.0;
};
struct RotateVelocityCommand {
  double velocity_radps = 0.0;
};
struct HaltCommand {};
/// Let duration_s pass on the robot, or the part of it one slice holds (docs/remote.md).
struct WaitCommand {
  double duration_s = 0.0;
};
/// Wait until the axes rest, a bump switch closes, max_duration_s passes or the slice is over.
struct WaitSliceCommand {
  double max_duration_s = 0.0;
};
struct StateQuery {};

struct RobotCommand {
  std::variant<TranslateCommand, RotateCommand, TranslateVelocityCommand, RotateVelocityCommand,
               HaltCommand, WaitCommand, WaitSliceCommand, StateQuery>
      command;
};

/// The answer to a WaitCommand or WaitSliceCommand. A slice that is neither at rest (for a
/// WaitSlice) nor over its duration, and not bumped or failed, ended for its wall time: ask again.
struct WaitReply {
  MotionResult result;         ///< the slice's; end_time_s on the server's clock
  double start_time_s = 0.0;   ///< the server's clock when the slice began
  bool at_rest = false;        ///< the axes rest at the end of the slice
  bool duration_over = false;  ///< the duration asked for has passed (to the backend's step)
};

struct RobotReply {
  HalStatus status;               ///< the command's (for a wait: its result's)
  std::optional<WaitReply> wait;  ///< set iff the command was a wait
  RobotState state;               ///< after the command
};

struct Heartbeat {};
struct Bye {};

/// A request the server could not serve: malformed, another version, not attached.
struct ErrorReply {
  HalStatus status;  ///< never ok
};

struct StatusPanel {
  std::string name;  ///< 1 … kMaxNameBytes bytes
  std::string png;   ///< a PNG file (checked: its signature), ≤ kMaxPanelBytes
};

/// Simulation only: asks a robot server for its simulator's ground truth
/// (robot/remote/sim_truth.h).
struct SimTruthQuery {};

/// A robot server's answer to a SimTruthQuery. Decoding checks every number finite, time_s ≥ 0,
/// at most kMaxTruthObstacles obstacles, each rotation a quaternion within
/// kUnitRotationTolerance of unit (normalised, so an accepted rotation is orthonormal to
/// rounding). The encoder writes each rotation as its unit quaternion (Eigen's conversion, then
/// normalised), so a rotation comes back equal to about 1e-15, translations, pose and time
/// exactly.
struct SimTruthReply {
  SimTruth truth;
};

/// What is wrong with `truth` as a server would send it — a number not finite, a negative time,
/// too many obstacles, a rotation matrix not orthonormal within kUnitRotationTolerance or not
/// proper (a reflection) — naming the field ("sim_truth_reply.obstacles[3].rotation: not a
/// rotation (RᵀR − I up to 0.02, det 1.01)"); nullopt when it is fine. A truth that passes decodes.
std::optional<std::string> SimTruthProblem(const SimTruth& truth);

/// One navigator cycle, for the user interface (issue 12).
struct CycleStatus {
  int cycle_index = 0;    ///< ≥ 0
  std::string kind;       ///< CycleKind as ToString writes it; ≤ kMaxNameBytes
  nav::Pose2 odometry_W;  ///< where the cycle ended
  std::string outcome;    ///< the run's outcome so far; ≤ kMaxNameBytes
  Eigen::Vector2d goal_W = Eigen::Vector2d::Zero();
  std::vector<StatusPanel> panels;  ///< ≤ kMaxPanels
};

using LinkBody =
    std::variant<Hello, HelloReply, GrabRequest, Frame, RobotCommand, RobotReply, Heartbeat, Bye,
                 ErrorReply, CycleStatus, SimTruthQuery, SimTruthReply>;

/// One message on a link.
struct LinkMessage {
  std::uint64_t request_id = 0;  ///< a reply carries its request's; 0 for one-way messages
  std::uint64_t session_id = 0;  ///< the client's
  LinkBody body;
};

/// The bytes of one ZeroMQ message, at kProtocolVersion.
std::string EncodeMessage(const LinkMessage& message);

/// Why bytes did not decode.
enum class DecodeError {
  kNone,
  kUnparsable,    ///< not a protocol-buffers Envelope, or larger than kMaxMessageBytes
  kWrongVersion,  ///< another protocol version (DecodeResult::peer_version says which)
  kMissingField,  ///< a field the message needs is absent
  kBadSize,       ///< image bytes not width × height, or a frame not of its model's size
  kBeyondLimits,  ///< a size, count, length or magnitude beyond the limits above
  kNotFinite,     ///< a NaN or infinite number
  kUnknownEnum,   ///< an enum value this version does not know
  kBadValue,      ///< inconsistent: a bump name not of its index, an invalid camera model, …
};
const char* ToString(DecodeError error);

struct DecodeResult {
  DecodeError error = DecodeError::kNone;
  /// What is wrong, naming the field: "frame.image: 76799 bytes, expected 320 × 240 = 76800".
  std::string problem;
  /// The peer's protocol_version when the envelope parsed (0 when it did not or had none).
  std::uint32_t peer_version = 0;
  /// The message when ok; request_id and session_id also when only the body is bad, so the
  /// error reply can carry them.
  LinkMessage message;
  bool ok() const { return error == DecodeError::kNone; }
};

/// Decodes and checks one message. Never throws, never aborts.
DecodeResult DecodeMessage(std::string_view bytes);

}  // namespace fbn::robot::remote
