"""A link loss mid-flight, as the firmware's watchdog handles it, seen by cflib on reconnect:
flying forward on low-level setpoints when the radio goes (a relay drops everything both ways),
the drone levels out after 0.5 s (stops, height kept) and stops its motors after 2 s (down,
locked); the firmware deleted the log blocks; a new cflib connection works (TOCs from the cache)
and sees all of that. A high-level plan, by contrast, flies on without the link."""
import threading
import time

import pytest

from support import Ground, LogRecorder, UdpRelay, wait_until

STATE = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.vx",
         "supervisor.info"]
IS_FLYING, IS_LOCKED = 1 << 4, 1 << 6


def test_watchdog_levels_out_then_stops_and_reconnect_sees_it(emulator, toc_cache_dir):
    relay = UdpRelay(emulator.port)
    try:
        g = Ground(relay.uri, cache_dir=toc_cache_dir).open()
        rec = LogRecorder(g.cf, STATE, 20)
        t_end = time.monotonic() + 2.0
        while time.monotonic() < t_end:  # up to 0.4 m, then forward at 0.3 m/s
            vx = 0.3 if time.monotonic() > t_end - 0.8 else 0.0
            g.cf.commander.send_hover_setpoint(vx, 0.0, 0.0, 0.4)
            time.sleep(0.05)
        before = rec.latest()
        assert before["stateEstimate.vx"] == pytest.approx(0.3, abs=0.05)
        relay.cut()  # for good: the old connection never reaches the drone again
        t_cut = time.monotonic()
        # Its goodbye (thrust 0) is lost with the link; closing takes cflib up to 2 s.
        closing = threading.Thread(target=g.close, daemon=True)
        closing.start()
        time.sleep(0.7)

        # Reconnect (a new link) between the watchdog's 0.5 s and 2 s: levelled out, in the air.
        again = Ground(emulator.uri, cache_dir=toc_cache_dir).open()
        assert [d for p, c, d in again.sent if (p, c) in ((5, 0), (2, 0)) and d[:1] == b"\x02"] \
            == [], "TOCs were downloaded again despite the cache"
        rec = LogRecorder(again.cf, STATE, 20)
        v = rec.latest()
        assert time.monotonic() - t_cut < 1.5, "reconnect too slow to see the level-out"
        assert v["stateEstimate.z"] == pytest.approx(0.4, abs=0.03)  # height kept
        assert abs(v["stateEstimate.vx"]) < 0.2                      # slowing down
        assert v["supervisor.info"] & IS_FLYING
        # Levelled out, no x/y control: drag stops it, still before the 2 s cut.
        assert wait_until(lambda: abs(rec.latest()["stateEstimate.vx"]) < 0.03,
                          t_cut + 1.85 - time.monotonic()) is not None, rec.latest()
        v = rec.latest()
        assert v["stateEstimate.z"] == pytest.approx(0.4, abs=0.03)
        drift = v["stateEstimate.x"] - before["stateEstimate.x"]
        assert 0.15 < drift < 0.32, drift  # 0.5 s at 0.3 m/s, then the slow-down

        # 2 s after the last setpoint: motors off, down, locked until reboot.
        assert wait_until(lambda: rec.latest()["supervisor.info"] & IS_LOCKED, 2.0) is not None
        assert time.monotonic() - t_cut == pytest.approx(2.0, abs=0.35)
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] == 0.0, 1.0) is not None
        assert not again.cf.supervisor.can_fly
        again.cf.commander.send_hover_setpoint(0.0, 0.0, 0.0, 0.4)
        time.sleep(0.3)
        assert rec.latest()["stateEstimate.z"] == 0.0
        again.close()
        closing.join()
    finally:
        relay.close()


def test_log_blocks_are_gone_after_a_second_of_silence(emulator):
    relay = UdpRelay(emulator.port)
    try:
        g = Ground(relay.uri).open()
        rec = LogRecorder(g.cf, ["pm.vbat"], 50)
        rec.wait_first()
        relay.cut()
        time.sleep(1.3)
        relay.restore()
        n = len(rec.samples)
        time.sleep(0.4)  # cflib's pings flow again, but the firmware dropped the block
        assert len(rec.samples) == n
        g.close()
    finally:
        relay.close()


def test_high_level_plan_flies_on_without_the_link(emulator):
    relay = UdpRelay(emulator.port)
    try:
        g = Ground(relay.uri).open()
        g.cf.high_level_commander.takeoff(0.5, 1.0)
        time.sleep(0.2)
        relay.cut()
        t_cut = time.monotonic()
        g.close()  # its goodbye (thrust 0) is lost with the link
        time.sleep(max(0.0, 2.5 - (time.monotonic() - t_cut)))  # beyond every watchdog
        with Ground(emulator.uri) as again:
            rec = LogRecorder(again.cf, STATE, 20)
            v = rec.latest()
            assert v["stateEstimate.z"] == pytest.approx(0.5, abs=0.03)
            assert v["supervisor.info"] & IS_FLYING and not v["supervisor.info"] & IS_LOCKED
            again.cf.high_level_commander.land(0.0, 1.0)
            assert wait_until(lambda: rec.latest()["stateEstimate.z"] < 0.03, 2.0) is not None
    finally:
        relay.close()
