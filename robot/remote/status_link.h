#pragma once
/// @file
/// The navigator's status stream (PUB/SUB): one CycleStatus per cycle, with optional PNG panels,
/// for the user interface of issue 12 and for tests (docs/remote.md, "Status stream").
///
/// Publishing never blocks and never waits for subscribers: a status no subscriber is connected
/// for is lost, and a subscriber that falls behind loses statuses rather than queueing them
/// (ZeroMQ drops at its high-water mark; the subscriber keeps only the newest, ZMQ_CONFLATE).

#include <memory>
#include <optional>

#include "robot/hal/hal.h"
#include "robot/remote/endpoint.h"
#include "robot/remote/link_codec.h"

namespace fbn::robot::remote {

class StatusPublisher {
 public:
  /// Binds a PUB socket at once (port 0: any free port). Throws std::runtime_error naming the
  /// endpoint when it cannot bind.
  explicit StatusPublisher(const Endpoint& bind);
  ~StatusPublisher();
  StatusPublisher(const StatusPublisher&) = delete;
  StatusPublisher& operator=(const StatusPublisher&) = delete;

  /// Sends `status` to every subscriber connected now; returns at once.
  void Publish(const CycleStatus& status);
  const Endpoint& endpoint() const;
  int published() const;  ///< statuses handed to ZeroMQ

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

/// One status received, or why none was.
struct StatusReceipt {
  HalStatus status;  ///< kTimeout when none came in time, kProtocol when one did not decode
  std::optional<CycleStatus> cycle;  ///< set iff status is ok
};

class StatusSubscriber {
 public:
  /// Connects in the background (nothing waits or fails here). A subscription takes a moment to
  /// reach the publisher: statuses published before that are not seen.
  explicit StatusSubscriber(const Endpoint& publisher);
  ~StatusSubscriber();
  StatusSubscriber(const StatusSubscriber&) = delete;
  StatusSubscriber& operator=(const StatusSubscriber&) = delete;

  /// The newest status that has arrived, waiting up to timeout_s for one.
  StatusReceipt Receive(double timeout_s);
  const Endpoint& endpoint() const;

 private:
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace fbn::robot::remote
