#include "robot/eval/artifacts.h"

#include <stdexcept>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>

#include "robot/eval/pictures.h"
#include "sim/ground_truth.h"

namespace fbn::robot {

void WriteFrame(const OutputDir& out, const std::filesystem::path& folder,
                const sim::RenderedFrame& frame, const nav::PinholeCamera& camera,
                const FrameInfo& info) {
  WriteImage(out, folder / "image.png", frame.image);
  WriteImage(out, folder / "depth_mm.png", sim::DepthToMillimetres(frame.depth_m));
  WriteImage(out, folder / "depth_m.tiff", frame.depth_m);
  WriteImage(out, folder / "labels.png", frame.labels);
  WriteImage(out, folder / "labels_color.png", ColourLabels(frame.labels));
  WriteJson(out, folder / "pose.json",
            {{"camera", CameraJson(camera)},
             {"X_WC", PoseJson(frame.X_WC)},
             {"X_WB", PoseJson(info.X_WB)},
             {"robot_ground_truth_W", Pose2Json(info.ground_truth_W)},
             {"robot_odometry_W", Pose2Json(info.odometry_W)},
             {"time_s", info.time_s},
             {"noise_seed", info.noise_seed},
             {"labels",
              {{"none", sim::kLabelNone},
               {"floor", sim::kLabelFloor},
               {"wall", sim::kLabelWall},
               {"obstacle_id_1", sim::kLabelObstacle0}}},
             {"depth",
              "depth_mm.png: uint16 millimetres, depth_m.tiff: float32 metres; Z along "
              "the optical axis; 0 = no return"}});
}

}  // namespace fbn::robot
