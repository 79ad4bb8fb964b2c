"""Drives a real vibd for the integration tests: a config on ephemeral
loopback ports, the process, its sockets (REQ/DEALER queries, a SUB that has
seen a status message before anything is pushed, a PUSH producer), bounded
waits, and a check at the end that it neither crashed nor printed a
sanitizer report."""
import json
import os
import signal
import socket
import subprocess
import time

import numpy as np
import zmq

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, os.environ.get("VIB_BUILD", "build"))
VIBD = os.path.join(BUILD, "vibd")
VIBCTL = os.path.join(BUILD, "vibctl")
WAIT_S = 10.0
SANITIZER_MARKS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehavior",
                   "ThreadSanitizer")


def free_ports(n):
    """n distinct free TCP ports on 127.0.0.1: all held open until all are
    found, so the kernel cannot hand out the same port twice."""
    socks = []
    try:
        for _ in range(n):
            s = socket.socket()
            s.bind(("127.0.0.1", 0))
            socks.append(s)
        return [s.getsockname()[1] for s in socks]
    finally:
        for s in socks:
            s.close()


def wait_for(cond, what, timeout=WAIT_S, step=0.02):
    """Polls cond() until it returns something true; fails naming what."""
    end = time.monotonic() + timeout
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > end:
            raise AssertionError(f"timed out after {timeout} s waiting for {what}")
        time.sleep(step)


# VIBD_TEST_THREADS=N: every generated config gets [daemon] threads = N (the
# daemon tests run with analysis worker threads; unset: the default, 1).
TEST_THREADS = os.environ.get("VIBD_TEST_THREADS", "")


def config_text(ports, analysis="", extra="", daemon_extra=""):
    q, p, i = ports
    if TEST_THREADS and "threads" not in daemon_extra:
        daemon_extra = f"threads = {TEST_THREADS}\n{daemon_extra}"
    return (f"[daemon]\nquery = tcp://127.0.0.1:{q}\npublish = tcp://127.0.0.1:{p}\n"
            f"ingest = tcp://127.0.0.1:{i}\nlog_level = debug\n{daemon_extra}\n"
            f"[analysis]\n{analysis}\n{extra}")


class Daemon:
    def __init__(self, tmp_path, analysis="", extra="", daemon_extra="", env=None):
        self.tmp = tmp_path
        self.ctx = zmq.Context()
        self.analysis, self.extra, self.daemon_extra = analysis, extra, daemon_extra
        self.conf = tmp_path / "vibd.conf"
        self.log = tmp_path / "vibd.log"
        self.proc = None
        self._sub = None
        self._push = None

        def start():
            self.ports = tuple(free_ports(3))
            self.write_config()
            self.proc = subprocess.Popen([VIBD, "-c", str(self.conf)], cwd=tmp_path,
                                         stdout=subprocess.DEVNULL,
                                         stderr=open(self.log, "w"),
                                         env={**os.environ, **(env or {})})
            return self.proc
        start_until_bound(start, self.try_status, self.stderr, "vibd", "vibd to answer")

    def write_config(self, analysis=None, extra=None, daemon_extra=None, text=None):
        if text is None:
            text = config_text(self.ports, self.analysis if analysis is None else analysis,
                               self.extra if extra is None else extra,
                               self.daemon_extra if daemon_extra is None else daemon_extra)
        self.conf.write_text(text)

    def endpoint(self, which):
        return f"tcp://127.0.0.1:{self.ports[('query', 'publish', 'ingest').index(which)]}"

    def stderr(self):
        return self.log.read_text(errors="replace")

    # ---- queries ----
    def request(self, frames, dealer=False, timeout=WAIT_S):
        """Sends one request (bytes, or a list of frames); returns the reply frames."""
        return request_frames(self.ctx, self.endpoint("query"), frames, dealer, timeout)

    def query(self, req, **kw):
        frames = self.request(json.dumps(req).encode(), **kw)
        return json.loads(frames[0]), frames[1:]

    def try_status(self):
        try:
            rep, _ = self.query({"cmd": "status"}, timeout=0.3)
            return rep if rep.get("ok") else None
        except AssertionError:
            return None

    def status(self):
        rep, _ = self.query({"cmd": "status"})
        assert rep["ok"], rep
        return rep

    def channel_status(self, name):
        for c in self.status()["channels"]:
            if c["name"] == name:
                return c
        return None

    def ingest_status(self):
        return next(s for s in self.status()["sources"] if s["type"] == "ingest")

    # ---- publish / ingest ----
    def subscriber(self):
        """A SUB socket that has received a status message (past the slow joiner)."""
        if self._sub is None:
            s = self.ctx.socket(zmq.SUB)
            s.setsockopt(zmq.LINGER, 0)
            s.setsockopt(zmq.SUBSCRIBE, b"")
            s.connect(self.endpoint("publish"))
            end = time.monotonic() + WAIT_S
            while True:
                assert time.monotonic() < end, "no status message on the PUB socket"
                if s.poll(100) and s.recv_multipart()[0] == b"status":
                    break
            self._sub = s
        return self._sub

    def next_spectrum(self, channel, timeout=WAIT_S):
        s = self.subscriber()
        end = time.monotonic() + timeout
        while True:
            left = end - time.monotonic()
            assert left > 0, f"no spectrum of {channel} within {timeout} s"
            if not s.poll(int(left * 1000) + 1):
                continue
            f = s.recv_multipart()
            if f[0] == f"spectrum/{channel}".encode():
                assert len(f) == 3
                h = json.loads(f[1])
                return h, np.frombuffer(f[2], "<f4")

    def push(self, header, payload):
        if self._push is None:
            self._push = self.ctx.socket(zmq.PUSH)
            self._push.setsockopt(zmq.LINGER, 2000)
            self._push.connect(self.endpoint("ingest"))
        frames = [json.dumps(header).encode() if isinstance(header, dict) else header]
        if isinstance(payload, list):
            frames += payload
        elif payload is not None:
            frames.append(payload)
        self._push.send_multipart(frames)

    # ---- life ----
    def signal(self, sig):
        self.proc.send_signal(sig)

    def stop(self):
        """SIGTERM; returns the exit code (None if it had to be killed)."""
        if self.proc.poll() is None:
            self.proc.send_signal(signal.SIGTERM)
            try:
                self.proc.wait(WAIT_S)
            except subprocess.TimeoutExpired:
                self.proc.kill()
                self.proc.wait()
                return None
        return self.proc.returncode

    def close(self):
        for s in (self._sub, self._push):
            if s is not None:
                s.close(0)
        self.ctx.term()


