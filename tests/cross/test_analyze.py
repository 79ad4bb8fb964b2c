"""vibctl analyze against scipy.signal.welch, sox-made tones, and bad input.

Every reference is computed here from the same file, read with
scipy.io.wavfile and normalised as libsndfile normalises (int16 / 32768)."""
import json
import math
import shutil
import subprocess

import numpy as np
import pytest
import scipy.signal

from vibtest import (analyze, assert_no_sanitizer_report, assert_rel_close, make_signal,
                     read_wav, run_vibctl, write_wav)

WINDOWS = ["hann", "hamming", "blackman", "blackmanharris", "flattop", "nuttall", "boxcar"]
WELCH_SCALING = {"psd": "density", "power": "spectrum"}


def noverlap(n, overlap):
    """Samples shared by successive blocks: round half away from zero, as the
    analyser's contract says (Python's round() would round 500.5 to even)."""
    return math.floor(overlap * n + 0.5)


def welch(x, fs, n, window="hann", overlap=0.5, detrend=False, scaling="psd"):
    f, p = scipy.signal.welch(x, fs, window=window, nperseg=n, noverlap=noverlap(n, overlap),
                              detrend=detrend, scaling=WELCH_SCALING[scaling], axis=0)
    return f, p


def segments(x, fs, n, window="hann", overlap=0.5, scaling="psd"):
    """Each block's own one-sided spectrum (columns), as welch would average them."""
    _, _, s = scipy.signal.spectrogram(x, fs, window=window, nperseg=n,
                                       noverlap=noverlap(n, overlap), detrend=False,
                                       scaling=WELCH_SCALING[scaling], mode="psd")
    return s


def recording(tmp_path, name, fs=8192, frames=20000, channels=1, dtype="float64", seed=1):
    x = make_signal(fs, frames, channels, seed)
    path = write_wav(tmp_path / name, fs, x, dtype)
    return path, read_wav(path)


# --- spectra equal to welch ------------------------------------------------------------

@pytest.mark.parametrize("window", WINDOWS)
@pytest.mark.parametrize("n", [256, 1000, 1023, 3200])
def test_psd_and_power_equal_welch(tmp_path, window, n):
    dtype = ["float32", "float64", "int16"][(WINDOWS.index(window) + n) % 3]
    path, (fs, x) = recording(tmp_path, "x.wav", frames=6 * n + 123, dtype=dtype)
    for scaling in ("psd", "power"):
        out = analyze(path, "--n", n, "--window", window, "--scaling", scaling)
        f, p = welch(x[:, 0], fs, n, window=window, scaling=scaling)
        assert out["n"] == n and out["lines"] == len(f) and out["fs"] == fs
        assert out["df"] == pytest.approx(fs / n, rel=1e-15)
        np.testing.assert_allclose(out["freq_hz"], f, rtol=1e-12, atol=1e-9)
        assert_rel_close(out["values"], p)
        assert out["average"]["count"] == (x.shape[0] - n) // (n - noverlap(n, 0.5)) + 1


@pytest.mark.parametrize("dtype", ["float32", "float64", "int16"])
@pytest.mark.parametrize("scaling", ["psd", "power"])
def test_sample_formats(tmp_path, dtype, scaling):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=9000, dtype=dtype, seed=7)
    out = analyze(path, "--n", 1000, "--scaling", scaling)
    assert_rel_close(out["values"], welch(x[:, 0], fs, 1000, scaling=scaling)[1])


def test_multichannel_all_and_one(tmp_path):
    path, (fs, x) = recording(tmp_path, "x3.wav", channels=3, frames=12000, dtype="float32")
    out = analyze(path, "--n", 512)
    assert isinstance(out, list) and [o["channel"] for o in out] == [0, 1, 2]
    for c, o in enumerate(out):
        assert_rel_close(o["values"], welch(x[:, c], fs, 512)[1])
    one = analyze(path, "--n", 512, "--channel", 1)
    assert isinstance(one, dict) and one["channel"] == 1
    assert one["values"] == out[1]["values"]


@pytest.mark.parametrize("threads", [2, 3, 5, 0])
def test_threads_give_the_output_of_one_thread_byte_for_byte(tmp_path, threads):
    """--threads shares the channels out among threads; each channel's
    analyser still sees its samples in file order: the same bytes, and still
    welch's spectra.  40 000 frames span three read chunks of 16384."""
    path, (fs, x) = recording(tmp_path, "x5.wav", channels=5, frames=40000, dtype="float32")
    one = run_vibctl("analyze", path, "--n", 1024, "--threads", 1)
    many = run_vibctl("analyze", path, "--n", 1024, "--threads", threads)
    assert one.returncode == 0 and many.returncode == 0, many.stderr
    assert many.stdout == one.stdout
    out = json.loads(many.stdout)
    for c, o in enumerate(out):
        assert_rel_close(o["values"], welch(x[:, c], fs, 1024)[1])


