"""vibctl analyze's diagnostics (aliasing, leakage, gaps) on real files, with
the figures checked against numpy/scipy: edge_ratio against scipy.signal.welch,
scalloping and leakage scores against numpy's DTFT of scipy's windows."""
import json

import numpy as np
import pytest
import scipy.signal

from vibtest import analyze, assert_no_sanitizer_report, run_vibctl, write_wav


def diag(out):
    return out["diagnostics"]


def welch_edge_ratio(x, fs, n, window="hann", edge=0.8):
    """Power in [edge fs/2, fs/2] over the power without DC, from welch."""
    f, p = scipy.signal.welch(x, fs, window=window, nperseg=n, noverlap=n // 2, detrend=False,
                              scaling="spectrum")
    top = f >= edge * fs / 2 - 1e-9 * fs
    return p[top].sum() / p[1:].sum()


def response(w, d):
    """|W(d)| / W(0) by numpy's DTFT of the window samples, d in bins."""
    m = np.arange(len(w))
    return abs(np.sum(w * np.exp(-2j * np.pi * d * m / len(w)))) / np.sum(w)


def leak_score(w, d, lobe):
    """The share of a tone's energy outside |j - d| <= lobe, by numpy: every
    line j of the n-point DFT, R(j - d)^2 over their sum (Parseval's n S2/S1^2)."""
    n = len(w)
    total = n * np.sum(w * w) / np.sum(w) ** 2
    inside = sum(response(w, j - d) ** 2 for j in range(-int(lobe) - 1, int(lobe) + 2)
                 if abs(j - d) <= lobe + 1e-12)
    return 1 - inside / total


# --- aliasing --------------------------------------------------------------------------

def test_expected_tone_aliased(tmp_path):
    """1300 Hz sampled at 1000 Hz: numpy's samples are those of 300 Hz."""
    fs, frames = 1000, 20000
    t = np.arange(frames) / fs
    rng = np.random.default_rng(3)
    x = 0.5 * np.sin(2 * np.pi * 1300 * t + 0.2) + 1e-3 * rng.standard_normal(frames)
    path = write_wav(tmp_path / "a.wav", fs, x, "float32")
    out = analyze(path, "--n", 1000, "--expect-hz", "1300")
    a = diag(out)["aliasing"]
    assert a["risk"] == "likely"
    assert "expected" in a["rules"]
    assert len(a["folded"]) == 1
    assert a["folded"][0]["expect_hz"] == 1300
    assert a["folded"][0]["appears_hz"] == pytest.approx(300, abs=1e-9)
    assert out["peaks"][0]["freq_hz"] == pytest.approx(300, abs=0.05)
    assert any("1300" in r and "300 Hz" in r and "fs 1000 Hz" in r for r in a["reasons"])
    # Without the declaration nothing tells: a 300 Hz tone is a 300 Hz tone.
    plain = diag(analyze(path, "--n", 1000))["aliasing"]
    assert plain["risk"] == "none" and plain["folded"] == [] and plain["rules"] == []
    # Table format: the flags line.
    proc = run_vibctl("analyze", path, "--n", 1000, "--expect-hz", "1300", "--format", "table")
    assert proc.returncode == 0, proc.stderr
    assert "aliasing likely (expected)" in proc.stdout


def test_lowpassed_noise_none(tmp_path):
    fs, n, frames = 8192, 1024, 40000
    rng = np.random.default_rng(5)
    sos = scipy.signal.ellip(10, 0.1, 100, 0.5, output="sos")   # cutoff fs/4, 100 dB stopband
    x = 0.3 * scipy.signal.sosfilt(sos, rng.standard_normal(frames))
    path = write_wav(tmp_path / "lp.wav", fs, x, "float64")
    out = analyze(path, "--n", n)
    a = diag(out)["aliasing"]
    ref = welch_edge_ratio(x, fs, n)
    assert a["edge_ratio"] == pytest.approx(ref, rel=1e-6)
    assert ref < 1e-6
    assert a["risk"] == "none" and a["reasons"] == [] and a["rules"] == []


