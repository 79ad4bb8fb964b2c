"""The candump and can sources in the real vibd.  candump: logs written
here in `candump -l` form (classic `#` frames with a counter byte and 3 int16
samples, FD `##` frames with a counter byte and 31 samples) replayed through
the CAN decoders: the tone comes out at the right frequency and amplitude
(scale applied) with the log's timestamps as t_start; a counter gap is
counted as dropped frames and its positions fitted over (no restart); malformed lines and a timestamp going backwards
are counted with their line number while the daemon runs on; pacing follows
the timestamps.  can: on a machine without that interface (or without CAN in
the kernel) the source sits in state retrying with a clear error and the rest
of the daemon runs on."""
import json
import time

import numpy as np
import pytest

from daemon_harness import Daemon, check_clean_exit, wait_for

FS = 8192.0
N = 1024
K = 2
AMP = 0.5                        # g
COUNTS = 16384                   # AMP in int16 counts
SCALE = AMP / COUNTS
F0 = 1000.0                      # bin 125 of df = 8 Hz
T0 = 1700000000                  # log time of the first frame (Unix s)
ANALYSIS = (f"n = {N}\nwindow = hann\noverlap = 0.5\nscaling = amplitude\n"
            f"average = linear:{K}\npeaks = 3\nfftw_check = 1\nhistory = 4\n")


def samples(count, f0=F0):
    return np.round(COUNTS * np.sin(2 * np.pi * f0 * np.arange(count) / FS)).astype("<i2")


def stamp(t_ns, digits):
    sec, ns = divmod(t_ns, 10**9)
    return f"({sec}.{ns:09d})" if digits == 9 else f"({sec}.{ns // 1000:06d})"


def log_lines(fd, frames, skip=(), digits=6, can_id="181", f0=F0):
    """candump -l lines: frame k holds counter k mod 256 and the next spf
    samples of the tone; frames in skip are left out (a counter gap)."""
    spf = 31 if fd else 3
    x = samples(frames * spf, f0)
    lines = []
    for k in range(frames):
        if k in skip:
            continue
        payload = bytes([k % 256]) + x[k * spf:(k + 1) * spf].tobytes()
        payload += bytes((64 if fd else 8) - len(payload))
        t_ns = T0 * 10**9 + round(k * spf / FS * 1e9)
        sep = "##1" if fd else "#"      # FD: flags nibble 1 = BRS
        lines.append(f"{stamp(t_ns, digits)} can0 {can_id}{sep}{payload.hex().upper()}")
    return lines


def channel_conf(name, source, fd, can_id="0x181"):
    spf = 31 if fd else 3
    return (f"[channel {name}]\nsource = {source}\ncan_id = {can_id}\nlayout = packed\n"
            f"format = i16le\nsamples = {spf}\noffset = 1\nseq_byte = 0\nfs = {FS}\n"
            f"scale = {SCALE!r}\nunit = g\n")


def source_conf(name, path, pace="max", loop=False):
    return f"[source {name}]\ntype = candump\npath = {path}\npace = {pace}\nloop = {str(loop).lower()}\n"


def source_status(d, name):
    return next(s for s in d.status()["sources"] if s["name"] == name)


def latest_spectrum(d, channel):
    rep, frames = d.query({"cmd": "spectrum", "channel": channel})
    if not rep.get("ok") or rep.get("count") != 1:
        return None
    return json.loads(frames[0]), np.frombuffer(frames[1], "<f4")


def check_tone(h, values, f0=F0):
    assert h["fs"] == FS and h["n"] == N and h["scaling"] == "amplitude"
    assert h["average"]["count"] == K and h["average"]["done"] is True
    assert len(values) == N // 2 + 1
    peak = h["peaks"][0]
    assert abs(peak["freq_hz"] - f0) < h["df"] / 2
    assert peak["value"] == pytest.approx(AMP, rel=1e-3)
    assert int(np.argmax(values)) == round(f0 / h["df"])


def start(tmp_path, extra):
    return Daemon(tmp_path, analysis=ANALYSIS, extra=extra)


