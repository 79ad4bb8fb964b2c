"""vibctl damping FILE against the closed-form parameters of synthetic decays
written as float32 WAVs with numpy/scipy, and its errors.

x = sum A exp(-zeta wn t) cos(wd t + phi) + noise; SNR 40 dB means the
initial amplitude's sinusoid power A^2/2 over the noise power (noise std
A / (100 sqrt 2)).  Each record starts with 1.5 s of noise only."""
import json
import math

import numpy as np
import pytest

from vibtest import assert_no_sanitizer_report, first_line, run_vibctl, write_wav


def decays(fs, seconds, modes, onsets, noise_amp, seed):
    rng = np.random.default_rng(seed)
    t = np.arange(int(seconds * fs)) / fs
    x = noise_amp / math.sqrt(2) / 100 * rng.standard_normal(t.size)
    for t0 in onsets:
        tt = t - t0
        on = tt >= 0
        for fn, zeta, amp, phi in modes:
            wn = 2 * math.pi * fn
            x[on] += amp * np.exp(-zeta * wn * tt[on]) * np.cos(wn * math.sqrt(1 - zeta ** 2) * tt[on] + phi)
    return x


def damping(path, *args):
    proc = run_vibctl("damping", path, "--format", "json", *args)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.parametrize("fn,zeta,ratio", [
    (5, 0.01, 40), (37, 0.002, 10), (120, 0.03, 25), (410, 0.05, 100), (1000, 0.01, 12),
    (3000, 0.002, 16), (5200, 0.02, 10),
])
def test_single_mode(tmp_path, fn, zeta, ratio):
    fs = int(round(fn * ratio))
    sigma = zeta * 2 * math.pi * fn
    dmax = max(2.0, min(1.3 * math.log(1000) / sigma, 100.0))
    x = decays(fs, 1.5 + 1.2 * dmax + 0.5, [(fn, zeta, 0.5, 0.7)], [1.5], 0.5, seed=int(fn))
    path = write_wav(tmp_path / "d.wav", fs, x, "float32")
    events = damping(path, "--decay-max-s", dmax)
    assert isinstance(events, list) and len(events) == 1, events
    ev = events[0]
    assert ev["type"] == "damping" and ev["channel"] == 0
    assert 1.5 <= ev["t"] < 1.5 + 5 / fn and ev["start_s"] == ev["t"]
    assert ev["duration_s"] > 3 / fn
    assert len(ev["modes"]) == 1 and len(ev["half_power"]) == 1
    m = ev["modes"][0]
    assert m["method"] == "log_decrement"
    assert abs(m["zeta"] - zeta) <= 0.02 * zeta, m
    assert abs(m["fn_hz"] - fn) <= 0.001 * fn, m
    delta = 2 * math.pi * zeta / math.sqrt(1 - zeta ** 2)
    assert abs(m["delta"] - delta) <= 0.02 * delta
    assert abs(m["delta_two_peak"] - delta) <= 0.1 * delta
    assert m["cycles"] >= 3 and m["r2"] >= 0.9
    assert abs(m["amp0"] - 0.5 * math.exp(-sigma * m["t0"] - sigma * (ev["t"] - 1.5))) < 0.05
    hp = ev["half_power"][0]
    assert isinstance(hp["resolution_limited"], bool)
    assert abs(hp["freq_hz"] - fn) < 0.05 * fn


def test_two_modes_and_table(tmp_path):
    fs = 4000
    modes = [(60, 0.01, 0.6, 0.2), (170, 0.02, 0.5, 1.3)]
    x = decays(fs, 6, modes, [1.5], 0.5, seed=3)
    path = write_wav(tmp_path / "two.wav", fs, x, "float32")
    events = damping(path, "--decay-max-s", 3)
    assert len(events) == 1
    got = events[0]["modes"]
    assert len(got) == 2
    for m, (fn, zeta, _, _) in zip(got, modes):
        assert abs(m["zeta"] - zeta) <= 0.05 * zeta, m
        assert abs(m["fn_hz"] - fn) <= 0.05 * fn, m
    assert [round(h["freq_hz"]) for h in events[0]["half_power"]] == [60, 170]
    # --modes 1: only the strongest
    assert len(damping(path, "--decay-max-s", 3, "--modes", 1)[0]["modes"]) == 1
    proc = run_vibctl("damping", path, "--decay-max-s", 3)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[0].split()[:3] == ["channel", "t_s", "dur_s"] and len(lines) == 3


def test_several_taps_and_channels(tmp_path):
    fs = 8000
    a = decays(fs, 9, [(250, 0.01, 0.5, 0.5)], [1.5, 4.0, 6.5], 0.5, seed=5)
    b = decays(fs, 9, [(600, 0.005, 0.5, 0.0)], [2.0], 0.5, seed=6)
    path = write_wav(tmp_path / "taps.wav", fs, np.stack([a, b], axis=1), "float32")
    events = damping(path)
    ch0 = [e for e in events if e["channel"] == 0]
    ch1 = [e for e in events if e["channel"] == 1]
    assert [round(e["t"], 1) for e in ch0] == [1.5, 4.0, 6.5]
    assert len(ch1) == 1 and abs(ch1[0]["modes"][0]["zeta"] - 0.005) <= 0.0001
    for e in ch0:
        assert abs(e["modes"][0]["zeta"] - 0.01) <= 0.0002
    only1 = damping(path, "--channel", 1)
    assert len(only1) == 1 and only1[0]["channel"] == 1


