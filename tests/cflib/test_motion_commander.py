"""cflib's MotionCommander (what the paper's real flights used): take-off resets the estimator
and climbs to the default height, distance moves end where they should in the estimate, a turn
turns the body frame, and leaving the context lands and stops. Each check allows the drone
0.6 s to settle, as a real one needs after a step in its setpoint."""
from cflib.positioning.motion_commander import MotionCommander

from support import Ground, LogRecorder, wait_until

STATE = ["stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.yaw",
         "supervisor.info"]
TOL_M = 0.05
SETTLE_S = 0.6


def settles(rec, tol=TOL_M, **targets):
    """True when every stateEstimate.<key> is within tol of its target within SETTLE_S."""
    def close():
        v = rec.latest()
        return all(abs(v["stateEstimate." + k] - t) < tol for k, t in targets.items())
    return wait_until(close, SETTLE_S) is not None


def test_take_off_moves_turn_and_land(emulator):
    with Ground(emulator.uri) as g:
        rec = LogRecorder(g.cf, STATE, 20)
        rec.wait_first()
        with MotionCommander(g.scf, default_height=0.4) as mc:
            assert settles(rec, x=0.0, y=0.0, z=0.4), rec.latest()
            mc.forward(0.4)  # 0.2 m/s: 2 s
            mc.left(0.3)
            assert settles(rec, x=0.4, y=0.3, z=0.4), rec.latest()
            mc.turn_left(90)  # 72 deg/s
            assert settles(rec, tol=6.0, yaw=90.0), rec.latest()
            mc.forward(0.2)  # body forward is now world +y
            assert settles(rec, x=0.4, y=0.5, z=0.4), rec.latest()
            mc.up(0.2)
            assert settles(rec, z=0.6), rec.latest()
        assert wait_until(lambda: rec.latest()["stateEstimate.z"] < 0.02, 1.0) is not None
        assert rec.latest()["supervisor.info"] & (1 << 4) == 0
