"""Blocks with missing samples (NaN runs in a float WAV) through vibctl analyze,
against a per-line weighted least-squares fit solved here by numpy.linalg.lstsq
(docs/gaps.md), and the issue's accuracy target against zero-filling."""
import json

import numpy as np
import pytest
import scipy.signal

from vibtest import analyze, assert_no_sanitizer_report, assert_rel_close, run_vibctl, write_wav

FLOOR = 1e-2   # the documented floor on a line's smallest eigenvalue, times sum(w)


def window(name, n):
    """The periodic window as docs/windows.md defines it."""
    if name.startswith("exponential"):
        frac = float(name.split(":")[1])
        return frac ** (np.arange(n) / n)
    if name.startswith("force"):
        w = np.zeros(n)
        w[: max(1, int(np.floor(float(name.split(":")[1]) * n + 0.5)))] = 1.0
        return w
    return scipy.signal.get_window(name, n, fftbins=True)


def gapped_ls_block(x, w, fs, detrend):
    """One block's psd by the definition: for each line k, the weighted least-
    squares fit theta of a cos + b sin over the present samples (lstsq on the
    sqrt(w)-scaled design; Tikhonov rows where the normal matrix's smallest
    eigenvalue is below FLOOR sum(w)), mapped back as c = (2/N)(r + D theta),
    D the missing samples' normal matrix (= (2/N) M_full theta unregularised)."""
    n = len(x)
    i = np.arange(n)
    present = np.isfinite(x)
    y = np.where(present, x, 0.0)
    if detrend == "mean":
        y = np.where(present, y - y[present].mean(), 0.0)
    elif detrend == "linear":
        slope, icpt = np.polyfit(i[present], y[present], 1)
        y = np.where(present, y - (slope * i + icpt), 0.0)
    s2 = np.sum(w * w)
    out = np.empty(n // 2 + 1)
    for k in range(n // 2 + 1):
        edge = k == 0 or 2 * k == n
        ph = 2 * np.pi * ((k * i) % n) / n
        phi = np.stack([np.cos(ph)] if edge else [np.cos(ph), np.sin(ph)], axis=1)
        sw = np.sqrt(w[present])[:, None]
        a = sw * phi[present]
        m = a.T @ a
        lmin = np.linalg.eigvalsh(m)[0]
        if lmin < FLOOR * w.sum():
            a = np.vstack([a, np.sqrt(FLOOR * w.sum() - lmin) * np.eye(a.shape[1])])
        rhs = np.concatenate([sw[:, 0] * y[present], np.zeros(a.shape[0] - present.sum())])
        theta = np.linalg.lstsq(a, rhs, rcond=None)[0]
        r = phi.T @ (w * y)
        d = (phi[~present] * w[~present, None]).T @ phi[~present]
        c = (r + d @ theta) * (1.0 if edge else 2.0) / n
        out[k] = np.sum(c * c) * n * n / (fs * s2) / (1.0 if edge else 2.0)
    return out


def punch(rng, x, frac, maxrun):
    """NaN runs of 1..maxrun until frac of x is missing."""
    x = x.copy()
    target = int(round(frac * len(x)))
    while np.count_nonzero(np.isnan(x)) < target:
        at = rng.integers(len(x))
        x[at: at + rng.integers(1, maxrun + 1)] = np.nan
    return x


def signal(rng, fs, frames):
    t = np.arange(frames) / fs
    return (0.3 + 0.5 * np.sin(2 * np.pi * 0.0613 * fs * t + 0.2)
            + 0.1 * np.cos(2 * np.pi * 0.2217 * fs * t) + 0.02 * rng.standard_normal(frames))


@pytest.mark.parametrize("win", ["hann", "boxcar", "blackmanharris", "exponential:0.01",
                                 "force:0.3"])
@pytest.mark.parametrize("n,detrend", [(256, "none"), (255, "linear"), (300, "mean")])
def test_gapped_blocks_equal_weighted_lstsq(tmp_path, win, n, detrend):
    fs = 4096
    rng = np.random.default_rng(n + len(win))
    hop = n - int(np.floor(0.5 * n + 0.5))   # the analyser rounds half away from zero
    frames = n + 6 * hop
    x = signal(rng, fs, frames)
    for s in range(0, frames - hop + 1, 3 * hop):   # every third hop: some blocks full
        x[s: s + hop] = punch(rng, x[s: s + hop], 0.04, 16)
    x[n // 3: n // 3 + 30] = np.nan          # one longer run, still under 0.2 of a block
    path = write_wav(tmp_path / "gaps.wav", fs, x, "float64")
    out = analyze_quiet(path, "--n", n, "--window", win, "--detrend", detrend,
                        "--fftw-check", 1)
    w = window(win, n)
    blocks = [x[s: s + n] for s in range(0, frames - n + 1, hop)]
    missing = [np.count_nonzero(~np.isfinite(b)) for b in blocks]
    assert all(m <= 0.2 * n for m in missing), missing
    gapped = sum(m > 0 for m in missing)
    assert 0 < gapped < len(blocks)
    d = out["diagnostics"]
    assert d["blocks_analysed"] == len(blocks) and d["blocks_gapped"] == gapped
    assert d["blocks_skipped"] == 0
    assert d["dft_check"]["checked"] == len(blocks) and d["dft_check"]["max_rel_err"] < 1e-12
    ref = np.mean([gapped_ls_block(b, w, fs, detrend) for b in blocks], axis=0)
    assert_rel_close(out["values"], ref, tol=1e-9)


def test_blocks_over_max_missing_are_skipped(tmp_path):
    fs, n = 4096, 256
    rng = np.random.default_rng(3)
    x = signal(rng, fs, 4 * n)
    x[n: n + 80] = np.nan                    # block 1 misses 31%
    x[2 * n + 10: 2 * n + 20] = np.nan       # block 2 misses 4%
    path = write_wav(tmp_path / "skip.wav", fs, x, "float64")
    w = window("hann", n)
    out = analyze_quiet(path, "--n", n, "--overlap", 0)
    d = out["diagnostics"]
    assert d["blocks_analysed"] == 3 and d["blocks_gapped"] == 1 and d["blocks_skipped"] == 1
    blocks = [x[0:n], x[2 * n: 3 * n], x[3 * n:]]
    assert_rel_close(out["values"],
                     np.mean([gapped_ls_block(b, w, fs, "none") for b in blocks], axis=0))
    # A higher max_missing fits it instead; 0 skips every gapped block.
    out = analyze_quiet(path, "--n", n, "--overlap", 0, "--max-missing", 0.4)
    assert out["diagnostics"]["blocks_gapped"] == 2 and out["diagnostics"]["blocks_skipped"] == 0
    out = analyze_quiet(path, "--n", n, "--overlap", 0, "--max-missing", 0)
    assert out["diagnostics"]["blocks_analysed"] == 2
    assert out["diagnostics"]["blocks_skipped"] == 2


def analyze_quiet(path, *args):
    """vibctl analyze where a warning about the NaN samples is expected."""
    proc = run_vibctl("analyze", path, *args)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 0, proc.stderr
    assert "non-finite samples" in proc.stderr
    return json.loads(proc.stdout)


def test_three_percent_missing_target(tmp_path):
    """The issue's target: 3% of the samples missing in random runs of 1..16,
    a tone's peak value within 1% of the gap-free result, where zero-filling
    is off by 3-5% (on average: less where the gaps fall on the window's
    tails)."""
    fs, n = 10000, 4096
    rng = np.random.default_rng(4)
    ls_err, zero_err = [], []
    for trial in range(8):
        f = fs / n * (200 + 1500 * rng.random())
        t = np.arange(n) / fs
        x = 1.5 * np.sin(2 * np.pi * f * t + 2 * np.pi * rng.random()) \
            + 1e-3 * rng.standard_normal(n)
        g = punch(rng, x, 0.03, 16)
        z = np.where(np.isfinite(g), g, 0.0)
        args = ("--n", n, "--scaling", "amplitude", "--peaks", 1)
        peak = {}
        for name, data in (("ref", x), ("ls", g), ("zero", z)):
            path = write_wav(tmp_path / f"{name}{trial}.wav", fs, data, "float64")
            out = analyze_quiet(path, *args) if name == "ls" else analyze(path, *args)
            peak[name] = out["peaks"][0]["value"]
            assert abs(out["peaks"][0]["freq_hz"] - f) < fs / n
        ls_err.append(abs(peak["ls"] / peak["ref"] - 1))
        zero_err.append(abs(peak["zero"] / peak["ref"] - 1))
    print(f"LS worst {100 * max(ls_err):.3f}%, zero-fill mean {100 * np.mean(zero_err):.2f}%")
    assert max(ls_err) < 0.01
    assert np.mean(zero_err) > 0.02 and np.mean(zero_err) - np.mean(ls_err) > 0.02
