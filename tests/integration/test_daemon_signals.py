"""vibd's manners: SIGTERM/SIGINT stop it with exit 0; SIGHUP re-reads the
config (unchanged channels keep their averages, changed ones restart, removed
ones go, a broken file is refused and the old config runs on); systemd's
READY/RELOADING/STOPPING datagrams reach $NOTIFY_SOCKET."""
import signal
import socket
import time

import pytest

from daemon_harness import SANITIZER_MARKS, Daemon, check_clean_exit, tone, wait_for


def check_clean_exit_after_stop(d):
    d.close()
    for mark in SANITIZER_MARKS:
        assert mark not in d.stderr(), d.stderr()[-5000:]

FS = 4096.0
N = 256
ANALYSIS = f"n = {N}\noverlap = 0\nscaling = amplitude\naverage = linear:4\n"
BLOCK = tone(FS, [512.0], [1.0], N).astype("<f4").tobytes()
SRC = "[source bench]\ntype = file\npath = x.wav\n"
CHA = "[channel keep_me]\nsource = bench\nindex = 0\n"
CHB = "[channel drop_me]\nsource = bench\nindex = 1\n"


def push_blocks(d, count, channel="live"):
    for _ in range(count):
        d.push({"channel": channel, "fs": FS, "format": "f32le"}, BLOCK)


def reloaded(d, key, value):
    return wait_for(lambda: (st := d.status())["config"][key] == value and st,
                    f"config.{key} == {value}")


@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT])
def test_stop_signals_exit_zero(tmp_path, sig):
    d = Daemon(tmp_path, analysis=ANALYSIS)
    push_blocks(d, 2)
    wait_for(lambda: d.channel_status("live"), "channel live")
    d.signal(sig)
    assert d.proc.wait(10) == 0
    assert "stopping" in d.stderr()
    check_clean_exit_after_stop(d)


def test_sighup_unchanged_config_keeps_averages(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=SRC + CHA)
    try:
        push_blocks(d, 2)
        wait_for(lambda: (c := d.channel_status("live")) and c["blocks"] == 2, "two blocks")
        d.signal(signal.SIGHUP)
        reloaded(d, "reloads", 1)
        push_blocks(d, 2)     # the average of 4 completes across the reload
        c = wait_for(lambda: (c := d.channel_status("live")) and c["spectra"] == 1 and c,
                     "a spectrum across the reload")
        assert c["restarts"] == 0 and c["blocks"] == 4
        assert "reloaded" in d.stderr()
    finally:
        check_clean_exit(d)


def test_sighup_changed_config(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=SRC + CHA + CHB)
    try:
        push_blocks(d, 2)
        d.push({"channel": "live", "fs": FS, "format": "f32le"}, BLOCK[:N * 2])  # half a block
        wait_for(lambda: (c := d.channel_status("live")) and c["samples_in"] == 2 * N + N // 2,
                 "two and a half blocks")
        d.write_config(analysis=ANALYSIS.replace("linear:4", "linear:2"),
                       extra=SRC + CHA.replace("index = 0", "index = 0\nunit = g") +
                       "[channel new_one]\nsource = bench\nindex = 2\n")
        d.signal(signal.SIGHUP)
        st = reloaded(d, "reloads", 1)
        names = {c["name"]: c for c in st["channels"]}
        assert "drop_me" not in names and "new_one" in names
        assert names["keep_me"]["unit"] == "g" and names["keep_me"]["restarts"] == 1
        live = names["live"]
        assert live["restarts"] == 1 and "[analysis] defaults changed" in live["last_restart"]
        assert live["dropped"]["restart"] == N // 2   # waiting for their block
        assert live["samples_in"] == live["samples_analysed"] + live["samples_pending"] + \
            sum(live["dropped"].values())
        d.subscriber()
        push_blocks(d, 2)      # the new average of 2
        h, _ = d.next_spectrum("live")
        assert h["average"]["spec"] == "linear:2" and h["average"]["count"] == 2
    finally:
        check_clean_exit(d)


def test_sighup_broken_config_keeps_the_old_one(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=SRC + CHA)
    try:
        push_blocks(d, 2)
        wait_for(lambda: (c := d.channel_status("live")) and c["blocks"] == 2, "two blocks")
        d.write_config(analysis=ANALYSIS + "overlap = 1.5\n")   # duplicate key, bad value
        d.signal(signal.SIGHUP)
        st = reloaded(d, "reload_failures", 1)
        assert st["config"]["reloads"] == 0
        assert "1 problem in the new configuration, the first: " in st["config"]["last_reload_error"]
        assert "previous configuration runs on" in st["config"]["last_reload_error"]
        assert "vibd.conf:" in d.stderr() and "overlap" in d.stderr()
        push_blocks(d, 2)     # the old settings run on: the average of 4 completes
        c = wait_for(lambda: (c := d.channel_status("live")) and c["spectra"] == 1 and c,
                     "a spectrum with the old settings")
        assert c["restarts"] == 0
        # A good file again clears the error.
        d.write_config()
        d.signal(signal.SIGHUP)
        st = reloaded(d, "reloads", 1)
        assert st["config"]["last_reload_error"] is None
    finally:
        check_clean_exit(d)


def test_sighup_endpoint_change_is_not_applied(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS)
    try:
        text = d.conf.read_text().replace(f":{d.ports[2]}", ":1")
        d.write_config(text=text)
        d.signal(signal.SIGHUP)
        st = reloaded(d, "reloads", 1)
        assert "[daemon] ingest = tcp://127.0.0.1:1: not applied on reload" in \
            st["config"]["reload_note"]
        assert st["endpoints"]["ingest"] == d.endpoint("ingest")
        push_blocks(d, 4)     # ingest still where it was
        wait_for(lambda: (c := d.channel_status("live")) and c["spectra"] == 1, "a spectrum")
    finally:
        check_clean_exit(d)


def test_systemd_notify(tmp_path):
    name = f"@vibd-test-{time.monotonic_ns()}"
    sock = socket.socket(socket.AF_UNIX, socket.SOCK_DGRAM)
    sock.bind("\0" + name[1:])
    sock.settimeout(10)
    try:
        d = Daemon(tmp_path, analysis=ANALYSIS, env={"NOTIFY_SOCKET": name})
        try:
            assert sock.recv(256) == b"READY=1"
            d.signal(signal.SIGHUP)
            assert sock.recv(256) == b"RELOADING=1"
            assert sock.recv(256) == b"READY=1"
        finally:
            check_clean_exit(d)
        assert sock.recv(256) == b"STOPPING=1"
    finally:
        sock.close()