def test_threads_out_of_range_is_refused(tmp_path):
    path, _ = recording(tmp_path, "x1.wav")
    r = run_vibctl("analyze", path, "--threads", 65)
    assert r.returncode == 2 and "--threads" in r.stderr, r.stderr


@pytest.mark.parametrize("detrend,scipy_detrend", [("mean", "constant"), ("linear", "linear")])
def test_detrend_equals_welch(tmp_path, detrend, scipy_detrend):
    fs, frames = 4096, 10000
    t = np.arange(frames) / fs
    x = 0.3 + 0.2 * t + 0.1 * np.sin(2 * np.pi * 301.7 * t) + make_signal(fs, frames, 1, 3)[:, 0] * 0.1
    path = write_wav(tmp_path / "trend.wav", fs, x, "float64")
    out = analyze(path, "--n", 1000, "--detrend", detrend)
    assert out["detrend"] == detrend
    assert_rel_close(out["values"], welch(x, fs, 1000, detrend=scipy_detrend)[1])
    # Without detrending the DC line dominates: the test can tell the difference.
    plain = analyze(path, "--n", 1000)
    assert plain["values"][0] > 100 * out["values"][0]


@pytest.mark.parametrize("overlap", [0.0, 0.75, 0.3])
@pytest.mark.parametrize("n", [1000, 777])
def test_overlap_equals_welch(tmp_path, overlap, n):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=8 * n + 5, dtype="float32")
    out = analyze(path, "--n", n, "--overlap", overlap)
    hop = n - noverlap(n, overlap)
    assert out["diagnostics"]["hop"] == hop
    assert out["average"]["count"] == (x.shape[0] - n) // hop + 1
    assert_rel_close(out["values"], welch(x[:, 0], fs, n, overlap=overlap)[1])


@pytest.mark.parametrize("n", [1000, 1001])
def test_amplitude_rms_asd_from_welch(tmp_path, n):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=7 * n, dtype="int16")
    _, density = welch(x[:, 0], fs, n, scaling="psd")
    _, spectrum = welch(x[:, 0], fs, n, scaling="power")
    # welch doubles every line but DC (and Nyquist for even n); a tone's peak
    # amplitude squared is twice its line's power inside, the power itself at the edges.
    edge = np.zeros(len(spectrum), dtype=bool)
    edge[0] = True
    if n % 2 == 0:
        edge[-1] = True
    amplitude = np.sqrt(np.where(edge, spectrum, 2 * spectrum))
    expected = {"asd": np.sqrt(density), "rms": np.sqrt(spectrum), "amplitude": amplitude}
    for scaling, ref in expected.items():
        out = analyze(path, "--n", n, "--scaling", scaling)
        assert out["scaling"] == scaling
        assert_rel_close(out["values"], ref)


def test_units_scale_and_counts(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=9000, dtype="int16")
    ref = welch(x[:, 0], fs, 1000)[1]
    out = analyze(path, "--n", 1000)
    assert out["channel_unit"] == "FS" and out["unit"] == "FS^2/Hz"
    scaled = analyze(path, "--n", 1000, "--scale", 9.81, "--unit", "m/s^2")
    assert scaled["channel_unit"] == "m/s^2" and scaled["unit"] == "(m/s^2)^2/Hz"
    assert_rel_close(scaled["values"], ref * 9.81 ** 2)
    counts = analyze(path, "--n", 1000, "--counts", "--scaling", "asd")
    assert counts["channel_unit"] == "counts" and counts["unit"] == "counts/sqrt(Hz)"
    assert_rel_close(counts["values"], np.sqrt(ref) * 32768)


def test_per_channel_units(tmp_path):
    path, (fs, x) = recording(tmp_path, "x2.wav", channels=2, frames=5000)
    out = analyze(path, "--n", 500, "--scale", "2,0.5", "--unit", "g,kN", "--scaling", "asd")
    assert [o["channel_unit"] for o in out] == ["g", "kN"]
    assert [o["unit"] for o in out] == ["g/sqrt(Hz)", "kN/sqrt(Hz)"]
    assert_rel_close(out[0]["values"], 2 * np.sqrt(welch(x[:, 0], fs, 500)[1]))
    assert_rel_close(out[1]["values"], 0.5 * np.sqrt(welch(x[:, 1], fs, 500)[1]))