@pytest.mark.parametrize("window", ["hann", "boxcar"])
def test_white_noise_possible(tmp_path, window):
    fs, n, frames = 8192, 1024, 40000
    rng = np.random.default_rng(6)
    x = 0.2 * rng.standard_normal(frames)
    path = write_wav(tmp_path / "w.wav", fs, x, "float64")
    out = analyze(path, "--n", n, "--window", window)
    a = diag(out)["aliasing"]
    ref = welch_edge_ratio(x, fs, n, window=window)
    assert a["edge_ratio"] == pytest.approx(ref, rel=1e-9)
    assert ref == pytest.approx(0.2, abs=0.02)
    assert a["risk"] == "possible" and "edge" in a["rules"]
    assert any("edge_ratio" in r for r in a["reasons"])
    # Noise maxima are not tones: no leakage verdict even with boxcar.
    assert diag(out)["leakage"]["risk"] == "none"
    # A higher threshold than the measured ratio, and no peak rule: the edge
    # rule stays quiet only if the peak rule is made strict too.
    quiet = diag(analyze(path, "--n", n, "--window", window, "--alias-edge-ratio", "0.5",
                         "--alias-peak-rel", "1"))["aliasing"]
    assert quiet["risk"] == "none"


def test_hardware_declarations(tmp_path):
    fs = 1000
    t = np.arange(8000) / fs
    path = write_wav(tmp_path / "h.wav", fs, 0.5 * np.sin(2 * np.pi * 100 * t), "float32")
    a = diag(analyze(path, "--n", 1000, "--sensor-bw-hz", "5000"))["aliasing"]
    assert a["risk"] == "possible" and a["rules"] == ["hardware"]
    assert any("500-5000 Hz" in r for r in a["reasons"])
    a = diag(analyze(path, "--n", 1000, "--sensor-bw-hz", "5000", "--aa-filter-hz", "400"))[
        "aliasing"]
    assert a["risk"] == "none"


# --- leakage ---------------------------------------------------------------------------

@pytest.mark.parametrize("window,lobe", [("boxcar", 1), ("hann", 2)])
def test_leakage_against_numpy(tmp_path, window, lobe):
    fs, n = 8192, 4096
    frames = 8 * n
    t = np.arange(frames) / fs
    df = fs / n
    res = {}
    for name, bin_ in (("exact", 200.0), ("half", 200.5)):
        x = 0.5 * np.sin(2 * np.pi * bin_ * df * t + 0.4)
        path = write_wav(tmp_path / f"{name}.wav", fs, x, "float64")
        lk = diag(analyze(path, "--n", n, "--window", "rectangular" if window == "boxcar"
                          else window))["leakage"]
        w = scipy.signal.get_window(window, n, fftbins=True)
        d = lk["peak_offset_bins"]
        assert len(lk["peaks"]) == 1
        p = lk["peaks"][0]
        assert p["offset_bins"] == d and p["score"] == lk["score"]
        assert p["freq_hz"] == pytest.approx(bin_ * df, abs=0.01 * df)
        scallop = max(0.0, -20 * np.log10(response(w, d)))
        assert p["scalloping_db"] == pytest.approx(scallop, abs=1e-4)
        assert lk["score"] == pytest.approx(leak_score(w, abs(d), lobe), abs=2e-4)
        # end mismatch: |x[n-1] - x[0]| / RMS over the last block, by numpy
        assert lk["end_mismatch"] is not None
        res[name] = lk
    if window == "boxcar":
        assert res["exact"]["score"] < 1e-3 and res["exact"]["risk"] == "none"
        assert res["half"]["score"] > 0.05 and res["half"]["risk"] == "likely"
        assert any("dB low" in r for r in res["half"]["reasons"])
    else:
        assert res["half"]["risk"] == "none"
    test_leakage_against_numpy.scores[window] = res["half"]["score"]
    if len(test_leakage_against_numpy.scores) == 2:
        s = test_leakage_against_numpy.scores
        assert s["hann"] * 10 <= s["boxcar"]


test_leakage_against_numpy.scores = {}


