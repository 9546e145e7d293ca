// Localization codec (port 6): external position (6:0, x y z f32) and external pose (6:1 type 8,
// position + quaternion x y z w) for motion capture, fed to the Kalman estimator with the std
// devs of locSrv.extPosStdDev / extQuatStdDev. Thread-safe: pure functions.
#pragma once

#include "hw/crtp.h"

namespace hw {

struct ExternalPosition {
  float x_m = 0.0f, y_m = 0.0f, z_m = 0.0f;
};

struct ExternalPose {
  float x_m = 0.0f, y_m = 0.0f, z_m = 0.0f;
  float qx = 0.0f, qy = 0.0f, qz = 0.0f, qw = 1.0f;
};

CrtpPacket EncodeExternalPosition(const ExternalPosition& position);  // 12 data bytes
CrtpPacket EncodeExternalPose(const ExternalPose& pose);              // 29 data bytes
StatusOr<ExternalPosition> DecodeExternalPosition(const CrtpPacket& packet);
StatusOr<ExternalPose> DecodeExternalPose(const CrtpPacket& packet);

}  // namespace hw