def test_json_keys_and_properties(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=5000)
    out = analyze(path, "--n", 1000, "--window", "hann")
    for key in ("channel", "fs", "n", "lines", "df", "window", "enbw_hz", "scaling", "unit",
                "channel_unit", "detrend", "overlap", "average", "freq_hz", "values", "peaks",
                "diagnostics"):
        assert key in out, key
    w = scipy.signal.get_window("hann", 1000)
    assert out["enbw_hz"] == pytest.approx(fs * np.sum(w ** 2) / np.sum(w) ** 2, rel=1e-12)
    assert out["window"] == "hann" and out["overlap"] == 0.5 and out["average"]["mode"] == "linear"
    d = out["diagnostics"]
    assert d["samples"] == 5000 and d["blocks_analysed"] == 9 and d["blocks_skipped_nonfinite"] == 0
    assert d["first_sample"] == 0 and d["end_sample"] == 8 * 500 + 1000
    assert "dft_check" not in d


# --- averaging modes offline -----------------------------------------------------------

def test_linear_k_reports_last_completed(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=500 * 10 + 500)  # 10 blocks
    blocks = segments(x[:, 0], fs, 1000)
    assert blocks.shape[1] == 10
    out = analyze(path, "--n", 1000, "--average", "linear:4")
    assert out["average"]["count"] == 4 and out["average"]["done"] is True
    assert_rel_close(out["values"], blocks[:, 4:8].mean(axis=1))
    assert out["diagnostics"]["first_sample"] == 4 * 500
    assert out["diagnostics"]["end_sample"] == 7 * 500 + 1000


def test_linear_k_partial_when_none_completed(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=5500)
    out = analyze(path, "--n", 1000, "--average", "linear:50")
    assert out["average"]["count"] == 10 and out["average"]["done"] is False
    assert_rel_close(out["values"], welch(x[:, 0], fs, 1000)[1])


def test_peak_hold_and_none(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=5500)
    blocks = segments(x[:, 0], fs, 1000)
    out = analyze(path, "--n", 1000, "--average", "peak:3")
    assert out["average"]["count"] == 3
    assert_rel_close(out["values"], blocks[:, 6:9].max(axis=1))
    last = analyze(path, "--n", 1000, "--average", "none")
    assert last["average"]["count"] == 1
    assert_rel_close(last["values"], blocks[:, -1])


def test_exp_reports_final_state(tmp_path):
    path, (fs, x) = recording(tmp_path, "x.wav", frames=5500)
    out = analyze(path, "--n", 1000, "--average", "exp:4")
    assert out["average"]["mode"] == "exp" and out["average"]["count"] == 10
    assert out["diagnostics"]["blocks_analysed"] == 10


# --- the FFTW self-check ---------------------------------------------------------------

@pytest.mark.parametrize("k", [1, 3])
def test_fftw_check_counts(tmp_path, k):
    path, _ = recording(tmp_path, "x.wav", frames=5500)
    out = analyze(path, "--n", 1000, "--fftw-check", k)
    check = out["diagnostics"]["dft_check"]
    assert check["checked"] == math.ceil(10 / k)
    assert 0 <= check["max_rel_err"] < 1e-11


# --- sox-made tones --------------------------------------------------------------------

needs_sox = pytest.mark.skipif(shutil.which("sox") is None, reason="sox not installed")


@needs_sox
@pytest.mark.parametrize("window", ["hann", "flattop", "blackmanharris"])
def test_sox_tones_are_peaks(tmp_path, window):
    path = tmp_path / "tone.wav"
    f1, f2 = 1003.1, 2517.4
    subprocess.run(["sox", "-n", "-r", "25600", "-c", "2", "-b", "16", str(path),
                    "synth", "2", "sine", str(f1), "sine", str(f2), "vol", "0.5"], check=True)
    fs, x = read_wav(path)
    n = 4096
    df = fs / n
    out = analyze(path, "--n", n, "--window", window, "--scaling", "amplitude", "--peaks", 3)
    for o, tone in zip(out, (f1, f2)):
        top = o["peaks"][0]
        assert abs(top["freq_hz"] - tone) <= 0.02 * df, (top, tone)
        assert top["value"] == pytest.approx(0.5, rel=0.01), top
    psd = analyze(path, "--n", n, "--window", window)
    for c, o in enumerate(psd):
        assert_rel_close(o["values"], welch(x[:, c], fs, n, window=window)[1])


