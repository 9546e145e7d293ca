"""External position from a motion-capture source through cflib: the estimate moves into the
mocap's frame (as the Kalman filter does with a 1 cm source), high-level targets are flown in
that frame, and the drone's real displacement (seen by the Multi-ranger against a wall) is the
one commanded."""
import threading
import time

import pytest

from support import Ground, LogRecorder, wait_until

STATE = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "range.right"]


class Mocap:
    """Streams where the drone really is, at 50 Hz, in a frame where it stood at `start`. Its
    truth is the Multi-ranger's distance to the wall on the right (-y): the test only moves the
    drone along y, so y = start y + how much further that wall is; x stays start x."""

    def __init__(self, cf, rec, start):
        self.cf, self.rec, self.start = cf, rec, start
        self.right0 = rec.latest()["range.right"]
        self.sent = 0
        self.stop_ = threading.Event()
        self.thread = threading.Thread(target=self.run, daemon=True)
        self.thread.start()

    def run(self):
        while not self.stop_.is_set():
            v = self.rec.latest()
            y = self.start[1] + (v["range.right"] - self.right0) / 1000.0
            self.cf.extpos.send_extpos(self.start[0], y, v["stateEstimate.z"])
            self.sent += 1
            time.sleep(0.02)

    def close(self):
        self.stop_.set()
        self.thread.join()


def test_estimate_takes_the_mocap_frame_and_flies_in_it(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, STATE, 20)  # 50 Hz: the mocap's truth lags by one sample
        rec.wait_first()
        right0 = rec.latest()["range.right"]
        g.write_param("stabilizer.estimator", 2)
        g.write_param("locSrv.extPosStdDev", 0.01)
        mocap = Mocap(g.cf, rec, (1.5, 2.0, 0.0))
        try:
            assert wait_until(lambda: mocap.sent > 5, 1.0) is not None
            time.sleep(0.1)
            v = rec.latest()
            assert (v["stateEstimate.x"], v["stateEstimate.y"]) == pytest.approx((1.5, 2.0),
                                                                               abs=1e-3)
            hlc = g.cf.high_level_commander
            hlc.takeoff(0.4, 0.8)
            time.sleep(1.0)
            hlc.go_to(1.5, 2.5, 0.4, 0.0, 1.5)  # 0.5 m to the left (+y), in the mocap's frame
            time.sleep(1.8)
            v = rec.latest()
            assert v["stateEstimate.x"] == pytest.approx(1.5, abs=0.05)
            assert v["stateEstimate.y"] == pytest.approx(2.5, abs=0.05)
            # Truth: 0.5 m further from the wall on the right.
            assert v["range.right"] - right0 == pytest.approx(500, abs=50)
            hlc.land(0.0, 0.8)
            time.sleep(1.0)
            hlc.stop()
        finally:
            mocap.close()


def test_external_pose_moves_the_estimate_too(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, STATE, 20)
        rec.wait_first()
        for _ in range(5):
            g.cf.extpos.send_extpose(-1.0, 0.5, 0.0, 0.0, 0.0, 0.0, 1.0)
            time.sleep(0.02)
        assert wait_until(lambda: abs(rec.latest()["stateEstimate.x"] + 1.0) < 1e-3, 1.0)
        assert rec.latest()["stateEstimate.y"] == pytest.approx(0.5, abs=1e-3)
