"""Log blocks through cflib: at 10 Hz and 100 Hz the samples come at that rate (count and the
firmware's timestamps), values are what the drone is (battery voltage, on the ground, the
Multi-ranger's view of the world), a variable fetched as another type is converted, and a
stopped block stops."""
import statistics
import time

import pytest

from support import Emulator, Ground, LogRecorder, wait_until


@pytest.mark.parametrize("period_ms", [100, 10])
def test_block_streams_at_its_period(emulator, period_ms):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z",
                                 "pm.vbat"], period_ms)
        rec.wait_first()
        t0 = time.monotonic()
        time.sleep(2.0)
        samples = rec.since(t0)
        expected = 2000 / period_ms
        assert abs(len(samples) - expected) <= 0.1 * expected + 2, (len(samples), expected)
        stamps = [s[1] for s in samples]
        steps = [b - a for a, b in zip(stamps, stamps[1:])]
        assert statistics.median(steps) == pytest.approx(period_ms, abs=2)
        assert all(st > 0 for st in steps)  # the firmware clock only goes forward
        last = samples[-1][2]
        assert last["pm.vbat"] == pytest.approx(4.1, abs=1e-4)
        assert last["stateEstimate.z"] == 0.0  # on the ground


def test_values_follow_the_drone_and_its_world(artiqn_binary):
    emu = Emulator(artiqn_binary, "--battery-v", "3.7")
    try:
        with Ground(emu.uri) as g:
            rec = LogRecorder(g.cf, ["pm.vbat", "range.front", "range.left", "range.right",
                                     "range.back", "range.up", "supervisor.info"], 100)
            v = rec.latest()
            assert v["pm.vbat"] == pytest.approx(3.7, abs=1e-4)
            # The representative world from its start (0, -3): a wall 1 m to the right (-y),
            # open behind (-x, beyond the 4 m reach -> 32767, "no reading"), nothing above.
            assert v["range.right"] == pytest.approx(1000, abs=5)
            assert v["range.back"] == 32767 and v["range.up"] == 32767
            assert 0 < v["range.front"] < 4000 and 0 < v["range.left"] < 4000
            assert v["supervisor.info"] & (1 << 3)  # can fly
    finally:
        emu.stop()


def test_fetch_as_another_type_is_converted(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, [("pm.vbat", "FP16"), ("range.right", "float")], 100)
        v = rec.latest()
        assert v["pm.vbat"] == pytest.approx(4.1, abs=0.005)  # half precision
        assert v["range.right"] == pytest.approx(1000.0, abs=5)


def test_stopped_block_stops(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, ["pm.vbat"], 20)
        rec.wait_first()
        rec.config.stop()
        assert wait_until(lambda: not rec.config.started, 1.0) is not None
        time.sleep(0.1)
        n = len(rec.samples)
        time.sleep(0.3)
        assert len(rec.samples) == n
