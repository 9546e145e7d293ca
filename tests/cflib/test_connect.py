"""cflib's connection sequence against the emulator, step by step as cflib takes it: link
service source, protocol version, log reset and log TOC, the memory count, param TOC and every
param value; then the TOC cache (a second connect downloads no TOC item) and a reconnect."""
from support import Ground, LogRecorder, wait_until

# The log variables and params a ground station of this lab uses (cflib examples, the paper's
# flight script, the project's own client).
LOG_VARIABLES = [
    "stateEstimate.x", "stateEstimate.y", "stateEstimate.z", "stateEstimate.vx",
    "stateEstimate.vy", "stateEstimate.vz", "stateEstimate.yaw", "range.front", "range.back",
    "range.left", "range.right", "range.up", "range.zrange", "pm.vbat", "supervisor.info",
    "kalman.varPX", "kalman.varPY", "kalman.varPZ",
]
PARAMS = [
    "kalman.resetEstimation", "stabilizer.estimator", "stabilizer.controller", "stabilizer.stop",
    "commander.enHighLevel", "hlCommander.vtoff", "hlCommander.vland", "locSrv.extPosStdDev",
    "deck.bcMultiranger", "deck.bcFlow2", "deck.bcZRanger2", "multiranger.filterMask",
]


def toc_item_requests(ground, port):
    return [d for p, c, d in ground.sent if (p, c) == (port, 0) and d[:1] == b"\x02"]


def test_connects_and_downloads_every_step(emulator):
    with Ground(emulator.uri).open() as g:
        cf = g.cf
        # Link service source answered with the magic, so cflib asked for the version.
        assert cf.platform.get_protocol_version() >= 4, "cflib fell back to the unversioned path"
        # Log TOC (V2) with the variables, types as the firmware declares them.
        for name in LOG_VARIABLES:
            assert cf.log.toc.get_element_by_complete_name(name) is not None, name
        assert cf.log.toc.get_element_by_complete_name("stateEstimate.x").ctype == "float"
        assert cf.log.toc.get_element_by_complete_name("range.front").ctype == "uint16_t"
        # Memory subsystem: the count was answered and the refresh finished.
        assert cf.mem.nbr_of_mems == len(cf.mem.mems)
        # Param TOC and every value read.
        for name in PARAMS:
            assert cf.param.toc.get_element_by_complete_name(name) is not None, name
        for group, names in cf.param.toc.toc.items():
            for short in names:
                assert short in cf.param.values.get(group, {}), f"{group}.{short} never read"
        assert g.param("stabilizer.estimator") == 2
        assert g.param("deck.bcFlow2") == 1 and g.param("deck.bcMultiranger") == 1
        assert g.param("hlCommander.vtoff") == 0.5
        # The read-only flag arrived (cflib refuses to write those).
        assert cf.param.toc.get_element_by_complete_name("deck.bcFlow2").access == 1
        assert cf.param.toc.get_element_by_complete_name("stabilizer.estimator").access == 0


def test_echo_answers_the_latency_ping(emulator):
    with Ground(emulator.uri).open() as g:
        # cflib pings every 100 ms once connected and times the echo.
        def echoes():
            return [d for p, c, d in g.received if (p, c) == (15, 0)]
        assert wait_until(lambda: len(echoes()) >= 3, 2.0) is not None, "echo pings unanswered"
        sent = [d for p, c, d in g.sent if (p, c) == (15, 0)]
        assert echoes()[0] in sent  # unchanged
        assert wait_until(lambda: g.cf.link_statistics.latency.latency > 0.0, 2.0) is not None


def test_second_connect_takes_the_tocs_from_the_cache(emulator, toc_cache_dir):
    with Ground(emulator.uri, cache_dir=toc_cache_dir).open() as first:
        assert len(toc_item_requests(first, 5)) > 0 and len(toc_item_requests(first, 2)) > 0
        log_count = len(first.cf.log.toc.toc)
    with Ground(emulator.uri, cache_dir=toc_cache_dir).open() as second:
        # Same CRCs -> no TOC item downloaded, the TOCs are the cached ones.
        assert toc_item_requests(second, 5) == []
        assert toc_item_requests(second, 2) == []
        assert len(second.cf.log.toc.toc) == log_count
        assert second.param("stabilizer.estimator") == 2


def test_reconnect_after_a_clean_close_streams_again(emulator):
    with Ground(emulator.uri).open() as g:
        rec = LogRecorder(g.cf, ["pm.vbat", "stateEstimate.z"], 100)
        rec.wait_first()
    with Ground(emulator.uri).open() as g:
        rec = LogRecorder(g.cf, ["pm.vbat", "stateEstimate.z"], 100)
        rec.wait_first()
        assert abs(rec.latest()["pm.vbat"] - 4.1) < 1e-3
