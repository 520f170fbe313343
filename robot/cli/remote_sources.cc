#include "robot/cli/remote_sources.h"

#include <stdexcept>
#include <utility>

#include "robot/common/input_error.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/remote_camera.h"
#include "robot/remote/remote_robot.h"

namespace fbn::robot::remote {
namespace {

Endpoint Parsed(const std::string& endpoint) {
  const EndpointParse parse = ParseEndpoint(endpoint);
  if (!parse.endpoint) throw std::logic_error("endpoint not checked: " + parse.problem);
  return *parse.endpoint;
}

}  // namespace

std::string EndpointProblem(const std::string& endpoint) { return ParseEndpoint(endpoint).problem; }

Endpoint BindOption(const std::string& text, const std::string& option) {
  const EndpointParse parse = ParseBindEndpoint(text);
  if (!parse.endpoint) throw InputError(option + " " + parse.problem);
  return *parse.endpoint;
}

RemoteCameraSource ConnectCamera(const std::string& endpoint) {
  auto camera = std::make_unique<RemoteCamera>(Parsed(endpoint));
  HalStatus status = camera->status();
  return {std::move(status), std::move(camera)};
}

RemoteRobotSource ConnectRobot(const std::string& endpoint) {
  auto robot = std::make_unique<RemoteRobot>(Parsed(endpoint));
  HalStatus status = robot->status();
  return {std::move(status), std::move(robot)};
}

}  // namespace fbn::robot::remote
