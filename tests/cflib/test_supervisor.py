"""The supervisor through cflib (port 9, protocol 12): the state bitfield, arming (a disarmed
drone refuses to fly), the emergency stop (motors off, locked: nothing flies it again), its
watchdog, the stabilizer.stop param, and recovery after a crash into a wall."""
import time

import pytest

from support import Ground, LogRecorder, wait_until

STATE = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "supervisor.info"]


def bits_now(sup):
    time.sleep(0.12)  # cflib caches the bitfield for 0.1 s
    return sup.read_bitfield()


def hovers(g, rec, z, seconds=1.0):
    t_end = time.monotonic() + seconds
    while time.monotonic() < t_end:
        g.cf.commander.send_hover_setpoint(0, 0, 0, z)
        time.sleep(0.05)
    return rec.latest()["stateEstimate.z"]


def test_bitfield_on_the_ground_and_in_the_air(emulator):
    with Ground(emulator.uri) as g:
        assert g.cf.platform.get_protocol_version() >= 12  # port 9, not the legacy fallbacks
        sup = g.cf.supervisor
        time.sleep(0.12)
        assert sup.is_armed and sup.is_auto_armed and sup.can_fly
        assert not sup.is_flying and not sup.is_locked and not sup.is_crashed
        assert not sup.can_be_armed  # already armed
        rec = LogRecorder(g.cf, STATE, 20)
        g.cf.high_level_commander.takeoff(0.4, 1.0)
        time.sleep(1.2)
        states = sup.decode_bitfield(bits_now(sup))
        assert "Is flying" in states and "HL control is active" in states
        # The log variable carries the same bits.
        assert rec.latest()["supervisor.info"] == pytest.approx(bits_now(sup), abs=1 << 9)


def test_disarmed_refuses_to_fly_until_armed(emulator):
    with Ground(emulator.uri) as g:
        sup = g.cf.supervisor
        rec = LogRecorder(g.cf, STATE, 20)
        sup.send_arming_request(False)
        assert wait_until(lambda: not sup.is_armed, 1.0) is not None
        assert not sup.can_fly and sup.can_be_armed
        g.cf.high_level_commander.takeoff(0.4, 0.5)
        time.sleep(0.8)
        assert rec.latest()["stateEstimate.z"] == 0.0
        assert hovers(g, rec, 0.4, 0.6) == 0.0
        g.cf.commander.send_notify_setpoint_stop()
        sup.send_arming_request(True)
        assert wait_until(lambda: sup.can_fly, 1.0) is not None
        g.cf.high_level_commander.takeoff(0.4, 0.8)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] > 0.37, 1.5) is not None


def test_emergency_stop_leaves_the_motors_off_and_locked(emulator):
    with Ground(emulator.uri) as g:
        sup = g.cf.supervisor
        rec = LogRecorder(g.cf, STATE, 20)
        assert hovers(g, rec, 0.5, 1.2) > 0.45
        sup.send_emergency_stop()
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None
        states = sup.decode_bitfield(bits_now(sup))
        assert "Is locked" in states and "Is flying" not in states and "Can fly" not in states
        # Locked until reboot: setpoints and the high-level commander move nothing.
        assert hovers(g, rec, 0.5, 0.6) == 0.0
        g.cf.commander.send_notify_setpoint_stop()
        g.cf.high_level_commander.takeoff(0.5, 0.5)
        time.sleep(0.7)
        assert rec.latest()["stateEstimate.z"] == 0.0
        assert sup.is_locked


def test_emergency_stop_watchdog_fires_after_a_second_without_keep_alive(emulator):
    with Ground(emulator.uri) as g:
        sup = g.cf.supervisor
        rec = LogRecorder(g.cf, STATE, 20)
        g.cf.high_level_commander.takeoff(0.4, 0.6)
        for _ in range(10):  # 1.5 s of keep-alives at 150 ms: still flying
            sup.send_emergency_stop_watchdog()
            time.sleep(0.15)
        assert rec.latest()["stateEstimate.z"] > 0.35 and not sup.is_locked
        t_last = time.monotonic()
        assert wait_until(lambda: sup.is_locked, 2.0) is not None
        assert time.monotonic() - t_last == pytest.approx(1.0, abs=0.3)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None


def test_stabilizer_stop_param_stops_the_motors(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, STATE, 20)
        assert hovers(g, rec, 0.4, 1.0) > 0.35
        g.write_param("stabilizer.stop", 1)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None
        assert g.cf.supervisor.is_locked


def test_crash_into_a_wall_then_recover(emulator):
    with Ground(emulator.uri) as g:
        sup = g.cf.supervisor
        rec = LogRecorder(g.cf, STATE, 20)
        hlc = g.cf.high_level_commander
        hlc.takeoff(0.4, 0.8)
        time.sleep(1.0)
        hlc.go_to(0.0, -1.5, 0.4, 0.0, 1.5)  # the wall is 1 m to the right (-y)
        assert wait_until(lambda: sup.is_crashed, 2.5) is not None
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None
        assert rec.latest()["stateEstimate.y"] == pytest.approx(-0.95, abs=0.05)  # at the wall
        assert not sup.can_fly
        sup.send_crash_recovery_request()
        assert wait_until(lambda: not sup.is_crashed and sup.can_fly, 1.0) is not None
        hlc.takeoff(0.3, 0.6)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] > 0.27, 1.5) is not None
