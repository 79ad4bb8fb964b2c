"""Cross-checks of vibd's windows against scipy.signal and numpy.

The samples must equal scipy.signal.get_window's, and every property that
`vibctl windows` prints must equal the same quantity computed here, in numpy,
from scipy's samples (not from ours).  Published figures (Harris 1978, Heinzel
et al. 2002) are checked with tolerances that match their printed digits.
"""
import json
import math
import os
import subprocess

import numpy as np
import pytest
import scipy.signal as ss

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(ROOT, os.environ.get("VIB_BUILD", "build"))
VIBCTL = os.path.join(BUILD, "vibctl")

COSINE = ["rectangular", "boxcar", "hann", "hamming", "blackman", "blackmanharris",
          "nuttall", "flattop"]
HFT95 = np.array([1.0, 1.9383379, 1.3045202, 0.4028270, 0.0350665])
ALL_DEFAULT = COSINE[:1] + COSINE[2:] + ["hft95", "exponential", "force"]
SIZES = [1, 2, 3, 4, 5, 6, 7, 8, 9, 16, 17, 31, 64, 100, 127, 255, 256, 1000, 1023, 4096, 65537]


def vibctl(*args, check=True):
    proc = subprocess.run([VIBCTL, "windows", *args], capture_output=True, text=True)
    if check:
        assert proc.returncode == 0, proc.stderr
    return proc


def samples(windows, n):
    args = ["--samples", "--format", "json", "--n", str(n)]
    for w in windows:
        args += ["--window", w]
    out = json.loads(vibctl(*args).stdout)
    assert [o["n"] for o in out] == [n] * len(windows)
    return [np.array(o["samples"]) for o in out]


def props(windows, n, *extra):
    args = ["--format", "json", "--n", str(n), *extra]
    for w in windows:
        args += ["--window", w]
    return json.loads(vibctl(*args).stdout)


def reference_samples(text, n):
    """scipy's samples for our text form NAME[:PARAM][,symmetric]."""
    symmetric = text.endswith(",symmetric")
    name = text.split(",")[0]
    name, _, param = name.partition(":")
    if name == "hft95":
        return ss.windows.general_cosine(n, HFT95 / HFT95.sum(), sym=symmetric)
    if name == "exponential":
        fraction = float(param or 0.01)
        span = n - 1 if symmetric else n
        # w[i] = F^(i/span) = exp(-i/tau); scipy's center=0 form needs sym=False,
        # which with center=0 is exactly exp(-i/tau) for i = 0..n-1.
        # F = 1 is the rectangular window: tau is infinite.
        tau = -span / math.log(fraction) if span and fraction < 1 else math.inf
        return ss.windows.exponential(n, center=0, tau=tau, sym=False)
    if name == "force":
        width = float(param or 0.1)
        gate = max(1, math.floor(width * n + 0.5))
        return np.r_[np.ones(gate), np.zeros(n - gate)]
    return ss.get_window(name, n, fftbins=not symmetric)


@pytest.mark.parametrize("symmetric", [False, True])
@pytest.mark.parametrize("n", SIZES)
def test_samples_match_scipy(n, symmetric):
    mode = ",symmetric" if symmetric else ""
    texts = [w + mode for w in COSINE + ["hft95", "exponential", "exponential:0.3",
                                         "exponential:1", "force", "force:0.5", "force:1"]]
    ours = samples(texts, n)
    for text, got in zip(texts, ours):
        want = reference_samples(text, n)
        assert got.shape == want.shape, text
        err = np.max(np.abs(got - want))
        assert err <= 1e-15, f"{text} n={n}: max |ours - scipy| = {err:.3g}"


def test_periodic_is_symmetric_n_plus_1_truncated():
    for name in ["hann", "flattop", "hft95", "exponential:0.2"]:
        periodic, = samples([name], 64)
        symmetric, = samples([name + ",symmetric"], 65)
        assert np.max(np.abs(periodic - symmetric[:64])) <= 1e-15, name


def test_symmetric_windows_are_exactly_symmetric():
    for w in samples([c + ",symmetric" for c in COSINE + ["hft95"]], 1001):
        assert np.array_equal(w, w[::-1])


# ---- properties, recomputed here from scipy's samples ----------------------

PAD = 64  # grid points per bin of the zero-padded numpy FFT


