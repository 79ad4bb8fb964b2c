"""Faults (issue 6, docs/reliability.md "## Faults") against the real vibd: a
producer killed mid-stream (kill -9) and restarted; subscribers that connect,
vanish and reconnect; a subscriber that never reads (it loses spectra at the
PUB high-water mark, a normal subscriber loses none - contiguous seq - and
ingest never blocks); clients that send a request and vanish (the ROUTER keeps
nothing: status counters and RSS stay flat); kill -9 of the daemon and a
restart from the same config; SIGHUP adding, removing and changing channels
while data flow; a file source whose file is deleted, replaced or cut short
during its replay.  Every test checks the accounting identity (samples_in =
analysed + pending + dropped, per channel and per source).

Also covered elsewhere: a zmq source's producer restarted on the same port
(test_source_zmq.py::test_producer_restarted_on_the_same_port_data_resumes),
SIGHUP with a broken file (test_daemon_signals.py)."""
import json
import os
import signal
import statistics
import subprocess
import sys
import threading
import time

import numpy as np
import pytest
import zmq

from daemon_harness import (VIBD, WAIT_S, Daemon, check_accounting, check_clean_exit,
                            check_unaffected, is_asan, no_quarantine_env, rss_kib, tone, wait_for,
                            write_wav)

FS = 4096.0
N = 256
ANALYSIS = f"n = {N}\noverlap = 0.5\nscaling = amplitude\nhistory = 4\naverage = none\n" \
           "fftw_check = 0\ndamping = false\n"

PRODUCER = r"""
import json, sys, time
import numpy as np, zmq
endpoint, channel, seq = sys.argv[1], sys.argv[2], int(sys.argv[3])
ctx = zmq.Context()
s = ctx.socket(zmq.PUSH)
s.connect(endpoint)
fs, n = 4096.0, 512
k = 0
while True:
    t = (np.arange(n) + k * n) / fs
    x = (0.5 * np.sin(2 * np.pi * 512.0 * t)).astype("<f4")
    s.send_multipart([json.dumps({"channel": channel, "fs": fs, "format": "f32le",
                                  "seq": seq}).encode(), x.tobytes()])
    print(seq, flush=True)
    seq += 1
    k += 1
    time.sleep(0.002)
"""


def spawn_producer(d, channel, seq=0):
    return subprocess.Popen([sys.executable, "-c", PRODUCER, d.endpoint("ingest"), channel,
                             str(seq)], stdout=subprocess.PIPE, text=True)


@pytest.fixture
def daemon(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS)
    yield d
    check_clean_exit(d)


def test_producer_killed_mid_stream_and_restarted(daemon):
    d = daemon
    p = spawn_producer(d, "prod")
    try:
        wait_for(lambda: (c := d.channel_status("prod")) and c["messages"] >= 50,
                 "50 messages from the producer")
        p.kill()                         # mid-stream, no goodbye
        p.wait()
        c1 = wait_for(lambda: (a := d.channel_status("prod")) and
                      (time.sleep(0.3) or a == d.channel_status("prod")) and a,
                      "the stream to stop")
        check_accounting(d)
        # Restarted: its seq starts again at 0, counted as a step back, and
        # the analysis goes on with the same channel.
        p = spawn_producer(d, "prod", seq=0)
        c2 = wait_for(lambda: (c := d.channel_status("prod")) and
                      c["messages"] >= c1["messages"] + 50 and c, "the restarted producer")
        assert c2["seq_backwards"] == 1 and c2["restarts"] == 0
        assert c2["spectra"] > c1["spectra"]
        h, v = d.next_spectrum("prod")
        assert abs(h["peaks"][0]["freq_hz"] - 512.0) <= h["df"] / 2
        assert d.ingest_status()["bad_messages"] == 0
    finally:
        p.kill()
        p.wait()
    check_accounting(d)
    check_unaffected(d)


