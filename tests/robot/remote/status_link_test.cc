// The navigator's status stream: a CycleStatus with a PNG panel arrives whole at a subscriber;
// a subscriber that falls behind gets the newest status, not a queue; nothing published is a
// timeout, not a hang.
#include "robot/remote/status_link.h"

#include <chrono>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <opencv2/imgcodecs.hpp>

#include "tests/robot/remote/link_test_support.h"

namespace fbn::robot::remote {
namespace {

/// How long a subscription may take to reach the publisher on loopback.
constexpr double kSubscriptionSettle_s = 2.0;

CycleStatus Status(int index) {
  CycleStatus status;
  status.cycle_index = index;
  status.kind = "planned";
  status.outcome = "running";
  status.odometry_W = {0.1 * index, -0.2, 0.3};
  status.goal_W = {2.5, 0.0};
  return status;
}

/// Publishes status 0 until the subscriber sees one: the subscription has arrived.
void Settle(StatusPublisher& publisher, StatusSubscriber& subscriber) {
  const auto start = std::chrono::steady_clock::now();
  while (SecondsSince(start) < kSubscriptionSettle_s) {
    publisher.Publish(Status(0));
    if (subscriber.Receive(0.05).status.ok()) return;
  }
  FAIL() << "the subscription never reached the publisher";
}

TEST(StatusLink, ACycleStatusWithAPngPanelArrivesWhole) {
  StatusPublisher publisher(LoopbackAnyPort());
  StatusSubscriber subscriber(publisher.endpoint());
  Settle(publisher, subscriber);

  CycleStatus status = Status(4);
  std::vector<unsigned char> png;
  ASSERT_TRUE(cv::imencode(".png", cv::Mat(24, 32, CV_8UC1, cv::Scalar(128)), png));
  status.panels.push_back({"obstacles", std::string(png.begin(), png.end())});
  publisher.Publish(status);
  const StatusReceipt receipt = subscriber.Receive(1.0);
  ASSERT_TRUE(receipt.status.ok()) << receipt.status.message;
  EXPECT_EQ(receipt.cycle->cycle_index, 4);
  EXPECT_EQ(receipt.cycle->kind, "planned");
  EXPECT_EQ(receipt.cycle->odometry_W.x_m, status.odometry_W.x_m);
  ASSERT_EQ(receipt.cycle->panels.size(), 1u);
  EXPECT_EQ(receipt.cycle->panels[0].name, "obstacles");
  const cv::Mat decoded =
      cv::imdecode(std::vector<unsigned char>(receipt.cycle->panels[0].png.begin(),
                                              receipt.cycle->panels[0].png.end()),
                   cv::IMREAD_UNCHANGED);
  EXPECT_EQ(decoded.size(), cv::Size(32, 24));
}

TEST(StatusLink, ASubscriberThatFallsBehindGetsTheNewestStatus) {
  constexpr int kPublished = 20;
  StatusPublisher publisher(LoopbackAnyPort());
  StatusSubscriber subscriber(publisher.endpoint());
  Settle(publisher, subscriber);
  for (int i = 1; i <= kPublished; ++i) publisher.Publish(Status(i));
  std::this_thread::sleep_for(std::chrono::milliseconds(200));  // the subscriber was busy
  const StatusReceipt receipt = subscriber.Receive(1.0);
  ASSERT_TRUE(receipt.status.ok()) << receipt.status.message;
  EXPECT_EQ(receipt.cycle->cycle_index, kPublished);
  EXPECT_EQ(subscriber.Receive(0.1).status.error, HalError::kTimeout) << "no queue behind it";
}

TEST(StatusLink, NothingPublishedIsATimeoutNamingTheEndpoint) {
  StatusPublisher publisher(LoopbackAnyPort());
  StatusSubscriber subscriber(publisher.endpoint());
  const StatusReceipt receipt = subscriber.Receive(0.2);
  EXPECT_EQ(receipt.status.error, HalError::kTimeout);
  EXPECT_EQ(receipt.status.message,
            publisher.endpoint().ToString() + ": no cycle status within 0.2 s");
}

}  // namespace
}  // namespace fbn::robot::remote
