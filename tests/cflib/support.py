"""Helpers for the cflib tests: the emulator as a child process, a cflib connection that fails
with the step it was stuck on (cflib itself would wait for ever), a log block recorder, and a
UDP relay that can cut the link both ways (a radio link loss, as the firmware sees it)."""
import errno
import select
import signal
import socket
import subprocess
import threading
import time

from cflib.crazyflie import Crazyflie
from cflib.crazyflie.log import LogConfig
from cflib.crazyflie.syncCrazyflie import SyncCrazyflie

CONNECT_TIMEOUT_S = 5.0

# What cflib is waiting for after sending a packet on (port, channel): names the stuck step.
STEP_NAMES = {
    (15, 1): "link service source (wants 'Bitcraze Crazyflie')",
    (13, 1): "platform protocol version",
    (5, 1): "log reset / block control",
    (5, 0): "log TOC",
    (4, 0): "memory count / details",
    (2, 0): "param TOC",
    (2, 1): "param values",
}


def wait_until(predicate, timeout_s, period_s=0.01):
    """Polls predicate until it is true; returns the seconds it took, or None on timeout."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < timeout_s:
        if predicate():
            return time.monotonic() - t0
        time.sleep(period_s)
    return None


class Emulator:
    """`artiqn fake-crazyflie --udp 0`: it prints its URI on stdout once listening."""

    def __init__(self, binary, *args):
        self.stderr = ""
        self.proc = self._spawn([binary, "fake-crazyflie", "--udp", "0", *args])
        ready, _, _ = select.select([self.proc.stdout], [], [], 10.0)
        line = self.proc.stdout.readline().strip() if ready else ""
        if not line.startswith("udp://"):
            self.stop()
            raise RuntimeError(
                f"artiqn fake-crazyflie printed no URI ({line!r}); stderr: {self.stderr}")
        self.uri = line
        self.port = int(line.rsplit(":", 1)[1])

    @staticmethod
    def _spawn(argv, patience_s=20.0):
        # A build relinking the binary makes it briefly unexecutable (EACCES, ETXTBSY): wait.
        t0 = time.monotonic()
        while True:
            try:
                return subprocess.Popen(argv, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
                                        text=True)
            except OSError as e:
                if e.errno not in (errno.EACCES, errno.ETXTBSY) or \
                        time.monotonic() - t0 > patience_s:
                    raise
                time.sleep(0.5)

    def stop(self):
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(timeout=5)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
        self.stderr = self.proc.stderr.read() if self.proc.stderr else ""


class Ground:
    """A cflib SyncCrazyflie with a bounded connect and a record of the packets that went by."""

    def __init__(self, uri, cache_dir=None):
        self.cf = Crazyflie(rw_cache=cache_dir) if cache_dir else Crazyflie()
        self.scf = SyncCrazyflie(uri, cf=self.cf)
        self.sent = []      # (port, channel, bytes) in order
        self.received = []  # likewise
        self.fully_connected = threading.Event()
        self.cf.packet_sent.add_callback(
            lambda pk: self.sent.append((pk.port, pk.channel, bytes(pk.data))))
        self.cf.packet_received.add_callback(
            lambda pk: self.received.append((pk.port, pk.channel, bytes(pk.data))))
        self.cf.fully_connected.add_callback(lambda uri: self.fully_connected.set())

    def stuck_at(self):
        if not self.sent:
            return "nothing sent"
        port, channel, data = self.sent[-1]
        step = STEP_NAMES.get((port, channel), "?")
        answered = sum(1 for p, c, _ in self.received if (p, c) == (port, channel))
        return (f"last request {port}:{channel} [{data.hex(' ')}] ({step}); "
                f"{len(self.received)} packets received, {answered} of them on {port}:{channel}")

    def open(self, timeout_s=CONNECT_TIMEOUT_S, wait_params=True):
        """Connects (TOCs) and, by default, waits for every param value, as a ground station
        does before flying. AssertionError naming the step when it does not finish in time."""
        errors = []

        def run():
            try:
                self.scf.open_link()
            except Exception as e:  # cflib reports a failed connect as a bare Exception
                errors.append(e)

        t = threading.Thread(target=run, daemon=True)
        t.start()
        t.join(timeout_s)
        if t.is_alive():
            raise AssertionError(
                f"cflib did not connect within {timeout_s} s: {self.stuck_at()}")
        if errors:
            raise AssertionError(f"cflib failed to connect: {errors[0]}")
        if wait_params and not self.fully_connected.wait(timeout_s):
            raise AssertionError(
                f"cflib connected but the param values did not all arrive within "
                f"{timeout_s} s: {self.stuck_at()}")
        return self

    def close(self):
        if self.scf.is_link_open():
            self.scf.close_link()

    def __enter__(self):
        return self if self.scf.is_link_open() else self.open()

    def __exit__(self, *exc):
        self.close()

    def param(self, name):
        return float(self.cf.param.get_value(name))

    def read_param_fresh(self, name, timeout_s=2.0):
        """Asks the firmware for the value again (not cflib's copy) and returns it."""
        group, short = name.split(".")
        got = threading.Event()
        values = []

        def cb(complete_name, value):
            values.append(value)
            got.set()

        self.cf.param.add_update_callback(group=group, name=short, cb=cb)
        try:
            self.cf.param.request_param_update(name)
            assert got.wait(timeout_s), f"no value for {name} within {timeout_s} s"
        finally:
            self.cf.param.remove_update_callback(group=group, name=short, cb=cb)
        return float(values[-1])

    def write_param(self, name, value, timeout_s=2.0):
        """Writes and waits for the firmware's echo (cflib updates its copy from the echo)."""
        group, short = name.split(".")
        got = threading.Event()
        self.cf.param.add_update_callback(group=group, name=short, cb=lambda n, v: got.set())
        self.cf.param.set_value(name, value)
        assert got.wait(timeout_s), f"no echo for the write of {name} within {timeout_s} s"


class LogRecorder:
    """One cflib log block; keeps (arrival time, firmware timestamp ms, values)."""

    def __init__(self, cf, variables, period_ms, name="test"):
        self.samples = []
        self.errors = []
        self.config = LogConfig(name=name, period_in_ms=period_ms)
        for v in variables:
            if isinstance(v, tuple):
                self.config.add_variable(*v)
            else:
                self.config.add_variable(v)
        cf.log.add_config(self.config)
        self.config.data_received_cb.add_callback(
            lambda ts, data, conf: self.samples.append((time.monotonic(), ts, dict(data))))
        self.config.error_cb.add_callback(lambda conf, msg: self.errors.append(msg))
        self.config.start()

    def wait_first(self, timeout_s=2.0):
        assert wait_until(lambda: self.samples, timeout_s) is not None, (
            f"log block {self.config.name} delivered nothing within {timeout_s} s "
            f"(errors: {self.errors})")

    def latest(self):
        self.wait_first()
        return self.samples[-1][2]

    def since(self, t_mono):
        return [s for s in self.samples if s[0] >= t_mono]

    def stop(self):
        self.config.stop()
        self.config.delete()


class UdpRelay:
    """cflib -> relay -> emulator and back. cut() drops everything both ways, as a radio out of
    range: neither side hears the other, and neither is told."""

    def __init__(self, target_port, host="127.0.0.1"):
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind((host, 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.connect((host, target_port))
        self.uri = f"udp://{host}:{self.front.getsockname()[1]}"
        self.client = None
        self.cut_ = threading.Event()
        self.stop_ = threading.Event()
        self.thread = threading.Thread(target=self._run, daemon=True)
        self.thread.start()

    def cut(self):
        self.cut_.set()

    def restore(self):
        self.cut_.clear()

    def _run(self):
        while not self.stop_.is_set():
            ready, _, _ = select.select([self.front, self.back], [], [], 0.05)
            for s in ready:
                try:
                    data, addr = s.recvfrom(1024)
                except OSError:
                    continue
                if self.cut_.is_set():
                    continue
                if s is self.front:
                    self.client = addr
                    self.back.send(data)
                elif self.client is not None:
                    self.front.sendto(data, self.client)

    def close(self):
        self.stop_.set()
        self.thread.join()
        self.front.close()
        self.back.close()