def push_stream(d, channel, messages, frames=N * 4, sndtimeo_ms=5000, pace_s=0.0):
    """Pushes messages x frames of a 512 Hz tone (seq 0..), one every pace_s
    seconds at most; every send must complete within sndtimeo_ms (ingest never
    blocks).  Returns the count."""
    s = d.ctx.socket(zmq.PUSH)
    s.setsockopt(zmq.LINGER, 5000)
    s.setsockopt(zmq.SNDTIMEO, sndtimeo_ms)
    s.connect(d.endpoint("ingest"))
    x = tone(FS, [512.0], [0.5], frames).astype("<f4").tobytes()
    try:
        for seq in range(messages):
            s.send_multipart([json.dumps({"channel": channel, "fs": FS, "format": "f32le",
                                          "seq": seq}).encode(), x])
            if pace_s:
                time.sleep(pace_s)
    finally:
        s.close()
    return messages


class Reader(threading.Thread):
    """A normal subscriber: reads everything (no receive limit), keeps the
    seq of each spectrum of one channel."""

    def __init__(self, ctx, endpoint, channel):
        super().__init__(daemon=True)
        self.sock = ctx.socket(zmq.SUB)
        self.sock.setsockopt(zmq.LINGER, 0)
        self.sock.setsockopt(zmq.RCVHWM, 0)
        self.sock.setsockopt(zmq.SUBSCRIBE, f"spectrum/{channel}".encode())
        self.sock.setsockopt(zmq.SUBSCRIBE, b"status")
        self.sock.connect(endpoint)
        self.topic = f"spectrum/{channel}".encode()
        self.seqs, self.ready, self.stop = [], threading.Event(), threading.Event()

    def run(self):
        while not self.stop.is_set():
            if not self.sock.poll(50):
                continue
            f = self.sock.recv_multipart()
            if f[0] == b"status":
                self.ready.set()
            elif f[0] == self.topic:
                self.seqs.append(json.loads(f[1])["seq"])
        self.sock.close()


def test_a_subscriber_that_never_reads_loses_alone_and_ingest_never_blocks(daemon):
    d = daemon
    lazy = d.ctx.socket(zmq.SUB)
    lazy.setsockopt(zmq.LINGER, 0)
    lazy.setsockopt(zmq.RCVHWM, 1)
    lazy.setsockopt(zmq.RCVBUF, 4096)
    lazy.setsockopt(zmq.SUBSCRIBE, b"")
    lazy.connect(d.endpoint("publish"))
    r = Reader(d.ctx, d.endpoint("publish"), "flood")
    r.start()
    try:
        assert r.ready.wait(WAIT_S), "the normal subscriber saw no status message"
        time.sleep(0.3)                  # the lazy one is connected too
        messages = 800                   # x 1024 frames: 6399 spectra at hop 128
        began = time.monotonic()
        # Paced (32 spectra per message, ~3000/s): vibd now makes them faster
        # than this test's Python reader thread takes them, and unpaced the
        # normal subscriber too would lose some at the PUB high-water mark on
        # a busy machine.  The lazy one still falls 1000 behind within a second.
        push_stream(d, "flood", messages, pace_s=0.0025)
        pushed_s = time.monotonic() - began
        spectra = (messages * N * 4 - N) // (N // 2) + 1
        c = wait_for(lambda: (c := d.channel_status("flood")) and c["messages"] == messages and
                     c, "every message taken", timeout=180)
        assert c["spectra"] == spectra and c["seq_gaps"] == 0
        wait_for(lambda: len(r.seqs) >= spectra, f"{spectra} spectra at the normal subscriber",
                 timeout=180)
        # The normal subscriber: every spectrum, in order, none missing.
        assert r.seqs == list(range(spectra))
        # The lazy one: far fewer, with holes (dropped at the PUB high-water mark).
        got = []
        while lazy.poll(200):
            f = lazy.recv_multipart()
            if f[0] == b"spectrum/flood":
                got.append(json.loads(f[1])["seq"])
        assert len(got) < spectra, "the subscriber that never reads lost nothing?"
        assert got == sorted(got)
        st = check_accounting(d)
        assert st["publish"]["send_errors"] == 0
        print(f"\n{messages} messages pushed in {pushed_s:.2f} s; normal subscriber "
              f"{len(r.seqs)}/{spectra} spectra, the one that never read {len(got)}")
    finally:
        r.stop.set()
        r.join(5)
        lazy.close()
    check_unaffected(d)