@needs_sox
def test_flac_reads_like_wav(tmp_path):
    wav = tmp_path / "tone.wav"
    flac = tmp_path / "tone.flac"
    subprocess.run(["sox", "-n", "-r", "8000", "-c", "1", "-b", "16", str(wav),
                    "synth", "1", "sine", "440", "vol", "0.3"], check=True)
    subprocess.run(["sox", str(wav), str(flac)], check=True)
    a = analyze(wav, "--n", 800)
    b = analyze(flac, "--n", 800)
    assert a["values"] == b["values"]


# --- other output formats --------------------------------------------------------------

def test_csv_matches_json(tmp_path):
    path, _ = recording(tmp_path, "x2.wav", channels=2, frames=3000)
    out = analyze(path, "--n", 256)
    proc = run_vibctl("analyze", path, "--n", 256, "--format", "csv")
    assert proc.returncode == 0 and proc.stderr == ""
    lines = proc.stdout.splitlines()
    assert lines[0] == "freq_hz,ch0,ch1"
    rows = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    assert rows.shape == (129, 3)
    assert list(rows[:, 0]) == out[0]["freq_hz"]
    assert list(rows[:, 1]) == out[0]["values"] and list(rows[:, 2]) == out[1]["values"]
    one = run_vibctl("analyze", path, "--n", 256, "--format", "csv", "--channel", 1)
    assert one.stdout.splitlines()[0] == "freq_hz,value"


def test_table_names_everything(tmp_path):
    path, _ = recording(tmp_path, "x.wav", frames=5000)
    proc = run_vibctl("analyze", path, "--n", 1000, "--format", "table", "--unit", "g",
                      "--scaling", "asd", "--spectrum")
    assert proc.returncode == 0 and proc.stderr == ""
    text = proc.stdout
    for needle in ("x.wav", "8192 Hz", "1000 (501 lines", "hann", "ENBW", "asd [g/sqrt(Hz)]",
                   "9 blocks", "peaks", "spectrum"):
        assert needle in text, needle
    assert len(text.splitlines()) > 501


def test_help():
    proc = run_vibctl("analyze", "--help")
    assert proc.returncode == 0
    for opt in ("--channel", "--n", "--window", "--overlap", "--scaling", "--average",
                "--detrend", "--peaks", "--scale", "--unit", "--format", "--fftw-check", "--counts"):
        assert opt in proc.stdout


# --- non-finite samples ----------------------------------------------------------------

def test_nan_blocks_skipped_and_counted(tmp_path):
    fs, n = 4096, 256
    x = make_signal(fs, 20 * 128 + 128, 1, 5)[:, 0]
    x[1000] = np.nan
    x[2000] = np.inf
    x[2001] = -np.inf
    path = write_wav(tmp_path / "nan.wav", fs, x, "float32")
    # max_missing 0: skip any block missing a sample (fitting them: test_gaps.py).
    proc = run_vibctl("analyze", path, "--n", n, "--max-missing", 0)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 0
    assert "3 non-finite samples" in proc.stderr and "nan.wav" in proc.stderr
    out = json.loads(proc.stdout)
    d = out["diagnostics"]
    # Blocks start every 128 samples; 1000 lies in those starting at 768 and
    # 896, 2000 and 2001 in those at 1792 and 1920.
    assert d["nonfinite_samples"] == 3 and d["blocks_skipped_nonfinite"] == 4
    assert d["blocks_analysed"] == 20 - 4 and out["average"]["count"] == 16
    with np.errstate(invalid="ignore"):  # the reference's own NaN blocks
        blocks = segments(x.astype(np.float32).astype(np.float64), fs, n)
    good = np.all(np.isfinite(blocks), axis=0)
    assert good.sum() == 16
    assert_rel_close(out["values"], blocks[:, good].mean(axis=1))


# --- bad input -------------------------------------------------------------------------

