"""vibctl plot FILE takes the analysis options of vibctl analyze (one table:
clients/common/analysis_opts.c): every option analyze's help lists is in
plot's, is accepted by plot, and means the same there: the diagnostics'
thresholds put the same verdict on plot's badges as on analyze's JSON, and a
bad threshold is refused by both with the same message."""
import json
import re

import numpy as np
import pytest
import scipy.io.wavfile

from test_plot import plot_ok, vibctl

FS, N = 8000, 4096
# Analyze's own options, not analysis options: output, channel choice and
# how many threads run it (the same result whatever the count).
ANALYZE_ONLY = {"--format", "--spectrum", "--help", "--channel", "--threads"}


@pytest.fixture
def half_bin_wav(tmp_path):
    """A tone half-way between two lines of a 4096-point spectrum: leaks."""
    t = np.arange(2 * FS) / FS
    path = tmp_path / "half.wav"
    scipy.io.wavfile.write(path, FS, (0.5 * np.sin(2 * np.pi * 512.5 * FS / N * t))
                           .astype(np.float32))
    return path


def options_in(text):
    return set(re.findall(r"(?<![\w-])--[a-z][a-z0-9-]*", text))


def test_plot_lists_every_analysis_option_of_analyze():
    analyze = options_in(vibctl("analyze", "--help").stdout) - ANALYZE_ONLY
    plot = options_in(vibctl("plot", "--help").stdout)
    assert len(analyze) >= 20, sorted(analyze)
    assert analyze <= plot, sorted(analyze - plot)


def badges(layout):
    return {b["name"]: b["risk"] for b in json.loads(layout.read_text())["panels"][0]["badges"]}


@pytest.mark.parametrize("possible,likely", [(0.1, 0.5), (0.3, 0.5), (0.01, 0.05)])
def test_leakage_thresholds_give_plot_the_verdict_analyze_gives(tmp_path, half_bin_wav,
                                                                possible, likely):
    opts = ["--window", "rectangular", "--leakage-possible", possible, "--leakage-likely",
            likely]
    r = vibctl("analyze", half_bin_wav, *opts)
    assert r.returncode == 0, r.stderr
    leak = json.loads(r.stdout)["diagnostics"]["leakage"]
    # The verdict follows from the score and the thresholds given, not from
    # analyze's own verdict.
    score = leak["score"]
    want = "likely" if score > likely else "possible" if score > possible else "none"
    assert leak["risk"] == want, leak
    out, lay = tmp_path / "x.png", tmp_path / "x.json"
    plot_ok(half_bin_wav, "-o", out, "--emit-layout", lay, *opts)
    assert badges(lay).get("leakage", "none") == want, badges(lay)


def test_no_diagnostics_removes_plot_badges(tmp_path, half_bin_wav):
    out, lay = tmp_path / "x.png", tmp_path / "x.json"
    plot_ok(half_bin_wav, "-o", out, "--emit-layout", lay, "--window", "rectangular")
    assert badges(lay).get("leakage") == "likely", badges(lay)
    plot_ok(half_bin_wav, "-o", out, "--emit-layout", lay, "--window", "rectangular",
            "--no-diagnostics")
    assert badges(lay) == {}, badges(lay)


@pytest.mark.parametrize("args,message", [
    (["--alias-edge", "2"], "alias_edge 2"),
    (["--leakage-likely", "0.001"], "leakage_possible 0.01: above leakage_likely 0.001"),
    (["--gap-energy-likely", "x"], "--gap-energy-likely 'x'"),
    (["--no-diagnostics=1"], None),
])
def test_bad_thresholds_are_refused_alike(tmp_path, half_bin_wav, args, message):
    a = vibctl("analyze", half_bin_wav, *args)
    p = vibctl("plot", half_bin_wav, "-o", tmp_path / "x.png", *args)
    assert a.returncode == 2 and p.returncode == 2, (a.stderr, p.stderr)
    if message:
        assert message in a.stderr and message in p.stderr, (a.stderr, p.stderr)
        assert a.stderr.replace("vibctl analyze: ", "") == p.stderr.replace("vibctl plot: ", "")
    assert not (tmp_path / "x.png").exists()