def parabolic_peak_db(db, k):
    """Vertex of the parabola through db[k-1..k+1] (a peak or a dip)."""
    if k <= 0 or k >= len(db) - 1:
        return db[k]
    a, b, c = db[k - 1], db[k], db[k + 1]
    denom = a - 2 * b + c
    if denom == 0:
        return b
    d = 0.5 * (a - c) / denom
    return b - 0.25 * (a - c) * d


def numpy_props(w):
    n = len(w)
    s1, s2 = w.sum(), (w * w).sum()
    r = np.abs(np.fft.rfft(w, PAD * n)) / abs(s1)
    with np.errstate(divide="ignore"):
        db = 20 * np.log10(r)
    # 3 dB: first grid point below 1/sqrt(2), linear interpolation in amplitude.
    k = int(np.argmax(r < 2 ** -0.5))
    f3 = ((k - 1) + (r[k - 1] - 2 ** -0.5) / (r[k - 1] - r[k])) / PAD
    # Scalloping: the least response over [0, 1/2] bin, the dip refined.
    half = r[: PAD // 2 + 1]
    j = int(np.argmin(half))
    worst = db[j] if j in (0, PAD // 2) else parabolic_peak_db(db, j)
    # Sidelobe: the first local minimum after 0 ends the main lobe (a flat top
    # rises first, so a minimum needs a fall before it); the maximum beyond.
    fall = r[1:-1] < r[:-2]
    rise = r[2:] > r[1:-1] * (1 + 1e-9)
    first_min = 1 + int(np.nonzero(fall & rise)[0][0])
    m = first_min + int(np.argmax(r[first_min:]))
    return {
        "coherent_gain": s1 / n,
        "nenbw_bins": n * s2 / s1 ** 2,
        "amplitude_correction": n / s1,
        "energy_correction": math.sqrt(n / s2),
        "s1": s1,
        "s2": s2,
        "bw3db_bins": 2 * f3,
        "scalloping_loss_db": -worst,
        "highest_sidelobe_db": parabolic_peak_db(db, m),
    }


PROP_WINDOWS = ALL_DEFAULT + ["exponential:0.2", "force:0.25", "hann,symmetric",
                              "blackmanharris,symmetric", "flattop,symmetric"]


@pytest.mark.parametrize("n", [256, 333, 1024])
def test_properties_match_numpy(n):
    ours = props(PROP_WINDOWS, n)
    assert [o["window"] for o in ours] == [w if w.count(":") or "," in w or w not in
                                           ("exponential", "force") else
                                           {"exponential": "exponential:0.01",
                                            "force": "force:0.1"}[w] for w in PROP_WINDOWS]
    for text, got in zip(PROP_WINDOWS, ours):
        want = numpy_props(reference_samples(text, n))
        assert got["n"] == n
        for key in ["coherent_gain", "nenbw_bins", "amplitude_correction",
                    "energy_correction", "s1", "s2"]:
            assert got[key] == pytest.approx(want[key], rel=1e-12), (text, key)
        assert got["bw3db_bins"] == pytest.approx(want["bw3db_bins"], rel=1e-4), text
        assert got["scalloping_loss_db"] == pytest.approx(want["scalloping_loss_db"],
                                                          abs=1e-3), text
        assert got["highest_sidelobe_db"] == pytest.approx(want["highest_sidelobe_db"],
                                                           abs=0.01), text
        for key in ["bw3db_bins", "scalloping_loss_db", "highest_sidelobe_db"]:
            assert math.isfinite(got[key]), (text, key)


def test_enbw_hz_follows_fs():
    for o in props(["hann", "flattop"], 256, "--fs", "51200"):
        assert o["enbw_hz"] == pytest.approx(o["nenbw_bins"] * 51200 / 256, rel=1e-15)


# ---- published figures -------------------------------------------------------

# (window, key, value, tolerance): Harris 1978 Table 1 and Heinzel et al. 2002
# (their NENBW, PSLL and "flatness", i.e. our scalloping loss).  Heinzel's 3 dB
# widths are measured at -3.0 dB, not 1/sqrt(2); the unit tests check those.
PUBLISHED = [
    ("rectangular", "nenbw_bins", 1.0, 1e-12),
    ("rectangular", "scalloping_loss_db", 3.92, 0.005),
    ("rectangular", "bw3db_bins", 0.886, 0.001),
    ("rectangular", "highest_sidelobe_db", -13.26, 0.01),
    ("hann", "nenbw_bins", 1.5, 1e-12),
    ("hann", "scalloping_loss_db", 1.42, 0.005),
    ("hann", "bw3db_bins", 1.44, 0.005),
    ("hann", "highest_sidelobe_db", -31.5, 0.05),
    ("hamming", "nenbw_bins", 1.3628, 1e-4),
    ("hamming", "scalloping_loss_db", 1.7514, 1e-3),
    ("hamming", "highest_sidelobe_db", -42.7, 0.05),
    ("blackman", "nenbw_bins", 1.7268, 1e-4),
    ("blackman", "highest_sidelobe_db", -58.1, 0.05),
    ("blackmanharris", "nenbw_bins", 2.0044, 1e-4),
    ("blackmanharris", "scalloping_loss_db", 0.83, 0.005),
    ("blackmanharris", "highest_sidelobe_db", -92.0, 0.1),
    ("nuttall", "nenbw_bins", 1.9761, 1e-4),
    ("nuttall", "scalloping_loss_db", 0.8513, 0.01),
    ("nuttall", "highest_sidelobe_db", -98.1, 0.1),
    ("hft95", "nenbw_bins", 3.8112, 1e-4),
    ("hft95", "highest_sidelobe_db", -95.0, 0.15),
]


def test_published_values():
    n = 4096  # the size docs/windows.md tabulates
    ours = {o["name"]: o for o in props(ALL_DEFAULT, n)}
    bad = [(w, k, ours[w][k], v) for w, k, v, tol in PUBLISHED if abs(ours[w][k] - v) > tol]
    assert not bad, bad
    assert ours["flattop"]["scalloping_loss_db"] < 0.02
    assert ours["hft95"]["scalloping_loss_db"] < 0.0044 + 1e-4
    for o in ours.values():
        assert o["coherent_gain"] * o["amplitude_correction"] == pytest.approx(1, rel=1e-15)


def test_rectangular_matches_dirichlet_closed_forms():
    n = 512
    o, = props(["rectangular"], n)
    # |W(1/2)| / N = 1 / (N sin(pi / 2N)), the worst case at half a bin.
    assert o["scalloping_loss_db"] == pytest.approx(20 * math.log10(n * math.sin(math.pi / (2 * n))),
                                                    abs=1e-9)


# ---- the command line -----------------------------------------------------------

@pytest.mark.parametrize("args, needle", [
    (["--n", "0"], "--n"),
    (["--n", "abc"], "'abc'"),
    (["--n", "-5"], "'-5'"),
    (["--n"], "--n needs a value"),
    (["--fs", "-1"], "'-1'"),
    (["--fs", "nan"], "'nan'"),
    (["--format", "xml"], "'xml'"),
    (["--window", "kaiser"], "unknown window 'kaiser'"),
    (["--window", "exponential:0"], "exponential"),
    (["--window", "hann:2"], "takes no parameter"),
    (["--bogus"], "'--bogus'"),
])
def test_bad_options_exit_2_with_one_line(args, needle):
    proc = vibctl(*args, check=False)
    assert proc.returncode == 2
    assert proc.stdout == ""
    assert proc.stderr.count("\n") == 1 and needle in proc.stderr, proc.stderr


def test_json_has_the_agreed_keys_for_every_window():
    out = props([], 64)
    assert [o["name"] for o in out] == ALL_DEFAULT
    keys = {"name", "n", "coherent_gain", "nenbw_bins", "bw3db_bins", "scalloping_loss_db",
            "highest_sidelobe_db", "amplitude_correction", "energy_correction"}
    for o in out:
        assert keys <= o.keys()
        assert all(math.isfinite(o[k]) for k in keys - {"name"})
        assert o["scalloping_loss_db"] >= 0 and o["highest_sidelobe_db"] < 0


def test_table_has_header_with_units_and_a_row_per_window():
    lines = vibctl("--n", "64").stdout.splitlines()
    assert "[dB]" in lines[0] and "[bins]" in lines[0]
    assert [l.split()[0] for l in lines[1:]] == ["exponential:0.01" if w == "exponential"
                                                 else "force:0.1" if w == "force" else w
                                                 for w in ALL_DEFAULT]
