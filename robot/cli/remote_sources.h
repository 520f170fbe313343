#pragma once
/// @file
/// remote: sources: a camera or robot behind fbn camera-server / robot-server (robot/remote/).

#include <memory>
#include <string>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"

namespace fbn::robot::remote {

/// Why "tcp://HOST:PORT" is not a usable endpoint ("" when it is).
std::string EndpointProblem(const std::string& endpoint);

/// The endpoint to bind given to `option` (ParseBindEndpoint: HOST may be "*", PORT 0); throws
/// InputError naming the option and the text otherwise.
Endpoint BindOption(const std::string& text, const std::string& option);

struct RemoteCameraSource {
  HalStatus status;  ///< ok once connected and the protocol versions agree
  std::unique_ptr<Camera> camera;
};
struct RemoteRobotSource {
  HalStatus status;
  std::unique_ptr<Robot> robot;
};

/// Connects to a camera (robot) server at `endpoint`; never throws for a server that does not
/// answer or speaks another protocol version: status says so, naming the endpoint.
RemoteCameraSource ConnectCamera(const std::string& endpoint);
RemoteRobotSource ConnectRobot(const std::string& endpoint);

}  // namespace fbn::robot::remote
