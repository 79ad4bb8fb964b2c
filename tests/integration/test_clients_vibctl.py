"""vibsend and vibctl against the real vibd: a sox-made WAV streamed in,
its tones found by `vibctl spectrum`, history/list/status in every format,
`watch --count`, and the exit codes (1 error reply, 2 no daemon).
Expected tones and amplitudes come from sox's parameters and the WAV's own
samples (read with Python's wave module), not from the clients."""
import json
import os
import re
import shutil
import subprocess
import threading
import time
import wave

import numpy as np
import pytest

import clients_daemon
from clients_daemon import VIBCTL, VIBSEND, free_ports, vibd_client

FS = 25600
TONES = (1000.0, 2500.0)
DF = FS / 4096


@pytest.fixture
def daemon(tmp_path):
    d = clients_daemon.start(tmp_path)
    yield d
    d.stop()


@pytest.fixture
def wav(tmp_path):
    if not shutil.which("sox"):
        pytest.fail("sox not installed (scripts/deps.sh test installs it)")
    path = tmp_path / "t.wav"
    subprocess.run(["sox", "-n", "-r", str(FS), "-c", "2", "-b", "16", str(path), "synth", "2",
                    "sine", str(TONES[0]), "sine", str(TONES[1])], check=True)
    with wave.open(str(path)) as w:
        x = np.frombuffer(w.readframes(w.getnframes()), "<i2").reshape(-1, 2) / 32768.0
    return path, np.abs(x).max(axis=0)     # a pure tone's amplitude is its peak sample


def need_vibsend():
    if not os.access(VIBSEND, os.X_OK):
        pytest.skip(f"{VIBSEND} not built (the Makefile does not build vibsend yet)")


def streamed(daemon, wav):
    """Sends the WAV as channels a, b and waits until both have a full average."""
    need_vibsend()
    r = daemon.vibsend("--pace", "max", "--names", "a,b", "--unit", "g", str(wav[0]))
    assert r.returncode == 0, r.stderr

    def done():
        chans = {c["name"]: c for c in daemon.client.list()}
        return chans if all(chans.get(n, {}).get("spectra", 0) >= 3 for n in "ab") else None
    return daemon.wait_for("spectra of a and b", done)


def test_spectrum_shows_the_tones(daemon, wav):
    streamed(daemon, wav)
    for ch, tone, amp in zip("ab", TONES, wav[1]):
        r = daemon.vibctl("-e", daemon.query, "spectrum", ch, "--format", "json")
        assert r.returncode == 0, r.stderr
        s = json.loads(r.stdout)
        assert s["channel"] == ch and s["unit"] == "g" and s["fs"] == FS
        assert abs(s["peaks"][0]["freq_hz"] - tone) <= DF / 2
        assert s["peaks"][0]["value"] == pytest.approx(amp, rel=1e-3)
        values = np.array(s["values"], dtype=float)
        assert len(values) == s["lines"] == 2049
        assert abs(np.argmax(values) * s["df"] - tone) <= DF / 2

        r = daemon.vibctl("spectrum", ch, "-e", daemon.query, "--format", "csv")
        assert r.returncode == 0, r.stderr
        rows = r.stdout.splitlines()
        assert rows[0] == f"freq_hz,{ch}#{s['seq']}"
        table = np.array([[float(v) for v in row.split(",")] for row in rows[1:]])
        assert table.shape == (2049, 2)
        assert abs(table[np.argmax(table[:, 1]), 0] - tone) <= DF / 2

        r = daemon.vibctl("-e", daemon.query, "spectrum", ch)     # table by default
        assert r.returncode == 0, r.stderr
        assert re.search(rf"^ +{tone:.4f} Hz  0\.70\d+ g$", r.stdout, re.M), r.stdout
        assert "scaling    amplitude in g (samples in g)" in r.stdout


