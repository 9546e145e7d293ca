"""The high-level commander through cflib (take-off, go-to, land, as the reference code's flight
script flies): the drone is where it was sent, within a tolerance, and the supervisor's bits
say what it does."""
import math
import time

import pytest

from support import Ground, LogRecorder, wait_until

POSITION = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.yaw",
            "supervisor.info"]
TOL_M = 0.05
HL_ACTIVE, IS_FLYING, TRAJ_FINISHED = 1 << 8, 1 << 4, 1 << 9


def at(rec, x, y, z, tol=TOL_M):
    v = rec.latest()
    return (abs(v["stateEstimate.x"] - x) < tol and abs(v["stateEstimate.y"] - y) < tol
            and abs(v["stateEstimate.z"] - z) < tol)


def test_take_off_go_to_and_land(emulator):
    with Ground(emulator.uri) as g:
        hlc = g.cf.high_level_commander
        rec = LogRecorder(g.cf, POSITION, 20)
        rec.wait_first()
        hlc.takeoff(0.5, 1.5)
        time.sleep(1.7)
        assert at(rec, 0.0, 0.0, 0.5), rec.latest()
        bits = rec.latest()["supervisor.info"]
        assert bits & HL_ACTIVE and bits & IS_FLYING and bits & TRAJ_FINISHED
        # Absolute go-to in the estimator's frame (it starts at (0, 0) where the drone stands).
        hlc.go_to(0.6, 0.4, 0.7, 0.0, 2.0)
        time.sleep(1.0)
        assert not at(rec, 0.6, 0.4, 0.7)  # on its way, not teleported
        assert rec.latest()["supervisor.info"] & TRAJ_FINISHED == 0
        time.sleep(1.3)
        assert at(rec, 0.6, 0.4, 0.7), rec.latest()
        # Relative go-to, with a turn (yaw in radians; the log's yaw is in degrees).
        hlc.go_to(-0.3, 0.2, -0.2, math.pi / 2, 1.5, relative=True)
        time.sleep(1.8)
        assert at(rec, 0.3, 0.6, 0.5), rec.latest()
        assert rec.latest()["stateEstimate.yaw"] == pytest.approx(90.0, abs=2.0)
        hlc.land(0.0, 1.5)
        assert wait_until(lambda: rec.latest()["supervisor.info"] & IS_FLYING == 0, 3.0) is not None
        v = rec.latest()
        assert v["stateEstimate.z"] < 0.03
        assert abs(v["stateEstimate.x"] - 0.3) < TOL_M and abs(v["stateEstimate.y"] - 0.6) < TOL_M
        hlc.stop()


def test_linear_go_to_moves_at_constant_speed(emulator):
    with Ground(emulator.uri) as g:
        hlc = g.cf.high_level_commander
        rec = LogRecorder(g.cf, POSITION, 10)
        hlc.takeoff(0.4, 1.0)
        time.sleep(1.3)
        t0 = time.monotonic()
        hlc.go_to(1.0, 0.0, 0.4, 0.0, 2.0, linear=True)
        time.sleep(1.0)
        # A quarter of the time in: the line's setpoint is at 0.25 m (the drone trails it by its
        # 0.5 m/s x 0.15 s tracking lag), a smooth curve's would be at 0.10 m.
        quarter = [s for s in rec.since(t0 + 0.5) if s[0] < t0 + 0.53]
        assert quarter, "no sample near the quarter time"
        assert 0.14 < quarter[0][2]["stateEstimate.x"] < 0.27, quarter[0][2]
        time.sleep(1.3)
        assert at(rec, 1.0, 0.0, 0.4)
        hlc.land(0.0, 1.0)
        time.sleep(1.3)
        hlc.stop()
