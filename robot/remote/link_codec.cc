#include "robot/remote/link_codec.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <limits>
#include <string>

#include <Eigen/Geometry>

#include "nav/bump_switches.h"
#include "robot/remote/fbn_link.pb.h"

namespace fbn::robot::remote {
namespace {

namespace pb = ::fbn::link;

/// The first problem found while decoding: its kind and the text naming the field.
struct Problem {
  DecodeError error = DecodeError::kNone;
  std::string text;
};
using Check = std::optional<Problem>;

Problem Fail(DecodeError error, const std::string& field, const std::string& what) {
  return {error, field + ": " + what};
}

std::string Number(double value) {
  char text[32];
  std::snprintf(text, sizeof text, "%g", value);
  return text;
}

// ---- encoding -------------------------------------------------------------------------------

pb::HalError ToProto(HalError error) {
  switch (error) {
    case HalError::kNone:
      return pb::HAL_ERROR_NONE;
    case HalError::kTimeout:
      return pb::HAL_ERROR_TIMEOUT;
    case HalError::kDisconnected:
      return pb::HAL_ERROR_DISCONNECTED;
    case HalError::kProtocol:
      return pb::HAL_ERROR_PROTOCOL;
    case HalError::kDevice:
      return pb::HAL_ERROR_DEVICE;
    case HalError::kInterrupted:
      return pb::HAL_ERROR_INTERRUPTED;
  }
  std::abort();
}

pb::HalClock ToProto(HalClock clock) {
  switch (clock) {
    case HalClock::kSimulated:
      return pb::HAL_CLOCK_SIMULATED;
    case HalClock::kSystem:
      return pb::HAL_CLOCK_SYSTEM;
    case HalClock::kMedia:
      return pb::HAL_CLOCK_MEDIA;
  }
  std::abort();
}

pb::Role ToProto(Role role) { return role == Role::kCamera ? pb::ROLE_CAMERA : pb::ROLE_ROBOT; }

pb::MotionOutcome ToProto(MotionOutcome outcome) {
  switch (outcome) {
    case MotionOutcome::kDone:
      return pb::MOTION_OUTCOME_DONE;
    case MotionOutcome::kBumped:
      return pb::MOTION_OUTCOME_BUMPED;
    case MotionOutcome::kTimeout:
      return pb::MOTION_OUTCOME_TIMEOUT;
    case MotionOutcome::kFault:
      return pb::MOTION_OUTCOME_FAULT;
  }
  std::abort();
}

void Fill(const HalStatus& status, pb::HalStatus& out) {
  out.set_error(ToProto(status.error));
  out.set_message(status.message);
}

void Fill(const nav::PinholeCamera& model, pb::CameraModel& out) {
  out.set_width_px(static_cast<std::uint32_t>(model.width_px()));
  out.set_height_px(static_cast<std::uint32_t>(model.height_px()));
  out.set_alpha_x_px(model.alpha_x_px());
  out.set_alpha_y_px(model.alpha_y_px());
  out.set_c_x_px(model.c_x_px());
  out.set_c_y_px(model.c_y_px());
}

void Fill(const nav::Pose2& pose, pb::Pose2& out) {
  out.set_x_m(pose.x_m);
  out.set_y_m(pose.y_m);
  out.set_yaw_rad(pose.yaw_rad);
}

void Fill(const RobotState& state, pb::RobotState& out) {
  Fill(state.odometry_W, *out.mutable_odometry());
  out.set_bump_mask(state.bump_mask);
  out.set_moving(state.moving);
  out.mutable_health()->set_connected(state.health.connected);
  out.mutable_health()->set_detail(state.health.detail);
}

void Fill(const MotionResult& result, pb::MotionResult& out) {
  out.set_outcome(ToProto(result.outcome));
  if (result.bump) {
    out.mutable_bump()->set_index(static_cast<std::uint32_t>(result.bump->switch_index));
    out.mutable_bump()->set_name(result.bump->switch_name);
    out.mutable_bump()->set_time_s(result.bump->time_s);
  }
  Fill(result.status, *out.mutable_status());
  out.set_end_time_s(result.end_time_s);
}

void Fill(const Frame& frame, pb::Frame& out) {
  Fill(frame.status, *out.mutable_status());
  out.set_sequence(frame.sequence);
  if (!frame.status.ok()) return;
  const cv::Mat& image = frame.frame.image;
  if (image.type() != CV_8UC1) std::abort();  // precondition: the servers check first
  out.set_timestamp_s(frame.frame.timestamp_s);
  out.set_width_px(static_cast<std::uint32_t>(image.cols));
  out.set_height_px(static_cast<std::uint32_t>(image.rows));
  if (frame.model) Fill(*frame.model, *out.mutable_model());
  std::string& bytes = *out.mutable_image();
  bytes.resize(image.total());
  for (int row = 0; row < image.rows; ++row) {
    std::memcpy(bytes.data() + static_cast<std::size_t>(row) * image.cols, image.ptr(row),
                static_cast<std::size_t>(image.cols));
  }
}

struct CommandFiller {
  pb::RobotCommand& out;
  void operator()(const TranslateCommand& c) {
    out.mutable_translate()->set_distance_m(c.distance_m);
  }
  void operator()(const RotateCommand& c) { out.mutable_rotate()->set_angle_rad(c.angle_rad); }
  void operator()(const TranslateVelocityCommand& c) {
    out.mutable_set_translate_velocity()->set_velocity_mps(c.velocity_mps);
  }
  void operator()(const RotateVelocityCommand& c) {
    out.mutable_set_rotate_velocity()->set_velocity_radps(c.velocity_radps);
  }
  void operator()(const HaltCommand&) { out.mutable_halt(); }
  void operator()(const WaitCommand& c) { out.mutable_wait()->set_duration_s(c.duration_s); }
  void operator()(const WaitSliceCommand& c) {
    out.mutable_wait_slice()->set_max_duration_s(c.max_duration_s);
  }
  void operator()(const StateQuery&) { out.mutable_state_query(); }
};

void Fill(const RobotReply& reply, pb::RobotReply& out) {
  Fill(reply.status, *out.mutable_status());
  if (reply.wait) {
    Fill(reply.wait->result, *out.mutable_wait()->mutable_result());
    out.mutable_wait()->set_start_time_s(reply.wait->start_time_s);
    out.mutable_wait()->set_at_rest(reply.wait->at_rest);
    out.mutable_wait()->set_duration_over(reply.wait->duration_over);
  }
  Fill(reply.state, *out.mutable_state());
}

void Fill(const CycleStatus& status, pb::CycleStatus& out) {
  out.set_cycle_index(static_cast<std::uint32_t>(status.cycle_index));
  out.set_kind(status.kind);
  Fill(status.odometry_W, *out.mutable_odometry());
  out.set_outcome(status.outcome);
  out.mutable_goal()->set_x_m(status.goal_W.x());
  out.mutable_goal()->set_y_m(status.goal_W.y());
  for (const StatusPanel& panel : status.panels) {
    pb::Panel& p = *out.add_panels();
    p.set_name(panel.name);
    p.set_png(panel.png);
  }
}

void Fill(const Eigen::Isometry3d& X, pb::RigidPose& out) {
  out.set_x_m(X.translation().x());
  out.set_y_m(X.translation().y());
  out.set_z_m(X.translation().z());
  const Eigen::Matrix3d R = X.linear();
  const Eigen::Quaterniond q = Eigen::Quaterniond(R).normalized();
  out.set_qw(q.w());
  out.set_qx(q.x());
  out.set_qy(q.y());
  out.set_qz(q.z());
}

void Fill(const SimTruth& truth, pb::SimTruthReply& out) {
  Fill(truth.pose_W, *out.mutable_pose());
  out.set_time_s(truth.time_s);
  for (const Eigen::Isometry3d& X_WO : truth.obstacles_W) Fill(X_WO, *out.add_obstacles());
}

struct BodyFiller {
  pb::Envelope& out;
  void operator()(const Hello& m) { out.mutable_hello()->set_role(ToProto(m.role)); }
  void operator()(const HelloReply& m) {
    pb::HelloReply& r = *out.mutable_hello_reply();
    r.set_role(ToProto(m.role));
    r.set_clock(ToProto(m.clock));
    if (m.camera) Fill(*m.camera, *r.mutable_camera());
    if (m.state) Fill(*m.state, *r.mutable_state());
  }
  void operator()(const GrabRequest&) { out.mutable_grab_request(); }
  void operator()(const Frame& m) { Fill(m, *out.mutable_frame()); }
  void operator()(const RobotCommand& m) {
    std::visit(CommandFiller{*out.mutable_robot_command()}, m.command);
  }
  void operator()(const RobotReply& m) { Fill(m, *out.mutable_robot_reply()); }
  void operator()(const Heartbeat&) { out.mutable_heartbeat(); }
  void operator()(const Bye&) { out.mutable_bye(); }
  void operator()(const ErrorReply& m) {
    out.mutable_error_reply()->set_error(ToProto(m.status.error));
    out.mutable_error_reply()->set_message(m.status.message);
  }
  void operator()(const CycleStatus& m) { Fill(m, *out.mutable_cycle_status()); }
  void operator()(const SimTruthQuery&) { out.mutable_sim_truth_query(); }
  void operator()(const SimTruthReply& m) { Fill(m.truth, *out.mutable_sim_truth_reply()); }
};

// ---- decoding: every field checked ------------------------------------------------------------

Check Finite(const std::string& field, double value) {
  if (std::isfinite(value)) return std::nullopt;
  return Fail(DecodeError::kNotFinite, field, "not finite (" + Number(value) + ")");
}

Check Magnitude(const std::string& field, double value, double limit) {
  if (Check c = Finite(field, value)) return c;
  if (std::abs(value) <= limit) return std::nullopt;
  return Fail(DecodeError::kBeyondLimits, field,
              Number(value) + " beyond the limit of ±" + Number(limit));
}

Check Duration(const std::string& field, double value) {
  if (Check c = Finite(field, value)) return c;
  if (value >= 0.0 && value <= kMaxWaitDuration_s) return std::nullopt;
  return Fail(DecodeError::kBeyondLimits, field,
              Number(value) + " s not in 0 … " + Number(kMaxWaitDuration_s) + " s");
}

Check Text(const std::string& field, const std::string& text, std::size_t limit) {
  if (text.size() <= limit) return std::nullopt;
  return Fail(DecodeError::kBeyondLimits, field,
              std::to_string(text.size()) + " bytes, more than " + std::to_string(limit));
}

Check Decode(const std::string& field, pb::HalError in, HalError& out) {
  switch (in) {
    case pb::HAL_ERROR_NONE:
      out = HalError::kNone;
      return std::nullopt;
    case pb::HAL_ERROR_TIMEOUT:
      out = HalError::kTimeout;
      return std::nullopt;
    case pb::HAL_ERROR_DISCONNECTED:
      out = HalError::kDisconnected;
      return std::nullopt;
    case pb::HAL_ERROR_PROTOCOL:
      out = HalError::kProtocol;
      return std::nullopt;
    case pb::HAL_ERROR_DEVICE:
      out = HalError::kDevice;
      return std::nullopt;
    case pb::HAL_ERROR_INTERRUPTED:
      out = HalError::kInterrupted;
      return std::nullopt;
    default:
      break;
  }
  return Fail(DecodeError::kUnknownEnum, field, "unknown value " + std::to_string(in));
}

Check Decode(const std::string& field, pb::HalClock in, HalClock& out) {
  switch (in) {
    case pb::HAL_CLOCK_SIMULATED:
      out = HalClock::kSimulated;
      return std::nullopt;
    case pb::HAL_CLOCK_SYSTEM:
      out = HalClock::kSystem;
      return std::nullopt;
    case pb::HAL_CLOCK_MEDIA:
      out = HalClock::kMedia;
      return std::nullopt;
    case pb::HAL_CLOCK_UNSPECIFIED:
      return Fail(DecodeError::kMissingField, field, "missing");
    default:
      break;
  }
  return Fail(DecodeError::kUnknownEnum, field, "unknown value " + std::to_string(in));
}

Check Decode(const std::string& field, pb::Role in, Role& out) {
  switch (in) {
    case pb::ROLE_CAMERA:
      out = Role::kCamera;
      return std::nullopt;
    case pb::ROLE_ROBOT:
      out = Role::kRobot;
      return std::nullopt;
    case pb::ROLE_UNSPECIFIED:
      return Fail(DecodeError::kMissingField, field, "missing");
    default:
      break;
  }
  return Fail(DecodeError::kUnknownEnum, field, "unknown value " + std::to_string(in));
}

Check Decode(const std::string& field, pb::MotionOutcome in, MotionOutcome& out) {
  switch (in) {
    case pb::MOTION_OUTCOME_DONE:
      out = MotionOutcome::kDone;
      return std::nullopt;
    case pb::MOTION_OUTCOME_BUMPED:
      out = MotionOutcome::kBumped;
      return std::nullopt;
    case pb::MOTION_OUTCOME_TIMEOUT:
      out = MotionOutcome::kTimeout;
      return std::nullopt;
    case pb::MOTION_OUTCOME_FAULT:
      out = MotionOutcome::kFault;
      return std::nullopt;
    case pb::MOTION_OUTCOME_UNSPECIFIED:
      return Fail(DecodeError::kMissingField, field, "missing");
    default:
      break;
  }
  return Fail(DecodeError::kUnknownEnum, field, "unknown value " + std::to_string(in));
}

Check Decode(const std::string& field, const pb::HalStatus& in, HalStatus& out) {
  if (Check c = Decode(field + ".error", in.error(), out.error)) return c;
  if (Check c = Text(field + ".message", in.message(), kMaxTextBytes)) return c;
  out.message = in.message();
  return std::nullopt;
}

Check Decode(const std::string& field, const pb::CameraModel& in,
             std::optional<nav::PinholeCamera>& out) {
  const auto side = [&](const char* name, std::uint32_t px) -> Check {
    if (px >= 1 && px <= static_cast<std::uint32_t>(kMaxImageSide_px)) return std::nullopt;
    return Fail(DecodeError::kBeyondLimits, field + "." + name,
                std::to_string(px) + " px not in 1 … " + std::to_string(kMaxImageSide_px));
  };
  if (Check c = side("width_px", in.width_px())) return c;
  if (Check c = side("height_px", in.height_px())) return c;
  const double values[] = {in.alpha_x_px(), in.alpha_y_px(), in.c_x_px(), in.c_y_px()};
  const char* names[] = {".alpha_x_px", ".alpha_y_px", ".c_x_px", ".c_y_px"};
  for (int i = 0; i < 4; ++i) {
    if (Check c = Finite(field + names[i], values[i])) return c;
  }
  if (!(in.alpha_x_px() > 0.0) || !(in.alpha_y_px() > 0.0)) {
    return Fail(DecodeError::kBadValue, field, "focal lengths must be positive");
  }
  try {
    out.emplace(static_cast<int>(in.width_px()), static_cast<int>(in.height_px()), in.alpha_x_px(),
                in.alpha_y_px(), in.c_x_px(), in.c_y_px());
  } catch (const std::exception& e) {
    return Fail(DecodeError::kBadValue, field, e.what());
  }
  return std::nullopt;
}

Check Decode(const std::string& field, const pb::Pose2& in, nav::Pose2& out) {
  if (Check c = Finite(field + ".x_m", in.x_m())) return c;
  if (Check c = Finite(field + ".y_m", in.y_m())) return c;
  if (Check c = Finite(field + ".yaw_rad", in.yaw_rad())) return c;
  out = {in.x_m(), in.y_m(), in.yaw_rad()};
  return std::nullopt;
}

Check Decode(const std::string& field, const pb::RobotState& in, RobotState& out) {
  if (!in.has_odometry()) return Fail(DecodeError::kMissingField, field + ".odometry", "missing");
  if (!in.has_health()) return Fail(DecodeError::kMissingField, field + ".health", "missing");
  if (Check c = Decode(field + ".odometry", in.odometry(), out.odometry_W)) return c;
  if (in.bump_mask() >= (1u << nav::kBumpSwitchCount)) {
    return Fail(DecodeError::kBeyondLimits, field + ".bump_mask",
                std::to_string(in.bump_mask()) + " has bits beyond the " +
                    std::to_string(nav::kBumpSwitchCount) + " switches");
  }
  out.bump_mask = static_cast<std::uint8_t>(in.bump_mask());
  out.moving = in.moving();
  if (Check c = Text(field + ".health.detail", in.health().detail(), kMaxTextBytes)) return c;
  out.health = {in.health().connected(), in.health().detail()};
  return std::nullopt;
}

Check Decode(const std::string& field, const pb::BumpReport& in, BumpReport& out) {
  if (in.index() >= static_cast<std::uint32_t>(nav::kBumpSwitchCount)) {
    return Fail(
        DecodeError::kBeyondLimits, field + ".index",
        std::to_string(in.index()) + " not in 0 … " + std::to_string(nav::kBumpSwitchCount - 1));
  }
  const std::string_view expected = nav::kBumpSwitchNames[in.index()];
  if (in.name() != expected) {
    return Fail(DecodeError::kBadValue, field + ".name",
                "\"" + in.name().substr(0, kMaxNameBytes) + "\" is not switch " +
                    std::to_string(in.index()) + " (\"" + std::string(expected) + "\")");
  }
  if (Check c = Finite(field + ".time_s", in.time_s())) return c;
  out = {static_cast<int>(in.index()), in.name(), in.time_s()};
  return std::nullopt;
}

Check Decode(const std::string& field, const pb::MotionResult& in, MotionResult& out) {
  if (Check c = Decode(field + ".outcome", in.outcome(), out.outcome)) return c;
  const bool bumped = out.outcome == MotionOutcome::kBumped;
  if (bumped != in.has_bump()) {
    return Fail(bumped ? DecodeError::kMissingField : DecodeError::kBadValue, field + ".bump",
                bumped ? "missing for a bump" : "set for an outcome that is not a bump");
  }
  if (bumped) {
    out.bump.emplace();
    if (Check c = Decode(field + ".bump", in.bump(), *out.bump)) return c;
  }
  if (!in.has_status()) return Fail(DecodeError::kMissingField, field + ".status", "missing");
  if (Check c = Decode(field + ".status", in.status(), out.status)) return c;
  if (Check c = Finite(field + ".end_time_s", in.end_time_s())) return c;
  out.end_time_s = in.end_time_s();
  return std::nullopt;
}

Check DecodeBody(const pb::Hello& in, LinkBody& out) {
  Hello hello;
  if (Check c = Decode("hello.role", in.role(), hello.role)) return c;
  out = hello;
  return std::nullopt;
}

Check DecodeBody(const pb::HelloReply& in, LinkBody& out) {
  HelloReply reply;
  if (Check c = Decode("hello_reply.role", in.role(), reply.role)) return c;
  if (Check c = Decode("hello_reply.clock", in.clock(), reply.clock)) return c;
  const bool camera = reply.role == Role::kCamera;
  if (camera != in.has_camera()) {
    return Fail(camera ? DecodeError::kMissingField : DecodeError::kBadValue, "hello_reply.camera",
                camera ? "missing for a camera server" : "set by a robot server");
  }
  if (camera == in.has_state()) {
    return Fail(camera ? DecodeError::kBadValue : DecodeError::kMissingField, "hello_reply.state",
                camera ? "set by a camera server" : "missing for a robot server");
  }
  if (camera) {
    if (Check c = Decode("hello_reply.camera", in.camera(), reply.camera)) return c;
  } else {
    reply.state.emplace();
    if (Check c = Decode("hello_reply.state", in.state(), *reply.state)) return c;
  }
  out = reply;
  return std::nullopt;
}

Check DecodeImage(const pb::Frame& in, Frame& frame) {
  if (!in.has_timestamp_s()) {
    return Fail(DecodeError::kMissingField, "frame.timestamp_s", "missing");
  }
  if (Check c = Finite("frame.timestamp_s", in.timestamp_s())) return c;
  if (!in.has_model()) return Fail(DecodeError::kMissingField, "frame.model", "missing");
  if (Check c = Decode("frame.model", in.model(), frame.model)) return c;
  const std::uint32_t w = in.width_px(), h = in.height_px();
  if (static_cast<int>(w) != frame.model->width_px() ||
      static_cast<int>(h) != frame.model->height_px()) {
    return Fail(DecodeError::kBadSize, "frame",
                std::to_string(w) + " × " + std::to_string(h) + " px, its model " +
                    std::to_string(frame.model->width_px()) + " × " +
                    std::to_string(frame.model->height_px()));
  }
  const std::size_t expected = std::size_t{w} * h;
  if (in.image().size() != expected) {
    return Fail(DecodeError::kBadSize, "frame.image",
                std::to_string(in.image().size()) + " bytes, expected " + std::to_string(w) +
                    " × " + std::to_string(h) + " = " + std::to_string(expected));
  }
  frame.frame.timestamp_s = in.timestamp_s();
  frame.frame.image.create(static_cast<int>(h), static_cast<int>(w), CV_8UC1);
  std::memcpy(frame.frame.image.data, in.image().data(), expected);
  return std::nullopt;
}

Check DecodeBody(const pb::Frame& in, LinkBody& out) {
  Frame frame;
  if (!in.has_status()) return Fail(DecodeError::kMissingField, "frame.status", "missing");
  if (Check c = Decode("frame.status", in.status(), frame.status)) return c;
  frame.sequence = in.sequence();
  if (frame.status.ok()) {
    if (Check c = DecodeImage(in, frame)) return c;
  } else if (!in.image().empty()) {
    return Fail(DecodeError::kBadSize, "frame.image", "bytes in a failed grab");
  }
  out = std::move(frame);
  return std::nullopt;
}

/// A command of one value (Command{value}): present, finite, within its limit (a magnitude, or
/// for a duration the wait range).
template <typename Command>
Check OneValue(const std::string& field, bool has, double value, bool duration, RobotCommand& out) {
  if (!has) return Fail(DecodeError::kMissingField, field, "missing");
  const Check c = duration ? Duration(field, value) : Magnitude(field, value, kMaxCommandMagnitude);
  if (c) return c;
  out.command = Command{value};
  return std::nullopt;
}

Check DecodeBody(const pb::RobotCommand& in, LinkBody& out) {
  RobotCommand command;
  const std::string f = "robot_command.";
  Check c;
  switch (in.command_case()) {
    case pb::RobotCommand::kTranslate: {
      const pb::Translate& m = in.translate();
      c = OneValue<TranslateCommand>(f + "translate.distance_m", m.has_distance_m(), m.distance_m(),
                                     false, command);
      break;
    }
    case pb::RobotCommand::kRotate: {
      const pb::Rotate& m = in.rotate();
      c = OneValue<RotateCommand>(f + "rotate.angle_rad", m.has_angle_rad(), m.angle_rad(), false,
                                  command);
      break;
    }
    case pb::RobotCommand::kSetTranslateVelocity: {
      const pb::SetTranslateVelocity& m = in.set_translate_velocity();
      c = OneValue<TranslateVelocityCommand>(f + "set_translate_velocity.velocity_mps",
                                             m.has_velocity_mps(), m.velocity_mps(), false,
                                             command);
      break;
    }
    case pb::RobotCommand::kSetRotateVelocity: {
      const pb::SetRotateVelocity& m = in.set_rotate_velocity();
      c = OneValue<RotateVelocityCommand>(f + "set_rotate_velocity.velocity_radps",
                                          m.has_velocity_radps(), m.velocity_radps(), false,
                                          command);
      break;
    }
    case pb::RobotCommand::kWait: {
      const pb::Wait& m = in.wait();
      c = OneValue<WaitCommand>(f + "wait.duration_s", m.has_duration_s(), m.duration_s(), true,
                                command);
      break;
    }
    case pb::RobotCommand::kWaitSlice: {
      const pb::WaitSlice& m = in.wait_slice();
      c = OneValue<WaitSliceCommand>(f + "wait_slice.max_duration_s", m.has_max_duration_s(),
                                     m.max_duration_s(), true, command);
      break;
    }
    case pb::RobotCommand::kHalt:
      command.command = HaltCommand{};
      break;
    case pb::RobotCommand::kStateQuery:
      command.command = StateQuery{};
      break;
    case pb::RobotCommand::COMMAND_NOT_SET:
      return Fail(DecodeError::kMissingField, "robot_command", "no command");
  }
  if (c) return c;
  out = command;
  return std::nullopt;
}

Check DecodeBody(const pb::RobotReply& in, LinkBody& out) {
  RobotReply reply;
  if (!in.has_status()) return Fail(DecodeError::kMissingField, "robot_reply.status", "missing");
  if (Check c = Decode("robot_reply.status", in.status(), reply.status)) return c;
  if (in.has_wait()) {
    const pb::WaitReply& w = in.wait();
    WaitReply wait;
    if (!w.has_result()) {
      return Fail(DecodeError::kMissingField, "robot_reply.wait.result", "missing");
    }
    if (Check c = Decode("robot_reply.wait.result", w.result(), wait.result)) return c;
    if (!w.has_start_time_s()) {
      return Fail(DecodeError::kMissingField, "robot_reply.wait.start_time_s", "missing");
    }
    if (Check c = Finite("robot_reply.wait.start_time_s", w.start_time_s())) return c;
    wait.start_time_s = w.start_time_s();
    wait.at_rest = w.at_rest();
    wait.duration_over = w.duration_over();
    reply.wait = wait;
  }
  if (!in.has_state()) return Fail(DecodeError::kMissingField, "robot_reply.state", "missing");
  if (Check c = Decode("robot_reply.state", in.state(), reply.state)) return c;
  out = reply;
  return std::nullopt;
}

Check DecodeBody(const pb::ErrorReply& in, LinkBody& out) {
  ErrorReply reply;
  if (Check c = Decode("error_reply.error", in.error(), reply.status.error)) return c;
  if (reply.status.ok()) {
    return Fail(DecodeError::kBadValue, "error_reply.error", "an error reply without an error");
  }
  if (Check c = Text("error_reply.message", in.message(), kMaxTextBytes)) return c;
  reply.status.message = in.message();
  out = reply;
  return std::nullopt;
}

constexpr unsigned char kPngSignature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1A, '\n'};

Check DecodePanel(const std::string& field, const pb::Panel& in, StatusPanel& out) {
  if (in.name().empty()) return Fail(DecodeError::kMissingField, field + ".name", "missing");
  if (Check c = Text(field + ".name", in.name(), kMaxNameBytes)) return c;
  if (in.png().size() > kMaxPanelBytes) {
    return Fail(
        DecodeError::kBeyondLimits, field + ".png",
        std::to_string(in.png().size()) + " bytes, more than " + std::to_string(kMaxPanelBytes));
  }
  if (in.png().size() < sizeof kPngSignature ||
      std::memcmp(in.png().data(), kPngSignature, sizeof kPngSignature) != 0) {
    return Fail(DecodeError::kBadValue, field + ".png", "not a PNG file (no PNG signature)");
  }
  out = {in.name(), in.png()};
  return std::nullopt;
}

Check DecodeBody(const pb::CycleStatus& in, LinkBody& out) {
  CycleStatus status;
  if (in.cycle_index() > static_cast<std::uint32_t>(std::numeric_limits<int>::max())) {
    return Fail(DecodeError::kBeyondLimits, "cycle_status.cycle_index",
                std::to_string(in.cycle_index()) + " beyond the int range");
  }
  status.cycle_index = static_cast<int>(in.cycle_index());
  if (in.kind().empty()) return Fail(DecodeError::kMissingField, "cycle_status.kind", "missing");
  if (Check c = Text("cycle_status.kind", in.kind(), kMaxNameBytes)) return c;
  if (Check c = Text("cycle_status.outcome", in.outcome(), kMaxNameBytes)) return c;
  if (!in.has_odometry()) {
    return Fail(DecodeError::kMissingField, "cycle_status.odometry", "missing");
  }
  if (Check c = Decode("cycle_status.odometry", in.odometry(), status.odometry_W)) return c;
  if (!in.has_goal()) return Fail(DecodeError::kMissingField, "cycle_status.goal", "missing");
  if (Check c = Finite("cycle_status.goal.x_m", in.goal().x_m())) return c;
  if (Check c = Finite("cycle_status.goal.y_m", in.goal().y_m())) return c;
  if (in.panels_size() > kMaxPanels) {
    return Fail(
        DecodeError::kBeyondLimits, "cycle_status.panels",
        std::to_string(in.panels_size()) + " panels, more than " + std::to_string(kMaxPanels));
  }
  status.kind = in.kind();
  status.outcome = in.outcome();
  status.goal_W = {in.goal().x_m(), in.goal().y_m()};
  status.panels.resize(static_cast<std::size_t>(in.panels_size()));
  for (int i = 0; i < in.panels_size(); ++i) {
    const std::string field = "cycle_status.panels[" + std::to_string(i) + "]";
    if (Check c = DecodePanel(field, in.panels(i), status.panels[static_cast<std::size_t>(i)])) {
      return c;
    }
  }
  out = std::move(status);
  return std::nullopt;
}

constexpr const char* kTruthField = "sim_truth_reply";

std::string ObstacleField(std::size_t i) {
  return std::string(kTruthField) + ".obstacles[" + std::to_string(i) + "]";
}

Check TruthTime(double time_s) {
  const std::string field = std::string(kTruthField) + ".time_s";
  if (Check c = Finite(field, time_s)) return c;
  if (time_s >= 0.0) return std::nullopt;
  return Fail(DecodeError::kBeyondLimits, field, Number(time_s) + " s, negative");
}

Check TruthObstacleCount(std::size_t count) {
  if (count <= static_cast<std::size_t>(kMaxTruthObstacles)) return std::nullopt;
  return Fail(
      DecodeError::kBeyondLimits, std::string(kTruthField) + ".obstacles",
      std::to_string(count) + " obstacles, more than " + std::to_string(kMaxTruthObstacles));
}

Check Decode(const std::string& field, const pb::RigidPose& in, Eigen::Isometry3d& out) {
  const double values[] = {in.x_m(), in.y_m(), in.z_m(), in.qw(), in.qx(), in.qy(), in.qz()};
  const char* names[] = {".x_m", ".y_m", ".z_m", ".qw", ".qx", ".qy", ".qz"};
  for (int i = 0; i < 7; ++i) {
    if (Check c = Finite(field + names[i], values[i])) return c;
  }
  const Eigen::Quaterniond q(in.qw(), in.qx(), in.qy(), in.qz());
  const double norm = q.norm();
  if (!(std::abs(norm - 1.0) <= kUnitRotationTolerance)) {
    return Fail(DecodeError::kBadValue, field + ".quaternion",
                "norm " + Number(norm) + ", not unit within " + Number(kUnitRotationTolerance));
  }
  out = Eigen::Isometry3d::Identity();
  out.linear() = q.normalized().toRotationMatrix();
  out.translation() = Eigen::Vector3d(in.x_m(), in.y_m(), in.z_m());
  return std::nullopt;
}

Check DecodeBody(const pb::SimTruthReply& in, LinkBody& out) {
  SimTruthReply reply;
  const std::string f = kTruthField;
  if (!in.has_pose()) return Fail(DecodeError::kMissingField, f + ".pose", "missing");
  if (Check c = Decode(f + ".pose", in.pose(), reply.truth.pose_W)) return c;
  if (!in.has_time_s()) return Fail(DecodeError::kMissingField, f + ".time_s", "missing");
  if (Check c = TruthTime(in.time_s())) return c;
  reply.truth.time_s = in.time_s();
  const auto count = static_cast<std::size_t>(in.obstacles_size());
  if (Check c = TruthObstacleCount(count)) return c;
  reply.truth.obstacles_W.resize(count);
  for (std::size_t i = 0; i < count; ++i) {
    if (Check c = Decode(ObstacleField(i), in.obstacles(static_cast<int>(i)),
                         reply.truth.obstacles_W[i])) {
      return c;
    }
  }
  out = std::move(reply);
  return std::nullopt;
}

/// A pose a server is about to send: finite, its rotation orthonormal and proper.
Check ServedRigidPose(const std::string& field, const Eigen::Isometry3d& X) {
  const Eigen::Vector3d t = X.translation();
  const char* axes[] = {".x_m", ".y_m", ".z_m"};
  for (int i = 0; i < 3; ++i) {
    if (Check c = Finite(field + axes[i], t[i])) return c;
  }
  const Eigen::Matrix3d R = X.linear();
  if (!R.allFinite()) {
    return Fail(DecodeError::kNotFinite, field + ".rotation", "not finite");
  }
  const double off = (R.transpose() * R - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (!(off <= kUnitRotationTolerance) || !(R.determinant() > 0.0)) {
    return Fail(
        DecodeError::kBadValue, field + ".rotation",
        "not a rotation (RᵀR − I up to " + Number(off) + ", det " + Number(R.determinant()) + ")");
  }
  return std::nullopt;
}

Check ServedTruth(const SimTruth& truth) {
  const std::string f = kTruthField;
  if (Check c = Finite(f + ".pose.x_m", truth.pose_W.x_m)) return c;
  if (Check c = Finite(f + ".pose.y_m", truth.pose_W.y_m)) return c;
  if (Check c = Finite(f + ".pose.yaw_rad", truth.pose_W.yaw_rad)) return c;
  if (Check c = TruthTime(truth.time_s)) return c;
  if (Check c = TruthObstacleCount(truth.obstacles_W.size())) return c;
  for (std::size_t i = 0; i < truth.obstacles_W.size(); ++i) {
    if (Check c = ServedRigidPose(ObstacleField(i), truth.obstacles_W[i])) return c;
  }
  return std::nullopt;
}

Check DecodeEnvelopeBody(const pb::Envelope& in, LinkBody& out) {
  switch (in.body_case()) {
    case pb::Envelope::kHello:
      return DecodeBody(in.hello(), out);
    case pb::Envelope::kHelloReply:
      return DecodeBody(in.hello_reply(), out);
    case pb::Envelope::kGrabRequest:
      out = GrabRequest{};
      return std::nullopt;
    case pb::Envelope::kFrame:
      return DecodeBody(in.frame(), out);
    case pb::Envelope::kRobotCommand:
      return DecodeBody(in.robot_command(), out);
    case pb::Envelope::kRobotReply:
      return DecodeBody(in.robot_reply(), out);
    case pb::Envelope::kHeartbeat:
      out = Heartbeat{};
      return std::nullopt;
    case pb::Envelope::kBye:
      out = Bye{};
      return std::nullopt;
    case pb::Envelope::kErrorReply:
      return DecodeBody(in.error_reply(), out);
    case pb::Envelope::kCycleStatus:
      return DecodeBody(in.cycle_status(), out);
    case pb::Envelope::kSimTruthQuery:
      out = SimTruthQuery{};
      return std::nullopt;
    case pb::Envelope::kSimTruthReply:
      return DecodeBody(in.sim_truth_reply(), out);
    case pb::Envelope::BODY_NOT_SET:
      break;
  }
  return Fail(DecodeError::kMissingField, "envelope.body", "missing (or of a kind unknown here)");
}

}  // namespace

const char* ToString(Role role) { return role == Role::kCamera ? "camera" : "robot"; }

const char* ToString(DecodeError error) {
  switch (error) {
    case DecodeError::kNone:
      return "ok";
    case DecodeError::kUnparsable:
      return "unparsable";
    case DecodeError::kWrongVersion:
      return "wrong protocol version";
    case DecodeError::kMissingField:
      return "missing field";
    case DecodeError::kBadSize:
      return "bad size";
    case DecodeError::kBeyondLimits:
      return "beyond limits";
    case DecodeError::kNotFinite:
      return "not finite";
    case DecodeError::kUnknownEnum:
      return "unknown enum value";
    case DecodeError::kBadValue:
      return "bad value";
  }
  return "?";
}

std::optional<std::string> SimTruthProblem(const SimTruth& truth) {
  if (const Check c = ServedTruth(truth)) return c->text;
  return std::nullopt;
}

std::string EncodeMessage(const LinkMessage& message) {
  pb::Envelope envelope;
  envelope.set_protocol_version(kProtocolVersion);
  envelope.set_request_id(message.request_id);
  envelope.set_session_id(message.session_id);
  std::visit(BodyFiller{envelope}, message.body);
  return envelope.SerializeAsString();
}

DecodeResult DecodeMessage(std::string_view bytes) {
  DecodeResult result;
  if (bytes.size() > kMaxMessageBytes) {
    result.error = DecodeError::kUnparsable;
    result.problem = "message: " + std::to_string(bytes.size()) + " bytes, more than " +
                     std::to_string(kMaxMessageBytes);
    return result;
  }
  pb::Envelope envelope;
  if (!envelope.ParseFromArray(bytes.data(), static_cast<int>(bytes.size()))) {
    result.error = DecodeError::kUnparsable;
    result.problem =
        "message: " + std::to_string(bytes.size()) + " bytes that are not an FBN link envelope";
    return result;
  }
  result.peer_version = envelope.protocol_version();
  result.message.request_id = envelope.request_id();
  result.message.session_id = envelope.session_id();
  if (envelope.protocol_version() == 0) {
    result.error = DecodeError::kMissingField;
    result.problem = "envelope.protocol_version: missing";
    return result;
  }
  if (envelope.protocol_version() != kProtocolVersion) {
    result.error = DecodeError::kWrongVersion;
    result.problem = "peer speaks protocol version " + std::to_string(envelope.protocol_version()) +
                     ", this build speaks " + std::to_string(kProtocolVersion);
    return result;
  }
  if (const Check c = DecodeEnvelopeBody(envelope, result.message.body)) {
    result.error = c->error;
    result.problem = c->text;
  }
  return result;
}

}  // namespace fbn::robot::remote
