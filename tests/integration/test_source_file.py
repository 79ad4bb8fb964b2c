"""The file source and the replay query against the real vibd: sox-made WAVs
of known tones played at max speed, realtime and a factor, looped; the
published spectra checked for their peaks and against `vibctl analyze` of
exactly the same samples; replay through vibctl and a raw query, its limits
and refusals; broken and missing files leave the daemon up with the error
in status."""
import json
import os
import shutil
import subprocess
import wave

import numpy as np
import pytest

from daemon_harness import VIBCTL, Daemon, check_clean_exit, vibctl_analyze, wait_for

FS = 25600
N = 4096
HOP = N // 2
DF = FS / N                       # 6.25 Hz: both tones sit on a line
TONES = (1000.0, 2500.0)          # Hz, channel 0 and channel 1
AMP = 0.5                         # sox "vol 0.5": half of full scale
K = 4                             # linear:K
FRAMES = 3 * FS

pytestmark = pytest.mark.skipif(shutil.which("sox") is None, reason="sox is not installed")


def sox(*args):
    subprocess.run(["sox", *map(str, args)], check=True, capture_output=True, timeout=30)


def analysis(average):
    return (f"n = {N}\nwindow = hann\noverlap = 0.5\nscaling = amplitude\n"
            f"average = {average}\nhistory = 64\nfftw_check = 0\n")


