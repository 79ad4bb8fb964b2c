"""A FLAC whose header does not state its length (what a FLAC recording looks
like after its writer was killed) is read through, not called truncated."""
import subprocess

import numpy as np

from vibtest import analyze


def make_flac_of_unknown_length(tmp_path, fs=8000, seconds=2, f=1000):
    flac = tmp_path / "t.flac"
    subprocess.run(["sox", "-n", "-r", str(fs), "-b", "16", str(flac), "synth", str(seconds),
                    "sine", str(f), "vol", "0.5"], check=True, capture_output=True)
    b = bytearray(flac.read_bytes())
    assert b[:4] == b"fLaC" and (b[4] & 0x7F) == 0   # STREAMINFO comes first
    # STREAMINFO's 36-bit total sample count (0 = unknown) starts in the low
    # nibble of its byte 13: byte 8 + 13 of the file.
    assert (b[21] & 0x0F) or any(b[22:26])
    b[21] &= 0xF0
    b[22:26] = b"\0\0\0\0"
    out = tmp_path / "unknown.flac"
    out.write_bytes(b)
    return out


def test_flac_of_unknown_length_is_analysed_whole(tmp_path):
    path = make_flac_of_unknown_length(tmp_path)
    d = analyze(str(path), "--scaling", "amplitude", "--peaks", "1")
    assert d["diagnostics"]["samples"] == 16000
    assert abs(d["peaks"][0]["freq_hz"] - 1000) < 0.05
    assert abs(d["peaks"][0]["value"] - 0.5) < 0.01