def test_subscribers_connect_vanish_and_reconnect(daemon):
    d = daemon
    stop = threading.Event()
    pushed = []

    def produce():
        s = d.ctx.socket(zmq.PUSH)
        s.setsockopt(zmq.LINGER, 2000)
        s.connect(d.endpoint("ingest"))
        x = tone(FS, [512.0], [0.5], N).astype("<f4").tobytes()
        while not stop.is_set():
            s.send_multipart([json.dumps({"channel": "steady", "fs": FS, "format": "f32le",
                                          "seq": len(pushed)}).encode(), x])
            pushed.append(1)
            time.sleep(0.005)
        s.close()

    t = threading.Thread(target=produce, daemon=True)
    t.start()
    try:
        last = -1
        for cycle in range(30):
            s = d.ctx.socket(zmq.SUB)
            s.setsockopt(zmq.LINGER, 0)
            s.setsockopt(zmq.SUBSCRIBE, b"spectrum/steady")
            s.connect(d.endpoint("publish"))
            if cycle % 3 == 0:           # one that reads until it sees a spectrum
                assert s.poll(int(WAIT_S * 1000)), f"cycle {cycle}: no spectrum"
                h = json.loads(s.recv_multipart()[1])
                assert h["seq"] > last   # seq runs on across the subscribers
                last = h["seq"]
            s.close()                    # the others vanish at once
        st = check_accounting(d)
        assert st["publish"]["send_errors"] == 0
        # A normal subscriber reading afterwards sees a contiguous stream.
        r = Reader(d.ctx, d.endpoint("publish"), "steady")
        r.start()
        wait_for(lambda: len(r.seqs) >= 50, "50 spectra after the churn")
        r.stop.set()
        r.join(5)
        assert r.seqs == list(range(r.seqs[0], r.seqs[0] + len(r.seqs)))
    finally:
        stop.set()
        t.join(5)
    check_unaffected(d)


def test_clients_that_vanish_after_a_request_leave_nothing_behind(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS, env=no_quarantine_env())
    try:
        vanished_clients(d)
    finally:
        check_clean_exit(d)


def vanished_clients(d):

    def vanish(count):
        # LINGER: close() returns at once, libzmq hands the request over and
        # the peer is gone before the reply comes back.
        for _ in range(count):
            s = d.ctx.socket(zmq.DEALER)
            s.setsockopt(zmq.LINGER, 2000)
            s.connect(d.endpoint("query"))
            s.send(json.dumps({"cmd": "history", "channel": "hist", "count": 4}).encode())
            s.close()

    def rounds(count):
        """count rounds of 500 vanishing clients; the RSS after each."""
        out = []
        for _ in range(count):
            n = d.status()["query"]["requests"]
            vanish(500)
            wait_for(lambda: d.status()["query"]["requests"] >= n + 500,
                     "the vanished clients' requests", timeout=60, step=0.2)
            time.sleep(0.3)              # the vanished peers' pipes torn down
            out.append(rss_kib(d.proc.pid))
        return out

    # Replies of about 8 KiB each: 4 spectra of 129 lines with their headers.
    d.push({"channel": "hist", "fs": FS, "format": "f32le"},
           tone(FS, [512.0], [0.5], 8 * N).astype("<f4").tobytes())
    wait_for(lambda: (c := d.channel_status("hist")) and c["spectra"] >= 4, "4 spectra")
    before = d.status()["query"]
    warm = rounds(8)       # allocator pools, libzmq's caches: flat after about 2500
    after = rounds(6)
    q = d.status()["query"]
    print(f"\nRSS (KiB) per 500 vanished clients: warm-up {warm}, then {after}; "
          f"replies_dropped {q['replies_dropped']}")
    # Nothing kept per client: over 3000 more clients the typical (median) RSS
    # stays less than 4 MiB over the warm-up's highest (one leaked reply each
    # would put it about 12 MiB over, and the last round 24 MiB).  The median,
    # not the highest: glibc's arenas (libzmq's threads) swing single rounds by
    # several MiB either way, which failed the highest about one run in six.
    # Under ASan its allocator swings by 10 MiB and more: LeakSanitizer (at
    # exit, check_clean_exit) is the leak check there.
    slack = 16384 if is_asan(d.proc.pid) else 0
    assert statistics.median(after) - max(warm) < 4096 + slack, (warm, after)
    assert q["requests"] >= before["requests"] + 7000 and q["errors"] == before["errors"]
    check_unaffected(d)


