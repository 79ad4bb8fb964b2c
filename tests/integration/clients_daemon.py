"""The real vibd for the clients' integration tests: a config on free
loopback ports (found by binding port 0), started, waited for with a bounded
number of `status` queries, and always stopped; a daemon that died on its
own, or did not exit 0 on SIGTERM, fails the test."""
import os
import signal
import subprocess
import sys
import time

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, os.environ.get("VIB_BUILD", "build"))
VIBD = os.path.join(BUILD, "vibd")
VIBCTL = os.path.join(BUILD, "vibctl")
VIBSEND = os.path.join(BUILD, "vibsend")
sys.path.insert(0, os.path.join(ROOT, "clients", "python"))

import vibd_client  # noqa: E402
from daemon_harness import free_ports  # noqa: E402,F401  (re-exported to the client tests)


def daemon_missing():
    """Why the daemon cannot run yet, or None."""
    with open(os.path.join(ROOT, "daemon", "main.c")) as f:
        if "PLACEHOLDER: the main loop" in f.read():
            return "daemon/main.c still has its PLACEHOLDER main loop: vibd cannot serve yet"
    return None


CONFIG = """\
[daemon]
query = tcp://127.0.0.1:{q}
publish = tcp://127.0.0.1:{p}
ingest = tcp://127.0.0.1:{i}
recordings = {rec}
auto_channels = true
log_level = info

[analysis]
n = 4096
window = hann
overlap = 0.5
scaling = amplitude
average = linear:2
detrend = none
peaks = 5
fftw_check = 10
history = 16
"""


class Daemon:
    def __init__(self, tmp_path):
        q, p, i = free_ports(3)
        self.query = f"tcp://127.0.0.1:{q}"
        self.publish = f"tcp://127.0.0.1:{p}"
        self.ingest = f"tcp://127.0.0.1:{i}"
        self.recordings = tmp_path / "recordings"
        self.recordings.mkdir()
        self.config = tmp_path / "vibd.conf"
        self.config.write_text(CONFIG.format(q=q, p=p, i=i, rec=self.recordings))
        self.log_path = tmp_path / "vibd.log"
        self._log = open(self.log_path, "w")
        self.proc = subprocess.Popen([VIBD, "-c", str(self.config)], stdout=self._log,
                                     stderr=subprocess.STDOUT)
        self.client = vibd_client.Client(self.query, publish=self.publish, timeout=0.5)

    def log(self):
        self._log.flush()
        return self.log_path.read_text()

    def wait_ready(self, seconds=10):
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            if self.proc.poll() is not None:
                pytest.fail(f"vibd exited with {self.proc.returncode} at start:\n{self.log()}")
            try:
                self.client.status()
                return
            except vibd_client.NoDaemon:
                pass
        pytest.fail(f"vibd did not answer status within {seconds} s:\n{self.log()}")

    def stop(self):
        crashed = self.proc.poll()
        if crashed is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                rc = self.proc.wait(timeout=10)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                rc = "a hang (killed after 10 s)"
        self._log.close()
        if crashed is not None:
            pytest.fail(f"vibd died during the test (exit {crashed}):\n{self.log_path.read_text()}")
        if rc != 0:
            pytest.fail(f"vibd answered SIGTERM with {rc}:\n{self.log_path.read_text()}")

    def vibctl(self, *args, timeout=30):
        return subprocess.run([VIBCTL, *args], capture_output=True, text=True, timeout=timeout)

    def vibsend(self, *args, timeout=60):
        return subprocess.run([VIBSEND, "-e", self.ingest, *args], capture_output=True,
                              text=True, timeout=timeout)

    def wait_for(self, what, check, seconds=15):
        """Polls check() (returns a value or None) until it gives a value."""
        deadline = time.monotonic() + seconds
        while time.monotonic() < deadline:
            got = check()
            if got is not None:
                return got
            if self.proc.poll() is not None:
                pytest.fail(f"vibd died while waiting for {what}:\n{self.log()}")
            time.sleep(0.05)   # polling interval of a bounded wait, not a delay to rely on
        pytest.fail(f"timed out after {seconds} s waiting for {what}:\n{self.log()}")


def start(tmp_path):
    reason = daemon_missing()
    if reason:
        pytest.skip(reason)
    for binary in (VIBD, VIBCTL):
        if not os.access(binary, os.X_OK):
            pytest.fail(f"{binary} not built")
    d = Daemon(tmp_path)
    try:
        d.wait_ready()
    except BaseException:
        d.stop()
        raise
    return d