def check_clean_exit(d):
    """Stops d; fails if it crashed, hung or printed a sanitizer report."""
    running = d.proc.poll() is None
    rc = d.stop()
    d.close()
    log = d.stderr()
    assert running, f"vibd died during the test (exit {d.proc.returncode}):\n{log[-3000:]}"
    assert rc == 0, f"vibd exited with {rc} on SIGTERM:\n{log[-3000:]}"
    for mark in SANITIZER_MARKS:
        assert mark not in log, f"sanitizer report in vibd's stderr:\n{log[-5000:]}"


def tone(fs, freqs, amps, count):
    t = np.arange(count) / fs
    return np.stack([a * np.sin(2 * np.pi * f * t) for f, a in zip(freqs, amps)], axis=1)


def vibctl_analyze(wav, *args):
    r = subprocess.run([VIBCTL, "analyze", str(wav), "--format", "json", *args],
                       capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    doc = json.loads(r.stdout)
    return doc if isinstance(doc, list) else [doc]


def write_wav(path, samples, fs):
    """samples (frames x channels, float32, float64 or int16) as a WAV holding
    exactly those values (sox would pass floats through its 32-bit integers)."""
    import struct
    samples = np.ascontiguousarray(samples)
    code = 1 if samples.dtype.kind == "i" else 3          # PCM or IEEE float
    data = samples.astype(samples.dtype.newbyteorder("<")).tobytes()
    ch, width = samples.shape[1], samples.dtype.itemsize
    fmt = struct.pack("<HHIIHH", code, ch, int(fs), int(fs) * ch * width, ch * width, width * 8)
    body = b"WAVE" + b"fmt " + struct.pack("<I", len(fmt)) + fmt
    if code == 3:
        body += b"fact" + struct.pack("<II", 4, samples.shape[0])
    body += b"data" + struct.pack("<I", len(data)) + data
    path.write_bytes(b"RIFF" + struct.pack("<I", len(body)) + body)


# ---- accounting (docs/reliability.md, ## Accounting) ----
def accounting_problems(st):
    """The breaches of samples_in = analysed + pending + sum(dropped) in a
    status reply, per channel and per source (its "accounting" object)."""
    bad = []
    for c in st["channels"]:
        total = c["samples_analysed"] + c["samples_pending"] + sum(c["dropped"].values())
        if c["samples_in"] != total:
            bad.append(f"channel {c['name']}: samples_in {c['samples_in']} != analysed "
                       f"{c['samples_analysed']} + pending {c['samples_pending']} + dropped "
                       f"{c['dropped']}")
    for s in st["sources"]:
        a = s.get("accounting")
        if a is None:
            bad.append(f"source {s['name']}: no accounting object")
            continue
        total = a["samples_analysed"] + a["samples_pending"] + sum(a["dropped"].values())
        if a["samples_in"] != total:
            bad.append(f"source {s['name']}: samples_in {a['samples_in']} != analysed "
                       f"{a['samples_analysed']} + pending {a['samples_pending']} + dropped "
                       f"{a['dropped']}")
    return bad


def check_accounting(d_or_status):
    """Asserts the accounting identity for every channel and source of a
    Daemon (its status now) or of a status reply; returns the status."""
    st = d_or_status.status() if hasattr(d_or_status, "status") else d_or_status
    bad = accounting_problems(st)
    assert not bad, "accounting identity broken:\n" + "\n".join(bad)
    return st


def check_unaffected(d, channel="alive", fs=4096.0, n=None):
    """The daemon still answers and still analyses: a tone pushed on a fresh
    channel comes out as a spectrum on the PUB socket at its frequency.  n:
    samples to push (default 8192, enough for any block up to 4096 at
    overlap 0.5 and an average of 3).  Checks the accounting too."""
    count = n or 8192
    f0 = fs / 8
    x = (0.5 * np.sin(2 * np.pi * f0 * np.arange(count) / fs)).astype("<f4")
    d.subscriber()
    d.push({"channel": channel, "fs": fs, "format": "f32le"}, x.tobytes())
    h, _ = d.next_spectrum(channel)
    assert abs(max(h["peaks"], key=lambda p: p["value"])["freq_hz"] - f0) <= h["df"], h["peaks"]
    assert d.proc.poll() is None, "vibd died"
    return check_accounting(d)


def rss_kib(pid):
    """Resident set size of a process, KiB (from /proc)."""
    with open(f"/proc/{pid}/status") as f:
        for line in f:
            if line.startswith("VmRSS:"):
                return int(line.split()[1])
    raise AssertionError(f"no VmRSS for pid {pid}")


# ---- processes on ephemeral ports, requests (vibd, vibd --proxy) ----
def start_until_bound(start, ready, stderr, name, waiting, attempts=5):
    """Starts a process that binds freshly chosen ephemeral ports: start()
    chooses them, writes the config and returns the Popen; then waits until
    ready() or the process exits.  One that exits saying "cannot bind" (a port
    taken between choosing and binding) is started again, at most attempts
    times; any other exit fails with stderr().  Returns the running Popen."""
    for _attempt in range(attempts):
        proc = start()
        try:
            wait_for(lambda: proc.poll() is not None or ready(), waiting)
        except AssertionError:
            proc.kill()
            raise
        if proc.poll() is None:
            return proc
        if "cannot bind" not in stderr():
            raise AssertionError(f"{name} exited with {proc.returncode}:\n{stderr()}")
    raise AssertionError(f"{name} could not bind ephemeral ports {attempts} times")


def request_frames(ctx, endpoint, frames, dealer=False, timeout=WAIT_S, who=""):
    """Sends one request (bytes, or a list of frames) from a fresh REQ (or
    DEALER) socket; returns the reply frames.  who: " from X" in the error."""
    s = ctx.socket(zmq.DEALER if dealer else zmq.REQ)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(endpoint)
    try:
        s.send_multipart(frames if isinstance(frames, list) else [frames])
        if not s.poll(int(timeout * 1000)):
            raise AssertionError(f"no reply{who} within {timeout} s to {frames!r:.200}")
        return s.recv_multipart()
    finally:
        s.close()


def no_quarantine_env():
    """ASAN_OPTIONS for a daemon whose RSS is measured: under ASan freed
    memory sits in a quarantine (256 MiB by default) and RSS grows until it is
    full, which says nothing about leaks; 0 turns it off (no effect without
    ASan)."""
    opts = os.environ.get("ASAN_OPTIONS", "")
    return {"ASAN_OPTIONS": ":".join(o for o in (opts, "quarantine_size_mb=0") if o)}



def is_asan(pid):
    """Whether the process runs with AddressSanitizer (its RSS swings by many
    MiB with its allocator; leaks are LeakSanitizer's to find at exit)."""
    try:
        with open(f"/proc/{pid}/maps") as f:
            return "libasan" in f.read()
    except OSError:
        return False