def test_kill_9_and_restart_from_the_same_config(tmp_path):
    extra = "[source bench]\ntype = file\npath = missing.wav\n[channel cfg]\nsource = bench\n" \
            "index = 0\n"
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=extra)
    try:
        check_unaffected(d, channel="before")
        d.proc.send_signal(signal.SIGKILL)
        assert d.proc.wait(WAIT_S) == -signal.SIGKILL
        d.close()
        log2 = tmp_path / "vibd2.log"
        d2 = Daemon.__new__(Daemon)          # the same config file and ports
        d2.__dict__.update(d.__dict__)
        d2.ctx, d2._sub, d2._push, d2.log = zmq.Context(), None, None, log2
        d2.proc = subprocess.Popen([VIBD, "-c", str(d.conf)], cwd=tmp_path,
                                   stdout=subprocess.DEVNULL, stderr=open(log2, "w"))
        d = d2
        st = wait_for(lambda: d.proc.poll() is not None or d.try_status(), "vibd to answer again")
        assert d.proc.poll() is None, d.stderr()
        assert st["endpoints"]["query"] == d.endpoint("query")
        assert {c["name"] for c in st["channels"]} == {"cfg"}    # a fresh start
        check_unaffected(d, channel="after")
    finally:
        check_clean_exit(d)


def candump_lines(ids, seconds, fs=2048.0):
    """A candump log: per id, frames of counter + 3 int16 of a tone, fs each."""
    lines = []
    frames = int(seconds * fs / 3)
    for k in range(frames):
        for j, cid in enumerate(ids):
            x = np.round(8000 * np.sin(2 * np.pi * (200.0 + 100 * j) * (3 * k + np.arange(3))
                                       / fs)).astype("<i2")
            ns = 1700000000 * 10**9 + round(3 * k / fs * 1e9) + j * 1000
            lines.append(f"({ns // 10**9}.{ns % 10**9 // 1000:06d}) can0 {cid:03X}#"
                         f"{k % 256:02X}{x.tobytes().hex().upper()}")
    return lines


def can_channel(name, cid, n=None):
    return (f"[channel {name}]\nsource = rec\ncan_id = {hex(cid)}\nlayout = packed\n"
            f"format = i16le\nsamples = 3\noffset = 1\nseq_byte = 0\nfs = 2048\n"
            f"scale = 0.0001\nunit = g\n" + (f"n = {n}\n" if n else ""))