def _files(tmp_path):
    fs = 8000
    ok = write_wav(tmp_path / "ok.wav", fs, make_signal(fs, 2000, 2, 1), "int16")
    raw = ok.read_bytes()
    (tmp_path / "trunc.wav").write_bytes(raw[: len(raw) // 2])
    (tmp_path / "random.wav").write_bytes(np.random.default_rng(3).bytes(5000))
    write_wav(tmp_path / "empty.wav", fs, np.zeros((0, 1)), "int16")
    write_wav(tmp_path / "allnan.wav", fs, np.full(3000, np.nan), "float32")
    write_wav(tmp_path / "short.wav", fs, make_signal(fs, 1000, 1, 2), "float32")
    write_wav(tmp_path / "f32.wav", fs, make_signal(fs, 3000, 1, 2), "float32")
    (tmp_path / "unreadable.wav").write_bytes(raw)
    (tmp_path / "unreadable.wav").chmod(0)
    return tmp_path


BAD_CASES = [
    # (args, words the single stderr line must contain)
    (["missing.wav"], ["missing.wav", "No such file"]),
    (["random.wav"], ["random.wav", "not a sound file"]),
    (["trunc.wav", "--n", "256"], ["trunc.wav", "truncated"]),
    (["empty.wav"], ["empty.wav", "0 frames"]),
    (["short.wav"], ["--n 4096", "short.wav", "1000 frames"]),
    (["ok.wav", "--n", "1"], ["--n", "1"]),
    (["ok.wav", "--n", "0"], ["--n", "0"]),
    (["ok.wav", "--n", "99999999999999"], ["--n", "99999999999999"]),
    (["ok.wav", "--n", "100000000000000000000000"], ["--n", "100000000000000000000000"]),
    (["ok.wav", "--n", "4000"], ["--n 4000", "ok.wav", "2000 frames"]),
    (["ok.wav", "--n", "12abc"], ["--n", "12abc"]),
    (["ok.wav", "--n", "-5"], ["--n", "-5"]),
    (["ok.wav", "--n"], ["--n", "needs a value"]),
    (["ok.wav", "--window", "hanning2"], ["hanning2"]),
    (["ok.wav", "--scaling", "decibel"], ["decibel"]),
    (["ok.wav", "--overlap", "1"], ["--overlap", "1"]),
    (["ok.wav", "--overlap", "-0.1"], ["--overlap", "-0.1"]),
    (["ok.wav", "--overlap", "nan"], ["--overlap", "nan"]),
    (["ok.wav", "--overlap", "0.5x"], ["--overlap", "0.5x"]),
    (["ok.wav", "--channel", "2"], ["--channel 2", "ok.wav", "2 channels"]),
    (["ok.wav", "--channel", "x"], ["--channel", "'x'"]),
    (["ok.wav", "--average", "linear:x"], ["linear:x"]),
    (["ok.wav", "--average", "median"], ["median"]),
    (["ok.wav", "--detrend", "quadratic"], ["quadratic"]),
    (["ok.wav", "--peaks", "65"], ["--peaks", "65"]),
    (["ok.wav", "--fftw-check", "-1"], ["--fftw-check", "-1"]),
    (["ok.wav", "--format", "xml"], ["xml"]),
    (["ok.wav", "--n", "256", "--scale", "1,2,3"], ["--scale", "1,2,3", "2 channels"]),
    (["ok.wav", "--n", "256", "--scale", "abc"], ["--scale", "abc"]),
    (["ok.wav", "--bogus", "1"], ["--bogus"]),
    (["ok.wav", "ok2.wav"], ["ok.wav", "ok2.wav"]),
    ([], ["no file"]),
    (["."], [".", "not a regular file"]),
    (["allnan.wav", "--n", "256"], ["allnan.wav", "3000 non-finite", "nothing to analyse"]),
    (["f32.wav", "--counts", "--n", "256"], ["f32.wav", "--counts"]),
]


@pytest.mark.parametrize("args,words", BAD_CASES, ids=[" ".join(a) or "none" for a, _ in BAD_CASES])
def test_bad_input_fails_with_one_clear_line(tmp_path, monkeypatch, args, words):
    monkeypatch.chdir(_files(tmp_path))
    proc = run_vibctl("analyze", *args, timeout=60)
    assert_no_sanitizer_report(proc)
    assert proc.returncode not in (0, None) and proc.returncode > 0, proc.returncode
    lines = proc.stderr.splitlines()
    assert len(lines) == 1, proc.stderr
    assert lines[0].startswith("vibctl analyze: ")
    for word in words:
        assert word in lines[0], (word, lines[0])
    assert proc.stdout == ""


def test_unreadable_file(tmp_path, monkeypatch):
    import os
    if os.geteuid() == 0:
        pytest.skip("root reads files whatever their permissions")
    monkeypatch.chdir(_files(tmp_path))
    proc = run_vibctl("analyze", "unreadable.wav")
    assert proc.returncode != 0 and "unreadable.wav" in proc.stderr
    assert len(proc.stderr.splitlines()) == 1