@pytest.mark.parametrize("fd,digits", [(False, 6), (True, 9)], ids=["classic", "fd"])
def test_tone_through_the_decoder(tmp_path, fd, digits):
    frames = (N + (K - 1) * N // 2) // (31 if fd else 3) + 2      # one average and a bit
    log = tmp_path / "run.log"
    log.write_text("\n".join(log_lines(fd, frames, digits=digits)) + "\n")
    d = start(tmp_path, source_conf("rec", log) + channel_conf("hub", "rec", fd))
    try:
        st = wait_for(lambda: (s := source_status(d, "rec"))["state"] == "done" and s,
                      "the replay to finish")
        assert st["type"] == "candump" and st["last_error"] is None
        assert st["frames"] == frames and st["bad_lines"] == 0 and st["unmatched_frames"] == 0
        ch = st["channels"]["hub"]
        assert ch["frames"] == frames and ch["dropped_frames"] == 0 and ch["gaps"] == 0
        assert all(v == 0 for v in ch["rejected"].values()), ch
        h, values = wait_for(lambda: latest_spectrum(d, "hub"), "a spectrum of hub")
        check_tone(h, values)
        assert h["seq"] == 0
        assert h["t_start"] == pytest.approx(T0, abs=1e-6)          # the log's clock
        assert h["t_end"] == pytest.approx(T0 + (N + (K - 1) * N // 2) / FS, abs=1e-6)
        cs = d.channel_status("hub")
        assert cs["samples_in"] == frames * (31 if fd else 3) and cs["state"] == "running"
    finally:
        check_clean_exit(d)


def test_unit_of_a_can_channel(tmp_path):
    log = tmp_path / "run.log"
    log.write_text("\n".join(log_lines(False, 600)) + "\n")
    d = start(tmp_path, source_conf("rec", log) + channel_conf("hub", "rec", False))
    try:
        h, _ = wait_for(lambda: latest_spectrum(d, "hub"), "a spectrum of hub")
        assert h["channel_unit"] == "g" and h["unit"] == "g"
    finally:
        check_clean_exit(d)


def test_counter_gap_counted_and_fitted(tmp_path):
    frames = 1200
    log = tmp_path / "gap.log"
    log.write_text("\n".join(log_lines(False, frames, skip={20, 21})) + "\n")   # 2 frames lost
    d = start(tmp_path, source_conf("rec", log) + channel_conf("hub", "rec", False))
    try:
        st = wait_for(lambda: (s := source_status(d, "rec"))["state"] == "done" and s,
                      "the replay to finish")
        ch = st["channels"]["hub"]
        assert ch["gaps"] == 1 and ch["dropped_frames"] == 2 and ch["missing_samples"] == 6
        assert ch["frames"] == frames - 2
        # Nothing discarded, no restart: the 6 positions are a gap in the stream.
        assert ch["dropped"]["gap"] == 0 and ch["gap_positions"] == 6
        cs = d.channel_status("hub")
        assert cs["dropped"]["restart"] == 0 and cs["restarts"] == 0
        assert "counter gap" in cs["last_error"]
        assert cs["gap_samples"] == 6 and cs["gaps"] == 1 and cs["blocks_gapped"] == 1
        assert cs["samples_in"] == (frames - 2) * 3
        assert cs["samples_analysed"] + cs["samples_pending"] == cs["samples_in"]
        # Neither stitched nor zero-filled: the first block holds the gap at its
        # true place (positions 60..65) and is fitted by least squares; the
        # stream's time runs on over it.
        wait_for(lambda: latest_spectrum(d, "hub"), "a spectrum of hub")
        rep, fr = d.query({"cmd": "history", "channel": "hub", "count": 4})
        h, values = json.loads(fr[0]), np.frombuffer(fr[1], "<f4")
        assert h["seq"] == 0
        check_tone(h, values)
        assert h["t_start"] == pytest.approx(T0, abs=1e-6)
        assert h["t_end"] == pytest.approx(T0 + (N + (K - 1) * N // 2) / FS, abs=1e-6)
        g = h["diagnostics"]["gaps"]
        assert g["method"] == "ls" and g["missing_samples"] == 6 and g["blocks_ls"] == 1
        assert g["missing"] == pytest.approx(6 / (K * N))
    finally:
        check_clean_exit(d)


def test_malformed_lines_counted_daemon_up(tmp_path):
    good = log_lines(False, 600)
    bad = ["(1700000000.12345) can0 181#0011",           # 5-digit fraction
           "garbage without a timestamp",
           "(1700000000.100000) can0 181#11G2",          # non-hex
           "x" * 5000]                                    # over-long line
    lines = good[:10] + bad[:2] + good[10:20] + ["# a comment", ""] + [bad[2]] + good[20:30] \
        + [bad[3]] + good[30:40]
    back = "(1699999999.000000) can0 7FF#00"               # timestamp going backwards
    lines += [back] + good[40:]
    log = tmp_path / "bad.log"
    log.write_bytes(("\n".join(lines) + "\n").encode())
    last_bad_line = lines.index(back) + 1
    extra = source_conf("rec", log) + channel_conf("hub", "rec", False) + \
        source_conf("other", tmp_path / "missing.log")
    d = start(tmp_path, extra)
    try:
        st = wait_for(lambda: (s := source_status(d, "rec"))["state"] == "done" and s,
                      "the replay to finish")
        assert st["bad_lines"] == 4 and st["timestamps_backwards"] == 1
        assert st["frames"] == 601 and st["unmatched_frames"] == 1    # 7FF: no mapping
        assert st["errors"] == 5
        assert st["last_error"].startswith(f"[source rec] {log} line {last_bad_line}: ")
        assert "goes back" in st["last_error"]
        assert st["channels"]["hub"]["frames"] == 600
        h, values = wait_for(lambda: latest_spectrum(d, "hub"), "a spectrum of hub")
        check_tone(h, values)
        other = source_status(d, "other")
        assert other["state"] == "error" and "missing.log" in other["last_error"]
        assert "cannot open" in other["last_error"]
    finally:
        check_clean_exit(d)


def test_paced_by_the_timestamps(tmp_path):
    # 0.6 s of log at pace 2: at least 0.3 s of wall time (a lower bound
    # only: the loop may be later, never earlier).
    frames = int(0.6 * FS / 3) + 1
    log = tmp_path / "paced.log"
    log.write_text("\n".join(log_lines(False, frames)) + "\n")
    began = time.monotonic()
    d = start(tmp_path, source_conf("rec", log, pace="2") + channel_conf("hub", "rec", False))
    try:
        wait_for(lambda: source_status(d, "rec")["state"] == "done", "the replay to finish")
        took = time.monotonic() - began
        assert took >= (frames - 1) * 3 / FS / 2
        st = source_status(d, "rec")
        assert st["pace"] == 2.0 and st["frames"] == frames
    finally:
        check_clean_exit(d)


def test_loop_publishes_on_pub(tmp_path):
    # 1000 x 31 samples: a whole number of periods of 1024 Hz, so the wrap is
    # seamless for the tone; the counter jumps from 231 to 0 there.
    log = tmp_path / "loop.log"
    log.write_text("\n".join(log_lines(True, 1000, f0=1024.0)) + "\n")
    d = start(tmp_path, source_conf("rec", log, pace="max", loop=True)
              + channel_conf("hub", "rec", True))
    try:
        d.subscriber()
        h, values = d.next_spectrum("hub")
        check_tone(h, values, f0=1024.0)
        st = wait_for(lambda: (s := source_status(d, "rec"))["loops"] >= 2 and s, "two loops")
        assert st["state"] == "running" and st["loops"] >= 1
        # A new pass forgets the counter: no gap at the wrap of the log.
        assert st["channels"]["hub"]["gaps"] == 0
    finally:
        check_clean_exit(d)


def test_can_source_without_interface_retries_daemon_runs_on(tmp_path):
    log = tmp_path / "run.log"
    log.write_text("\n".join(log_lines(False, 600)) + "\n")
    extra = ("[source bus]\ntype = can\ninterface = vibdnocan0\nfd = true\n"
             + channel_conf("wheel", "bus", True, can_id="0x182")
             + source_conf("rec", log) + channel_conf("hub", "rec", False))
    d = start(tmp_path, extra)
    try:
        st = wait_for(lambda: (s := source_status(d, "bus"))["last_error"] and s,
                      "the can source to report its error")
        assert st["type"] == "can" and st["state"] == "retrying"
        assert st["interface"] == "vibdnocan0" and st["fd"] is True
        assert st["open_failures"] >= 1 and st["opens"] == 0
        assert st["last_error"].startswith("[source bus] interface vibdnocan0: ")
        # No CAN in this kernel: socket() fails; with CAN: no such interface.
        assert ("no SocketCAN" in st["last_error"]) or ("no such interface" in st["last_error"])
        # The rest runs on: the candump channel is analysed, queries answered.
        h, values = wait_for(lambda: latest_spectrum(d, "hub"), "a spectrum of hub")
        check_tone(h, values)
        assert d.channel_status("wheel")["samples_in"] == 0
        wait_for(lambda: source_status(d, "bus")["open_failures"] >= 2, "a second attempt")
        assert source_status(d, "bus")["state"] == "retrying"
    finally:
        check_clean_exit(d)
