// libFuzzer target: the link message decoder (robot/remote/link_codec.h) fed arbitrary bytes, as
// a server or client receives them from the wire. Checks its invariants, not only for crashes:
// decoding returns (never throws, never aborts); a refusal names its problem; a message it
// accepts holds what the contract promises (a frame's image is CV_8UC1 of its model's size) and
// encodes to bytes that decode to the same message (encoding is a fixpoint after one round; a
// ground truth's rotations, which pass through a rotation matrix, to rounding).
// Run: scripts/fuzz.sh (docs/remote.md, "Fuzzing").
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "robot/remote/link_codec.h"

namespace {

using namespace fbn::robot::remote;

void Check(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "invariant broken: %s\n", what);
    std::abort();
  }
}

void CheckAccepted(const LinkMessage& message) {
  if (const auto* frame = std::get_if<Frame>(&message.body)) {
    if (frame->status.ok()) {
      Check(frame->model.has_value(), "an ok frame without its model");
      const cv::Mat& image = frame->frame.image;
      Check(image.type() == CV_8UC1, "a frame that is not 8-bit grey");
      Check(image.cols == frame->model->width_px() && image.rows == frame->model->height_px(),
            "a frame not of its model's size");
      Check(image.cols <= kMaxImageSide_px && image.rows <= kMaxImageSide_px, "a frame too big");
    } else {
      Check(frame->frame.image.empty(), "a failed grab with an image");
    }
  }
  if (const auto* error = std::get_if<ErrorReply>(&message.body)) {
    Check(!error->status.ok(), "an error reply without an error");
  }
  if (const auto* reply = std::get_if<SimTruthReply>(&message.body)) {
    const SimTruth& truth = reply->truth;
    Check(std::isfinite(truth.time_s) && truth.time_s >= 0.0, "a truth of a bad time");
    Check(truth.obstacles_W.size() <= static_cast<std::size_t>(kMaxTruthObstacles),
          "a truth of too many obstacles");
    Check(!SimTruthProblem(truth).has_value(), "an accepted truth a server could not send");
  }
}

/// A rotation matrix → quaternion → rotation matrix trip, Eigen's conversions: a few ulps.
constexpr double kRotationRoundTrip = 1e-14;

/// Two decodings of the same ground truth: equal, rotations to rounding.
bool SameTruth(const SimTruth& a, const SimTruth& b) {
  if (a.pose_W.x_m != b.pose_W.x_m || a.pose_W.y_m != b.pose_W.y_m ||
      a.pose_W.yaw_rad != b.pose_W.yaw_rad || a.time_s != b.time_s ||
      a.obstacles_W.size() != b.obstacles_W.size()) {
    return false;
  }
  for (std::size_t i = 0; i < a.obstacles_W.size(); ++i) {
    if (a.obstacles_W[i].translation() != b.obstacles_W[i].translation()) return false;
    const double off =
        (a.obstacles_W[i].linear() - b.obstacles_W[i].linear()).cwiseAbs().maxCoeff();
    if (!(off <= kRotationRoundTrip)) return false;
  }
  return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view bytes(reinterpret_cast<const char*>(data), size);
  const DecodeResult decoded = DecodeMessage(bytes);
  if (!decoded.ok()) {
    Check(!decoded.problem.empty(), "a refusal without a problem");
    Check(decoded.error != DecodeError::kWrongVersion ||
              (decoded.peer_version != 0 && decoded.peer_version != kProtocolVersion),
          "a wrong version that is no other version");
    return 0;
  }
  Check(decoded.peer_version == kProtocolVersion, "accepted at another version");
  CheckAccepted(decoded.message);
  const std::string once = EncodeMessage(decoded.message);
  const DecodeResult again = DecodeMessage(once);
  Check(again.ok(), "an accepted message re-encodes to bytes that do not decode");
  Check(again.message.body.index() == decoded.message.body.index(), "the kind changed");
  if (const auto* reply = std::get_if<SimTruthReply>(&decoded.message.body)) {
    Check(SameTruth(std::get<SimTruthReply>(again.message.body).truth, reply->truth),
          "a round trip changed the ground truth");
    return 0;
  }
  Check(EncodeMessage(again.message) == once, "a round trip changed the message");
  return 0;
}
