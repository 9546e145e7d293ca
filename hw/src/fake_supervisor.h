// FakeSupervisor: the firmware's supervisor for the emulator, on top of FakeFlight: arming (a
// brushed Crazyflie 2.x arms itself at boot; a disarm request cuts the motors and refuses flight
// until it is armed again), the emergency stop and its 1 s keep-alive watchdog, crash recovery,
// and the state bitfield that port 9 and the log variable supervisor.info report. Not
// thread-safe.
#pragma once

#include <cstdint>
#include <vector>

#include "fake_flight.h"
#include "hw/crtp.h"
#include "hw/crtp_supervisor.h"

namespace hw {

class FakeSupervisor {
 public:
  FakeSupervisor(FakeFlight* flight, bool auto_arm) : flight_(flight), auto_arm_(auto_arm) {
    armed_ = auto_arm;
  }

  // A supervisor request from any of its homes; the port-9 ones are answered into *out.
  void Handle(const SupervisorRequest& req, double now_s, std::vector<CrtpPacket>* out);
  // The e-stop watchdog: once started, a missing keep-alive for 1 s stops the motors.
  void Step(double now_s);

  bool can_fly() const;  // armed, not locked, not crashed
  uint16_t Bits(double now_s) const;

 private:
  FakeFlight* flight_;
  const bool auto_arm_;
  bool armed_ = false;
  double estop_deadline_s_ = -1.0;  // < 0: watchdog not started
};

}  // namespace hw