def test_sighup_adds_removes_and_changes_channels_while_data_flow(tmp_path):
    log = tmp_path / "bus.log"
    log.write_text("\n".join(candump_lines([0x181, 0x182, 0x183], 2.0)) + "\n")
    src = f"[source rec]\ntype = candump\npath = {log}\npace = 4\nloop = true\n"
    d = Daemon(tmp_path, analysis=ANALYSIS,
               extra=src + can_channel("keep", 0x181) + can_channel("change", 0x182) +
               can_channel("drop", 0x183))
    try:
        for name in ("keep", "change", "drop"):
            wait_for(lambda: d.channel_status(name)["spectra"] >= 2, f"spectra of {name}")
        d.push({"channel": "live", "fs": FS, "format": "f32le"}, bytes(4 * 300))
        before = check_accounting(d)
        d.write_config(extra=src + can_channel("keep", 0x181) + can_channel("change", 0x182, 512)
                       + can_channel("added", 0x183))
        d.signal(signal.SIGHUP)
        st = wait_for(lambda: (s := d.status())["config"]["reloads"] == 1 and s, "the reload")
        names = {c["name"]: c for c in st["channels"]}
        assert "drop" not in names and "added" in names
        assert names["change"]["restarts"] == 1 and names["keep"]["restarts"] == 0
        rec = next(s for s in st["sources"] if s["name"] == "rec")
        rec0 = next(s for s in before["sources"] if s["name"] == "rec")
        # Counted on across the reload (the source is made anew).
        assert rec["accounting"]["samples_in"] >= rec0["accounting"]["samples_in"]
        check_accounting(st)
        for name in ("keep", "change", "added"):
            base = names[name]["spectra"]
            wait_for(lambda: d.channel_status(name)["spectra"] >= base + 2,
                     f"new spectra of {name}", timeout=20)
        rep, fr = d.query({"cmd": "spectrum", "channel": "change"})
        assert rep["ok"] and json.loads(fr[0])["n"] == 512
        assert d.channel_status("live")["samples_in"] == 300     # ingest channels kept
        st = check_accounting(d)
        acc = next(s for s in st["sources"] if s["name"] == "rec")["accounting"]
        assert acc["samples_in"] > rec0["accounting"]["samples_in"]
        assert acc["dropped"]["removed"] >= 0 and acc["channels"] == 3
    finally:
        check_clean_exit(d)


@pytest.mark.parametrize("fault", ["deleted", "replaced", "cut_short"])
def test_file_changed_during_replay(tmp_path, fault):
    rec = tmp_path / "recordings"
    rec.mkdir()
    fs, seconds = 8192, 4.0
    x = tone(fs, [512.0], [0.5], int(fs * seconds)).astype("<f4")
    wav = rec / "run.wav"
    write_wav(wav, x, fs)
    extra = "[source bench]\ntype = file\npath = recordings/run.wav\npace = 4\n" \
            "[channel cfg]\nsource = bench\nindex = 0\n"
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=extra)
    try:
        rep, _ = d.query({"cmd": "replay", "path": "run.wav", "pace": 4,
                          "channels": {"0": "rep"}})
        assert rep["ok"], rep
        wait_for(lambda: d.channel_status("rep")["spectra"] >= 2, "the replay under way")
        if fault == "deleted":
            wav.unlink()
        elif fault == "replaced":
            other = rec / "other.wav"
            write_wav(other, tone(fs, [1024.0], [0.1], fs).astype("<f4"), fs)
            os.replace(other, wav)
        else:
            with open(wav, "r+b") as f:          # the same file, cut in place
                f.truncate(os.path.getsize(wav) // 2)

        def states():
            ss = {s["name"]: s for s in d.status()["sources"]}
            return ss if all(ss[n]["state"] != "running" for n in ("bench", "replay-1")) else None

        ss = wait_for(states, "both plays to end", timeout=20)
        for name, ch in (("bench", "cfg"), ("replay-1", "rep")):
            s = ss[name]
            if fault == "cut_short":
                # The open file ends early: an error naming it, the samples up
                # to there analysed.
                assert s["state"] == "error" and "truncated" in s["last_error"], s
                assert "run.wav" in s["last_error"]
                assert 0 < s["frames_played"] < int(fs * seconds)
            else:
                # The open file is the old one: played to its end, unchanged.
                assert s["state"] == "done" and s["last_error"] is None, s
                assert s["frames_played"] == int(fs * seconds)
            c = d.channel_status(ch)
            assert c["samples_in"] == s["frames_played"]
            h = json.loads(d.query({"cmd": "history", "channel": ch, "count": 1})[1][0])
            assert abs(h["peaks"][0]["freq_hz"] - 512.0) <= h["df"] / 2
        check_accounting(d)
        check_unaffected(d)
    finally:
        check_clean_exit(d)