def test_noise_alone_and_steady_tone(tmp_path):
    fs = 8000
    rng = np.random.default_rng(2)
    noise = 0.01 * rng.standard_normal(10 * fs)
    path = write_wav(tmp_path / "noise.wav", fs, noise, "float32")
    assert damping(path) == []
    t = np.arange(10 * fs) / fs
    tone = noise + 0.3 * np.sin(2 * np.pi * 97 * t) * (t > 3)
    path = write_wav(tmp_path / "tone.wav", fs, tone, "float32")
    assert damping(path) == []
    proc = run_vibctl("damping", path)
    assert proc.returncode == 0 and "no damping events" in proc.stdout


@pytest.mark.parametrize("args,needle", [
    (["--modes", "0"], "--modes"),
    (["--modes", "9"], "--modes"),
    (["--decay-trigger", "0.5"], "decay_trigger"),
    (["--decay-trigger", "abc"], "--decay-trigger"),
    (["--decay-max-s", "-1"], "decay_max_s"),
    (["--min-r2", "2"], "damping_min_r2"),
    (["--channel", "3"], "--channel 3"),
    (["--format", "xml"], "xml"),
    (["--bogus"], "unknown option"),
    (["--decay-max-s"], "--decay-max-s"),
])
def test_bad_options(tmp_path, args, needle):
    x = decays(1000, 3, [(50, 0.02, 0.5, 0)], [1.5], 0.5, seed=1)
    path = write_wav(tmp_path / "x.wav", 1000, x, "float32")
    proc = run_vibctl("damping", path, *args)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert proc.stdout == ""
    assert first_line(proc.stderr).startswith("vibctl damping: ") and needle in proc.stderr


def test_missing_file_and_no_daemon(tmp_path):
    proc = run_vibctl("damping", tmp_path / "missing.wav")
    assert proc.returncode == 1 and "No such file" in proc.stderr
    not_sound = tmp_path / "notes.txt"
    not_sound.write_text("hello\n")
    proc = run_vibctl("damping", not_sound)
    assert proc.returncode == 1 and "notes.txt" in proc.stderr
    # A channel name: the daemon is asked (nothing listens on this port).
    proc = run_vibctl("damping", "accel0", "-e", "tcp://127.0.0.1:9", "--timeout", "300")
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 2
    assert "tcp://127.0.0.1:9" in proc.stderr and proc.stdout == ""
    proc = run_vibctl("damping", "accel0", "--decay-max-s", "3")
    assert proc.returncode == 2 and "no file" in proc.stderr
    proc = run_vibctl("damping")
    assert proc.returncode == 2 and "no file or channel" in proc.stderr


def test_daemon_channel(tmp_path):
    """vibctl damping CHANNEL against a real vibd fed over its ingest socket:
    the table and the JSON carry the decay's closed-form zeta and fn."""
    import os
    import sys
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))),
                                    "integration"))
    from daemon_harness import Daemon, check_clean_exit, wait_for

    fs, fn, zeta = 10240.0, 320.0, 0.01
    x = decays(fs, 3.5, [(fn, zeta, 1.0, 0.4)], [1.0], 1.0, seed=8).astype("<f4")
    d = Daemon(tmp_path, analysis="n = 1024\ndamping = true\ndecay_max_s = 2\n")
    try:
        for seq, i in enumerate(range(0, len(x), 4096)):
            d.push({"channel": "tap", "fs": fs, "format": "f32le", "seq": seq, "t0": 50 + i / fs},
                   x[i:i + 4096].tobytes())
        ep = d.endpoint("query")

        def events():
            p = run_vibctl("damping", "tap", "-e", ep, "--format", "json")
            return json.loads(p.stdout)["events"] if p.returncode == 0 else []

        wait_for(lambda: len(events()) == 1, "one damping event on tap")
        ev = events()[0]
        assert ev["type"] == "damping" and ev["channel"] == "tap"
        assert abs(ev["t"] - 51.0) < 2 / fn
        m = ev["modes"][0]
        assert abs(m["zeta"] - zeta) <= 0.02 * zeta and abs(m["fn_hz"] - fn) <= 0.001 * fn
        table = run_vibctl("damping", "tap", "-e", ep)
        assert table.returncode == 0 and table.stdout.splitlines()[1].split()[0] == "tap"
        bad = run_vibctl("damping", "nosuch", "-e", ep)
        assert bad.returncode == 1 and "nosuch" in bad.stderr
    finally:
        check_clean_exit(d)


def test_dc_offset_int16(tmp_path):
    """A sensor offset (0.2 FS) and int16 samples: the pre-trigger mean is
    removed (reported nowhere in the header, the peaks are measured from it)."""
    fs = 6000
    x = 0.2 + decays(fs, 5, [(150, 0.015, 0.5, 1.0)], [2.0], 0.5, seed=12)
    path = write_wav(tmp_path / "dc.wav", fs, x, "int16")
    events = damping(path)
    assert len(events) == 1
    m = events[0]["modes"][0]
    assert abs(m["zeta"] - 0.015) <= 0.02 * 0.015 and abs(m["fn_hz"] - 150) <= 0.15
