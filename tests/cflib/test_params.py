"""Params through cflib: each write is echoed, a fresh read from the firmware returns the value
written (u8, u16 and float), read-only ones are refused, a write by name (misc channel) lands,
the default value is the boot value, and values live until the drone reboots (a reconnect
reads them back)."""
import threading

import pytest

from support import Ground


@pytest.mark.parametrize("name, value", [
    ("stabilizer.estimator", 1),
    ("stabilizer.controller", 2),
    ("multiranger.filterMask", 3),
    ("hlCommander.vtoff", 0.75),
    ("locSrv.extPosStdDev", 0.008),
])
def test_write_then_fresh_read_returns_the_value(emulator, name, value):
    with Ground(emulator.uri) as g:
        before = g.read_param_fresh(name)
        assert before != pytest.approx(value)
        g.write_param(name, value)
        assert g.param(name) == pytest.approx(value, rel=1e-6)  # cflib's copy, from the echo
        assert g.read_param_fresh(name) == pytest.approx(value, rel=1e-6)  # asked again


def test_read_only_params_cannot_be_written(emulator):
    with Ground(emulator.uri) as g:
        with pytest.raises(AttributeError):
            g.cf.param.set_value("deck.bcFlow2", 0)
        assert g.read_param_fresh("deck.bcFlow2") == 1


def test_write_by_name_on_the_misc_channel(emulator):
    with Ground(emulator.uri) as g:
        replies = []
        got = threading.Event()

        def on_param(pk):
            if pk.channel == 3 and pk.data[0] == 0:
                replies.append(bytes(pk.data))
                got.set()

        g.cf.add_port_callback(2, on_param)
        g.cf.param.set_value_raw("stabilizer.estimator", 0x08, 1)  # u8
        assert got.wait(2.0), "no reply to set-by-name"
        assert replies[-1] == b"\x00stabilizer\x00estimator\x00\x00"  # errno 0
        assert g.read_param_fresh("stabilizer.estimator") == 1
        got.clear()
        g.cf.param.set_value_raw("deck.bcFlow2", 0x08, 0)
        assert got.wait(2.0)
        assert replies[-1].endswith(b"\x0d")  # EACCES: read-only


def test_default_value_is_the_boot_value(emulator):
    with Ground(emulator.uri) as g:
        g.write_param("hlCommander.vland", 0.3)
        got = threading.Event()
        defaults = []
        g.cf.param.get_default_value(
            "hlCommander.vland", lambda name, v: (defaults.append(v), got.set()))
        assert got.wait(2.0), "no default value"
        assert defaults[0] == pytest.approx(0.5)


def test_values_survive_a_reconnect(emulator):
    with Ground(emulator.uri) as g:
        g.write_param("hlCommander.vtoff", 0.42)
    with Ground(emulator.uri) as g:
        assert g.param("hlCommander.vtoff") == pytest.approx(0.42)