def test_end_mismatch_and_suggest_n(tmp_path):
    fs, n = 1024, 1024
    t = np.arange(6 * n) / fs
    x = 0.5 * np.sin(2 * np.pi * 100.5 * t)
    path = write_wav(tmp_path / "s.wav", fs, x, "float64")
    out = analyze(path, "--n", n, "--window", "rectangular", "--average", "none",
                  "--overlap", "0")
    lk = diag(out)["leakage"]
    last = x[out["diagnostics"]["first_sample"]:out["diagnostics"]["end_sample"]]
    assert len(last) == n
    want = abs(last[-1] - last[0]) / np.sqrt(np.mean(last ** 2))
    assert lk["end_mismatch"] == pytest.approx(want, rel=1e-6)
    m = lk["suggest_n"]
    assert m is not None
    periods = 100.5 / fs * m
    assert abs(periods - round(periods)) <= 0.05
    # nothing nearer to n puts the tone within 0.05 of a line
    for k in range(1, abs(m - n)):
        for cand in (n - k, n + k):
            p = 100.5 / fs * cand
            assert abs(p - round(p)) > 0.05, cand
    # one result only (linear over all blocks): no stability seen, no suggestion
    one = diag(analyze(path, "--n", n, "--window", "rectangular"))["leakage"]
    assert one["risk"] == "likely" and one["suggest_n"] is None


# --- gaps, options, format -------------------------------------------------------------

def test_gaps_from_nan_samples(tmp_path):
    fs, n = 1000, 1000
    rng = np.random.default_rng(9)
    t = np.arange(20000) / fs
    x = 0.5 * np.sin(2 * np.pi * 101.3 * t)
    missing = 0
    for start in rng.choice(19000, 30, replace=False):
        run = int(rng.integers(1, 17))
        x[start:start + run] = np.nan
    missing = int(np.isnan(x).sum())
    path = write_wav(tmp_path / "g.wav", fs, x, "float32")
    proc = run_vibctl("analyze", path, "--n", n, "--overlap", "0")
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 0, proc.stderr
    g = json.loads(proc.stdout)["diagnostics"]["gaps"]
    assert g["missing_samples"] == missing
    assert g["missing"] == pytest.approx(missing / 20000, rel=1e-12)
    assert g["method"] == "ls" and g["blocks_ls"] > 0 and g["blocks_skipped"] == 0
    assert g["blocks_full"] + g["blocks_ls"] == 20
    assert g["risk"] in ("possible", "likely") and g["reasons"]


def test_no_diagnostics_and_existing_keys(tmp_path):
    fs = 1000
    path = write_wav(tmp_path / "n.wav", fs, np.sin(2 * np.pi * 50 * np.arange(4000) / fs),
                     "float32")
    off = diag(analyze(path, "--n", 500, "--no-diagnostics"))
    on = diag(analyze(path, "--n", 500))
    for key in ("samples", "blocks_analysed", "blocks_skipped_nonfinite", "nonfinite_samples",
                "hop", "first_sample", "end_sample"):
        assert key in off and key in on
    assert "aliasing" not in off and "leakage" not in off and "gaps" not in off
    assert set(on["aliasing"]) == {"risk", "reasons", "edge_ratio", "folded", "rules"}
    assert set(on["leakage"]) == {"risk", "reasons", "peak_offset_bins", "score",
                                  "end_mismatch", "peaks", "suggest_n"}
    assert set(on["gaps"]) == {"risk", "reasons", "missing", "method", "energy_lost",
                               "missing_samples", "blocks_full", "blocks_ls", "blocks_skipped"}


@pytest.mark.parametrize("args,text", [
    (("--alias-edge", "2"), "alias_edge 2"),
    (("--leakage-likely", "0.001"), "leakage_possible 0.01: above leakage_likely 0.001"),
    (("--expect-hz", "100,-5"), "--expect-hz -5"),
    (("--expect-hz", "100,abc"), "abc"),
    (("--max-missing", "1.5"), "max_missing 1.5"),
    (("--sensor-bw-hz", "x"), "--sensor-bw-hz"),
])
def test_bad_diagnostics_options(tmp_path, args, text):
    path = write_wav(tmp_path / "b.wav", 1000, np.zeros(2000), "float32")
    proc = run_vibctl("analyze", path, "--n", 500, *args)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 2
    assert text in proc.stderr and proc.stdout == ""
