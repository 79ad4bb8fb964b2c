#!/usr/bin/python3
"""What an engineer would write in Python to get the PSD of a multi-channel
recording: read the WAV with scipy.io.wavfile, then scipy.signal.welch per
channel (hann, nperseg n, the given overlap, one-sided density, no detrend,
mean of the segments: the settings vibctl analyze uses by default).

Usage: welch_scipy.py FILE.wav [--n 4096] [--overlap 0.5] [--out PSD.f64]
Prints `seconds = X` (wall time of reading the file plus every welch,
interpreter start and imports excluded), `cpu_seconds = X` (the same span in
CPU time) and `channels = C lines = L`; --out writes the PSDs as
raw little-endian float64, channel after channel."""
import argparse
import sys
import time
import warnings

import numpy as np
import scipy.io.wavfile
import scipy.signal


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("file")
    ap.add_argument("--n", type=int, default=4096)
    ap.add_argument("--overlap", type=float, default=0.5)
    ap.add_argument("--out")
    a = ap.parse_args()
    # libsndfile's float WAVs carry a fact chunk scipy does not read: harmless.
    warnings.simplefilter("ignore", scipy.io.wavfile.WavFileWarning)
    t0, c0 = time.perf_counter(), time.process_time()
    fs, data = scipy.io.wavfile.read(a.file)
    if data.ndim == 1:
        data = data[:, None]
    if data.dtype.kind in "iu":   # integer PCM: to full scale +-1, as libsndfile reads it
        data = data / float(np.iinfo(data.dtype).max + 1)
    noverlap = int(round(a.n * a.overlap))
    psds = []
    for c in range(data.shape[1]):
        x = data[:, c].astype(np.float64)
        _, p = scipy.signal.welch(x, fs=fs, window="hann", nperseg=a.n, noverlap=noverlap,
                                  detrend=False, scaling="density", average="mean")
        psds.append(p)
    seconds, cpu = time.perf_counter() - t0, time.process_time() - c0
    psd = np.stack(psds)
    if a.out:
        psd.astype("<f8").tofile(a.out)
    print(f"channels = {psd.shape[0]} lines = {psd.shape[1]}")
    print(f"seconds = {seconds:.6f}")
    print(f"cpu_seconds = {cpu:.6f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
