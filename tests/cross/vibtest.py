"""Helpers for the cross-checks of vibctl against scipy: running the built
vibctl, writing test recordings, and reading them back as libsndfile does."""
import json
import os
import subprocess

import numpy as np
import scipy.io.wavfile

REPO = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
BUILD = os.path.join(REPO, os.environ.get("VIB_BUILD", "build"))
VIBCTL = os.path.join(BUILD, "vibctl")

SANITIZER_MARKS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehaviorSanitizer")


def run_vibctl(*args, timeout=300):
    return subprocess.run([VIBCTL, *map(str, args)], capture_output=True, text=True,
                          timeout=timeout)


def assert_no_sanitizer_report(proc):
    for mark in SANITIZER_MARKS:
        assert mark not in proc.stderr, proc.stderr


def analyze(path, *args):
    """vibctl analyze in JSON; asserts success and a silent stderr."""
    proc = run_vibctl("analyze", path, *args)
    assert_no_sanitizer_report(proc)
    assert proc.returncode == 0, proc.stderr
    assert proc.stderr == "", proc.stderr
    return json.loads(proc.stdout)


def write_wav(path, fs, x, dtype):
    """x in +-1 full scale -> a WAV of dtype (float32, float64 or int16)."""
    x = np.asarray(x)
    if dtype == "int16":
        data = np.clip(np.round(x * 32768.0), -32768, 32767).astype(np.int16)
    else:
        data = x.astype(dtype)
    scipy.io.wavfile.write(str(path), fs, data)
    return path


def read_wav(path):
    """(fs, frames x channels float64), normalised as libsndfile normalises."""
    fs, data = scipy.io.wavfile.read(str(path))
    if data.dtype == np.int16:
        x = data / 32768.0
    elif data.dtype == np.int32:
        x = data / 2147483648.0
    elif data.dtype == np.uint8:
        x = (data.astype(np.float64) - 128.0) / 128.0
    else:
        x = data.astype(np.float64)
    if x.ndim == 1:
        x = x[:, None]
    return fs, x


def make_signal(fs, frames, channels, seed):
    """Tones between bins plus noise, different per channel."""
    rng = np.random.default_rng(seed)
    t = np.arange(frames) / fs
    cols = []
    for c in range(channels):
        f1 = fs * (0.0517 + 0.013 * c)
        f2 = fs * (0.2311 + 0.021 * c)
        cols.append(0.4 * np.sin(2 * np.pi * f1 * t + 0.3 * c)
                    + 0.05 * np.cos(2 * np.pi * f2 * t)
                    + 0.02 * rng.standard_normal(frames))
    return np.stack(cols, axis=1)


def assert_rel_close(values, ref, tol=1e-9):
    """|values - ref| <= tol times the largest |ref| (the cross-check's measure)."""
    values = np.asarray(values, dtype=np.float64)
    ref = np.asarray(ref, dtype=np.float64)
    assert values.shape == ref.shape, (values.shape, ref.shape)
    scale = np.max(np.abs(ref))
    err = np.max(np.abs(values - ref))
    assert err <= tol * scale, f"max error {err:.3g} = {err / scale:.3g} of the largest value"


def first_line(text):
    return text.splitlines()[0] if text else ""