def make_recordings(tmp_path):
    rec = tmp_path / "recordings"
    rec.mkdir()
    wav = rec / "t.wav"
    sox("-n", "-r", FS, "-c", 2, "-b", 16, wav, "synth", 3, "sine", TONES[0], "sine", TONES[1],
        "vol", AMP)
    with wave.open(str(wav)) as w:
        assert (w.getnchannels(), w.getframerate(), w.getnframes()) == (2, FS, FRAMES)
        x = np.frombuffer(w.readframes(FRAMES), "<i2").reshape(-1, 2) / 32768.0
    assert np.allclose(np.abs(x).max(axis=0), AMP, rtol=2e-3), np.abs(x).max(axis=0)
    # Exactly the samples of the first K blocks, and of the first block.
    sox(wav, rec / "k_blocks.wav", "trim", "0", f"{N + (K - 1) * HOP}s")
    sox(wav, rec / "one_block.wav", "trim", "0", f"{N}s")
    sox("-n", "-r", FS, "-c", 1, "-b", 16, rec / "short.wav", "synth", 0.2, "sine", TONES[0],
        "vol", AMP)
    data = wav.read_bytes()
    (rec / "truncated.wav").write_bytes(data[:len(data) // 2])   # header claims it all
    (tmp_path / "outside.wav").write_bytes(data)
    os.symlink(tmp_path / "outside.wav", rec / "escape.wav")
    os.symlink(wav, rec / "inside_link.wav")
    return rec


def source_status(d, name):
    return next((s for s in d.status()["sources"] if s["name"] == name), None)


def check_against_analyze(header, values, wav, channel, average):
    """values (the float32 payload) equal the offline analysis of wav's channel."""
    ref = next(doc for doc in vibctl_analyze(wav, "--n", str(N), "--window", "hann", "--overlap",
                                             "0.5", "--scaling", "amplitude", "--average",
                                             average)
               if doc["channel"] == channel)
    expect = np.asarray(ref["values"])
    assert header["lines"] == ref["lines"] == len(values) == N // 2 + 1
    assert header["df"] == ref["df"] and header["enbw_hz"] == pytest.approx(ref["enbw_hz"])
    err = np.max(np.abs(values.astype(np.float64) - expect)) / np.max(np.abs(expect))
    assert err <= 1e-6, f"payload differs from vibctl analyze by {err:.3g} (relative to the max)"


def check_peak(header, values, freq):
    top = max(header["peaks"], key=lambda p: p["value"])
    assert abs(top["freq_hz"] - freq) <= DF / 2, header["peaks"]
    assert top["value"] == pytest.approx(AMP, rel=0.01)
    assert np.argmax(values) == round(freq / DF)
    assert values.max() == pytest.approx(AMP, rel=0.01)


@pytest.fixture
def rec(tmp_path):
    return make_recordings(tmp_path)


def start(tmp_path, average="none", extra="", daemon_extra=""):
    return Daemon(tmp_path, analysis=analysis(average), extra=extra, daemon_extra=daemon_extra)


def test_replay_publishes_the_spectra_of_analyze(tmp_path, rec):
    d = start(tmp_path, average=f"linear:{K}")
    try:
        d.subscriber()   # past the slow joiner before a sample flows
        rep, more = d.query({"cmd": "replay", "path": "t.wav", "pace": "max",
                             "channels": {"0": "r0", "1": "r1"}})
        assert more == []
        assert rep == {"ok": True, "source": "replay-1", "path": "t.wav",
                       "channels": ["r0", "r1"], "frames": FRAMES, "fs": FS,
                       "file_channels": 2}
        for ch, idx in (("r0", 0), ("r1", 1)):
            h, v = d.next_spectrum(ch)
            assert h["seq"] == 0 and h["average"]["count"] == K and h["average"]["done"]
            # File time: seconds into the file.
            assert h["t_start"] == pytest.approx(0.0)
            assert h["t_end"] == pytest.approx((N + (K - 1) * HOP) / FS)
            assert h["fs"] == FS and h["n"] == N and h["dtype"] == "f32le"
            check_peak(h, v, TONES[idx])
            check_against_analyze(h, v, rec / "k_blocks.wav", idx, "linear")
        blocks = (FRAMES - N) // HOP + 1
        wait_for(lambda: (s := source_status(d, "replay-1")) and s["state"] == "done",
                 "the replay to finish")
        s = source_status(d, "replay-1")
        assert s["frames_played"] == FRAMES and s["samples_out"] == 2 * FRAMES
        assert s["replay"] is True and s["errors"] == 0
        c = d.channel_status("r0")
        assert c is not None
        rep, _ = d.query({"cmd": "list"})
        r0 = next(c for c in rep["channels"] if c["name"] == "r0")
        assert r0["spectra"] == blocks // K and r0["configured"] is False
        assert r0["source"] == "replay-1" and r0["fs"] == FS
    finally:
        check_clean_exit(d)


def test_configured_source_at_max_with_a_missing_and_a_truncated_file(tmp_path, rec):
    extra = ("[source bench]\ntype = file\npath = recordings/t.wav\npace = max\n"
             "[channel a]\nsource = bench\nindex = 0\nunit = g\nscale = 2.0\n"
             "[channel b]\nsource = bench\nindex = 1\nunit = g\n"
             "[source gone]\ntype = file\npath = recordings/missing.wav\n"
             "[channel g]\nsource = gone\nindex = 0\n"
             "[source cut]\ntype = file\npath = recordings/truncated.wav\npace = max\n"
             "[channel c]\nsource = cut\nindex = 0\n")
    d = start(tmp_path, extra=extra)
    try:
        blocks = (FRAMES - N) // HOP + 1
        wait_for(lambda: (s := source_status(d, "bench")) and s["state"] == "done",
                 "the file to play to its end")
        s = source_status(d, "bench")
        assert s["frames_played"] == FRAMES and s["frames"] == FRAMES
        assert s["file_channels"] == 2 and s["fs"] == FS and s["last_error"] is None
        assert s["dropped"] == {"no_channel": 0, "no_analyzer": 0}
        gone, cut = source_status(d, "gone"), source_status(d, "cut")
        assert gone["state"] == "error" and "missing.wav: No such file" in gone["last_error"]
        assert cut["state"] == "error" and "truncated" in cut["last_error"]
        assert "truncated.wav" in cut["last_error"]
        for name in ("a", "b"):
            wait_for(lambda: d.channel_status(name)["spectra"] == blocks, f"spectra of {name}")
        rep, frames = d.query({"cmd": "history", "channel": "b", "count": 64})
        assert rep["count"] == blocks
        h0, v0 = json.loads(frames[0]), np.frombuffer(frames[1], "<f4")
        assert h0["t_start"] == pytest.approx(0.0) and h0["t_end"] == pytest.approx(N / FS)
        check_peak(h0, v0, TONES[1])
        check_against_analyze(h0, v0, rec / "one_block.wav", 1, "none")
        rep, frames = d.query({"cmd": "history", "channel": "a", "count": 1})
        h, v = json.loads(frames[0]), np.frombuffer(frames[1], "<f4")
        assert h["unit"] == "g"
        assert v.max() == pytest.approx(2 * AMP, rel=0.01)   # scale = 2
        assert h["t_start"] == pytest.approx((blocks - 1) * HOP / FS)
        # The daemon is up and serving; the broken sources' channels got nothing.
        assert d.channel_status("g")["samples_in"] == 0
        assert d.channel_status("c")["samples_in"] == 0
    finally:
        check_clean_exit(d)


def test_loop_keeps_producing(tmp_path, rec):
    extra = ("[source s]\ntype = file\npath = recordings/short.wav\npace = 20\nloop = true\n"
             "[channel x]\nsource = s\nindex = 0\n")
    d = start(tmp_path, extra=extra)
    try:
        frames = int(0.2 * FS)
        wait_for(lambda: source_status(d, "s")["loops"] >= 3, "three repetitions", timeout=20)
        s = source_status(d, "s")
        assert s["state"] == "running" and s["frames_played"] > 3 * frames
        before = d.channel_status("x")["spectra"]
        wait_for(lambda: d.channel_status("x")["spectra"] > before + 2, "more spectra")
        h, v = d.next_spectrum("x")
        check_peak(h, v, TONES[0])
    finally:
        check_clean_exit(d)


def test_vibctl_replay_and_the_concurrency_limit(tmp_path, rec):
    d = start(tmp_path)
    try:
        q = d.endpoint("query")
        r = subprocess.run([VIBCTL, "-e", q, "replay", "t.wav", "--pace", "realtime",
                            "--channels", "1=v1", "--format", "json"],
                           capture_output=True, text=True, timeout=30)
        assert r.returncode == 0, r.stderr
        doc = json.loads(r.stdout)
        assert doc["source"] == "replay-1" and doc["channels"] == ["v1"]
        assert doc["frames"] == FRAMES and doc["fs"] == FS
        # Realtime: 3 s of audio, not all at once.
        s = source_status(d, "replay-1")
        assert s["state"] == "running" and s["frames_played"] < FRAMES and s["pace"] == "realtime"
        # Channels left out: named after the file.
        rep, _ = d.query({"cmd": "replay", "path": "inside_link.wav"})
        assert rep["ok"] and rep["channels"] == ["inside_link.0", "inside_link.1"]
        rep, _ = d.query({"cmd": "replay", "path": "t.wav", "channels": {"0": "v1"}})
        assert not rep["ok"] and "fed by the running replay replay-1" in rep["error"]
        for i in (3, 4):
            rep, _ = d.query({"cmd": "replay", "path": "t.wav", "channels": {"0": f"w{i}"}})
            assert rep["ok"] and rep["source"] == f"replay-{i}"
        rep, _ = d.query({"cmd": "replay", "path": "t.wav", "channels": {"0": "w5"}})
        assert rep == {"ok": False, "error": "replay: 4 replays are running already, the most "
                                             "at once"}
        wait_for(lambda: d.channel_status("v1")["spectra"] >= 1, "a spectrum from realtime")
        # A finished replay leaves room: a fast one after the others end.
        wait_for(lambda: all(s["state"] == "done" for s in d.status()["sources"]
                             if s.get("replay")), "the replays to finish", timeout=15)
        rep, _ = d.query({"cmd": "replay", "path": "short.wav", "pace": 5,
                          "channels": {"0": "w5"}})
        assert rep["ok"] and rep["source"] == "replay-5"
        names = [s["name"] for s in d.status()["sources"]]
        assert "replay-1" not in names and "replay-5" in names
    finally:
        check_clean_exit(d)


@pytest.mark.parametrize("path,text", [
    ("../outside.wav", "'..' component"),
    ("/etc/passwd", ""),
    ("escape.wav", "replay: 'escape.wav' leads out of the recordings directory 'recordings'"),
    ("missing.wav", "replay: 'missing.wav': No such file or directory"),
    ("truncated.wav", "truncated"),
])
def test_replay_refusals(tmp_path, rec, path, text):
    d = start(tmp_path)
    try:
        rep, _ = d.query({"cmd": "replay", "path": path, "pace": "max",
                          "channels": {"0": "r0"}})
        assert rep["ok"] is False and text in rep["error"], rep
        assert d.channel_status("r0") is None   # nothing made for a refused replay
        assert all(s["type"] != "file" for s in d.status()["sources"])
    finally:
        check_clean_exit(d)


def test_replay_channel_errors(tmp_path, rec):
    extra = ("[source bench]\ntype = file\npath = recordings/short.wav\n"
             "[channel a]\nsource = bench\nindex = 0\n")
    d = start(tmp_path, extra=extra, daemon_extra="auto_channels = false\n")
    try:
        for chans, text in (({"0": "a"}, "replay: channel a belongs to [source bench]"),
                            ({"0": "new"}, "replay: unknown channel 'new' (auto_channels = "
                                           "false)"),
                            ({"2": "a"}, "index 2: the file has 2 channels (0..1)")):
            rep, _ = d.query({"cmd": "replay", "path": "t.wav", "channels": chans})
            assert rep["ok"] is False and text in rep["error"], rep
        assert d.status()["uptime_s"] >= 0
    finally:
        check_clean_exit(d)


def test_a_replay_runs_on_across_sighup(tmp_path, rec):
    import signal
    d = start(tmp_path)
    try:
        rep, _ = d.query({"cmd": "replay", "path": "t.wav", "channels": {"0": "h0"}})
        assert rep["ok"], rep
        d.signal(signal.SIGHUP)
        wait_for(lambda: d.status()["config"]["reloads"] == 1, "the reload")
        s = source_status(d, "replay-1")
        assert s is not None and s["state"] == "running"
        played = s["frames_played"]
        wait_for(lambda: source_status(d, "replay-1")["frames_played"] > played,
                 "the replay to go on after SIGHUP")
    finally:
        check_clean_exit(d)