def test_history_in_every_format(daemon, wav):
    streamed(daemon, wav)
    r = daemon.vibctl("-e", daemon.query, "history", "a", "-n", "3", "--format", "json")
    assert r.returncode == 0, r.stderr
    hist = json.loads(r.stdout)
    assert [h["channel"] for h in hist] == ["a"] * 3
    seqs = [h["seq"] for h in hist]
    assert seqs == list(range(seqs[0], seqs[0] + 3))       # oldest first, consecutive
    assert all(len(h["values"]) == 2049 for h in hist)

    r = daemon.vibctl("-e", daemon.query, "history", "a", "-n", "3", "--format", "csv")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0] == "freq_hz," + ",".join(f"a#{s}" for s in seqs)
    assert len(lines) == 2050

    r = daemon.vibctl("-e", daemon.query, "history", "b", "-n", "2")
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert len(lines) == 2
    for line in lines:
        assert re.search(r"  b #\d+  2500\.00 Hz 0\.70\d* g .*\[-\]$", line), line


def test_list_and_status_in_every_format(daemon, wav):
    streamed(daemon, wav)
    r = daemon.vibctl("--format", "json", "-e", daemon.query, "list")
    assert r.returncode == 0, r.stderr
    chans = {c["name"]: c for c in json.loads(r.stdout)["channels"]}
    assert set(chans) == {"a", "b"}
    assert all(c["fs"] == FS and c["unit"] == "g" for c in chans.values())

    r = daemon.vibctl("-e", daemon.query, "list", "--format", "csv")
    assert r.returncode == 0, r.stderr
    rows = [line.split(",") for line in r.stdout.splitlines()]
    head = rows[0]
    assert "name" in head and "fs" in head and "unit" in head
    got = {row[head.index("name")]: row for row in rows[1:]}
    assert set(got) == {"a", "b"}
    assert float(got["a"][head.index("fs")]) == FS and got["b"][head.index("unit")] == "g"

    r = daemon.vibctl("-e", daemon.query, "list")
    assert r.returncode == 0, r.stderr
    assert len(r.stdout.splitlines()) == 3 and r.stdout.split()[0] == "name"

    r = daemon.vibctl("-e", daemon.query, "status", "--format", "json")
    assert r.returncode == 0, r.stderr
    st = json.loads(r.stdout)
    assert "ok" not in st and {c["name"] for c in st["channels"]} == {"a", "b"}

    r = daemon.vibctl("-e", daemon.query, "status", "--format", "csv")
    assert r.returncode == 0, r.stderr
    pairs = dict(line.split(",", 1) for line in r.stdout.splitlines())
    assert pairs["key"] == "value"
    assert {pairs["channels[0].name"], pairs["channels[1].name"]} == {"a", "b"}
    assert pairs["endpoints.query"] == daemon.query


