#include "fake_supervisor.h"

namespace hw {
namespace {

constexpr double kEmergencyStopWatchdogS = 1.0;  // the firmware's e-stop watchdog timeout

}  // namespace

bool FakeSupervisor::can_fly() const {
  const FakeFlightMode m = flight_->mode();
  return armed_ && m != FakeFlightMode::kLocked && m != FakeFlightMode::kCrashed;
}

uint16_t FakeSupervisor::Bits(double now_s) const {
  const FakeFlightMode m = flight_->mode();
  const bool locked = m == FakeFlightMode::kLocked;
  const bool crashed = m == FakeFlightMode::kCrashed;
  uint16_t bits = 0;
  auto set = [&bits](SupervisorBit b, bool on) {
    if (on) bits |= SupervisorMask(b);
  };
  set(SupervisorBit::kCanBeArmed, !armed_ && !locked && !crashed);
  set(SupervisorBit::kIsArmed, armed_);
  set(SupervisorBit::kAutoArm, auto_arm_);
  set(SupervisorBit::kCanFly, can_fly());
  set(SupervisorBit::kIsFlying, flight_->flying());
  set(SupervisorBit::kIsLocked, locked);
  set(SupervisorBit::kIsCrashed, crashed);
  set(SupervisorBit::kHlControlActive, m == FakeFlightMode::kHighLevel);
  set(SupervisorBit::kHlTrajectoryFinished, flight_->plan_finished(now_s));
  set(SupervisorBit::kHlControlDisabled, flight_->low_level_priority());
  return bits;
}

void FakeSupervisor::Handle(const SupervisorRequest& req, double now_s,
                            std::vector<CrtpPacket>* out) {
  if (req.query) {
    const auto cmd = static_cast<uint8_t>(req.command);
    if (req.command == SupervisorCommand::kGetStateBitfield) {
      out->push_back(EncodeSupervisorBitfieldReply(Bits(now_s)));
    } else {  // one bit of the bitfield (bit = command - 1) as one byte
      out->push_back(EncodeSupervisorBitReply(cmd, (Bits(now_s) >> (cmd - 1)) & 1));
    }
    return;
  }
  const bool reply = !req.legacy;
  switch (req.command) {
    case SupervisorCommand::kArm:
      armed_ = req.arg;
      if (!armed_) flight_->CutMotors();
      if (reply) out->push_back(EncodeArmReply(true, armed_));
      return;
    case SupervisorCommand::kRecover: {
      const bool recovered = flight_->RecoverFromCrash();
      if (reply) out->push_back(EncodeRecoverReply(true, recovered));
      return;
    }
    case SupervisorCommand::kEmergencyStop:
      flight_->EmergencyStop();
      return;
    case SupervisorCommand::kEmergencyStopWatchdog:
      estop_deadline_s_ = now_s + kEmergencyStopWatchdogS;
      return;
    default:
      return;
  }
}

void FakeSupervisor::Step(double now_s) {
  if (estop_deadline_s_ >= 0.0 && now_s > estop_deadline_s_) {
    flight_->EmergencyStop();
    estop_deadline_s_ = -1.0;
  }
}

}  // namespace hw
