"""The generic commander through cflib: hover setpoints (height held, body-frame velocity) and
world-frame velocity setpoints move the drone by what was commanded; stop and notify-stop hand
it back; the legacy RPYT packet that close_link() sends stops the motors."""
import time

import pytest

from support import Ground, LogRecorder, wait_until

STATE = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.vx",
         "stateEstimate.vy", "supervisor.info"]


def stream(send, seconds, rate_hz=20):
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        send()
        time.sleep(1.0 / rate_hz)


def test_hover_then_velocity_setpoints(emulator):
    with Ground(emulator.uri) as g:
        cmd = g.cf.commander
        rec = LogRecorder(g.cf, STATE, 20)
        rec.wait_first()
        stream(lambda: cmd.send_hover_setpoint(0.0, 0.0, 0.0, 0.4), 1.5)
        v = rec.latest()
        assert v["stateEstimate.z"] == pytest.approx(0.4, abs=0.03)
        assert abs(v["stateEstimate.x"]) < 0.02 and abs(v["stateEstimate.y"]) < 0.02
        # Hover with vx = 0.3 m/s for 1 s: 0.3 m forward (less the first-order lag).
        x0 = v["stateEstimate.x"]
        stream(lambda: cmd.send_hover_setpoint(0.3, 0.0, 0.0, 0.4), 1.0)
        stream(lambda: cmd.send_hover_setpoint(0.0, 0.0, 0.0, 0.4), 0.5)
        v = rec.latest()
        assert v["stateEstimate.x"] - x0 == pytest.approx(0.3, abs=0.05)
        assert v["stateEstimate.z"] == pytest.approx(0.4, abs=0.03)
        # World-frame velocity: +y at 0.25 m/s, reported velocity matches while it flies.
        y0 = v["stateEstimate.y"]
        stream(lambda: cmd.send_velocity_world_setpoint(0.0, 0.25, 0.0, 0.0), 1.0)
        assert rec.latest()["stateEstimate.vy"] == pytest.approx(0.25, abs=0.03)
        stream(lambda: cmd.send_velocity_world_setpoint(0.0, 0.0, 0.0, 0.0), 0.5)
        v = rec.latest()
        assert v["stateEstimate.y"] - y0 == pytest.approx(0.25, abs=0.05)
        # Stop: motors off, it drops; notify-stop hands priority back to the high-level commander.
        cmd.send_stop_setpoint()
        cmd.send_notify_setpoint_stop()
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] < 0.01, 1.5) is not None
        assert rec.latest()["supervisor.info"] & (1 << 4) == 0
        g.cf.high_level_commander.takeoff(0.3, 1.0)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] > 0.27, 2.0) is not None


def test_close_link_sends_thrust_zero_which_stops_the_motors(emulator):
    g = Ground(emulator.uri).open()
    rec = LogRecorder(g.cf, STATE, 20)
    stream(lambda: g.cf.commander.send_hover_setpoint(0.0, 0.0, 0.0, 0.4), 1.2)
    assert rec.latest()["stateEstimate.z"] > 0.35
    g.close()  # cflib sends RPYT (0, 0, 0, 0) on its way out
    with Ground(emulator.uri) as again:
        rec = LogRecorder(again.cf, STATE, 20)
        # Motors off: it falls (0.3 s from 0.4 m) and stays down, nothing holds it up.
        assert rec.latest()["supervisor.info"] & (1 << 4) == 0 or \
            rec.latest()["stateEstimate.z"] < 0.39
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None
        assert rec.latest()["supervisor.info"] & (1 << 4) == 0