def test_watch_count_prints_one_line_per_spectrum(daemon, wav):
    need_vibsend()
    watch = subprocess.Popen([VIBCTL, "watch", "--publish", daemon.publish, "--count", "2",
                              "--timeout", "5000"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    # A subscription takes effect a little after connecting (the slow joiner):
    # wait for it to see the once-a-second status by streaming until watch ends.
    deadline = time.monotonic() + 30
    while watch.poll() is None and time.monotonic() < deadline:
        daemon.vibsend("--pace", "4", "--names", "a,b", "--unit", "g", str(wav[0]))
    if watch.poll() is None:
        watch.kill()
    out, err = watch.communicate(timeout=10)
    assert watch.returncode == 0, err
    lines = out.splitlines()
    assert len(lines) == 2, out
    for line in lines:
        m = re.search(r"  ([ab]) #\d+  (\d+\.\d\d) Hz 0\.70\d* g .*\[-\]$", line)
        assert m, line
        assert float(m.group(2)) == TONES["ab".index(m.group(1))]


def test_watch_json_one_channel(daemon, wav):
    need_vibsend()
    watch = subprocess.Popen([VIBCTL, "watch", "b", "--publish", daemon.publish, "--count", "1",
                              "--format", "json"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    deadline = time.monotonic() + 30
    while watch.poll() is None and time.monotonic() < deadline:
        daemon.vibsend("--pace", "4", "--names", "a,b", "--unit", "g", str(wav[0]))
    if watch.poll() is None:
        watch.kill()
    out, err = watch.communicate(timeout=10)
    assert watch.returncode == 0, err
    h = json.loads(out)
    assert h["type"] == "spectrum" and h["channel"] == "b"
    assert abs(h["peaks"][0]["freq_hz"] - TONES[1]) <= DF / 2


def test_no_daemon_is_exit_2_naming_the_endpoint():
    (port,) = free_ports(1)
    ep = f"tcp://127.0.0.1:{port}"
    for args in (["list"], ["status"], ["spectrum", "a"], ["history", "a", "-n", "2"],
                 ["reset", "a"], ["replay", "x.wav"]):
        r = subprocess.run([VIBCTL, "-e", ep, "--timeout", "300", *args], capture_output=True,
                           text=True, timeout=20)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stdout == ""
        assert r.stderr == f"vibctl {args[0]}: no reply from {ep} within 300 ms " \
                           f"(is vibd running there?)\n"
    r = subprocess.run([VIBCTL, "watch", "--publish", ep, "--timeout", "300"],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2
    assert f"nothing published at {ep} within 300 ms" in r.stderr


def test_vibsend_without_daemon_is_exit_2(wav):
    need_vibsend()
    (port,) = free_ports(1)
    ep = f"tcp://127.0.0.1:{port}"
    r = subprocess.run([VIBSEND, "-e", ep, "--timeout", "300", "--pace", "max", str(wav[0])],
                       capture_output=True, text=True, timeout=20)
    assert r.returncode == 2
    assert r.stderr == f"vibsend: {ep}: no daemon took message 0 within 300 ms " \
                       f"(is vibd running there?)\n"


def test_error_replies_are_exit_1(daemon, wav):
    streamed(daemon, wav)
    cases = {("spectrum", "nope"): "spectrum: unknown channel 'nope'",
             ("history", "nope"): "history: unknown channel 'nope'",
             ("reset", "nope"): "reset: unknown channel 'nope'"}
    for args, text in cases.items():
        r = daemon.vibctl("-e", daemon.query, *args)
        assert r.returncode == 1, r.stderr
        assert r.stderr == f"vibctl {args[0]}: {text}\n"
    r = daemon.vibctl("-e", daemon.query, "replay", "../outside.wav", "--pace", "max")
    assert r.returncode == 1
    assert r.stderr.startswith("vibctl replay: ") and ".." in r.stderr
    r = daemon.vibctl("-e", daemon.query, "reset", "a", "--format", "json")
    assert r.returncode == 0, r.stderr
    assert json.loads(r.stdout) == {"channel": "a"}


def test_bad_command_lines_are_exit_2_and_never_sent(daemon):
    cases = [(["spectrum", "a/b"], "'/' is not allowed"),
             (["history", "a", "-n", "0"], "-n 0: outside 1..1024"),
             (["list", "--format", "xml"], "unknown format 'xml'"),
             (["status", "--timeout", "abc"], "--timeout 'abc'"),
             (["replay", "x.wav", "--pace", "fast"], "--pace 'fast'"),
             (["replay", "x.wav", "--channels", "0=a,0=b"], "index 0 given twice"),
             (["list", "--bogus"], "unknown option '--bogus'"),
             (["spectrum"], "no channel given")]
    before = daemon.client.status()["query"]["requests"]
    for args, text in cases:
        r = daemon.vibctl("-e", daemon.query, *args)
        assert r.returncode == 2, (args, r.stderr)
        assert r.stderr.startswith(f"vibctl {args[0]}: ") and text in r.stderr, r.stderr
    # The status query itself is the only request the daemon saw since.
    assert daemon.client.status()["query"]["requests"] == before + 1


def test_vibsend_bad_names_and_pace(daemon, wav):
    need_vibsend()
    for args, text in ((["--names", "a"], "1 names for 2 channels"),
                       (["--names", "a,b,c"], "more names than the 2 channels"),
                       (["--names", "a,b/c"], "'/' is not allowed"),
                       (["--pace", "0"], "--pace 0"),
                       (["--block", "0"], "--block 0")):
        r = daemon.vibsend(*args, str(wav[0]))
        assert r.returncode == 2, (args, r.stderr)
        assert text in r.stderr, r.stderr
    assert daemon.client.list() == []     # nothing was sent
