"""vibctl plot: every command writes a valid file of the asked-for format and
size; a known tone's peak marker lands where the axis mapping (stated in the
--emit-layout JSON) predicts, and is drawn there in the marker colour; an
aliased tone carries the aliasing badge, drawn; decays, waterfalls and the
windows picture; bad options and an unreachable daemon give clear errors.

The tones and decays are made with numpy, so the positions are predicted
from the known frequencies and amplitudes, not from what vibctl reports.
PNGs are decoded here with zlib (no imaging library)."""
import json
import os
import re
import struct
import subprocess
import zlib

import numpy as np
import pytest
import scipy.io.wavfile

import clients_daemon
from clients_daemon import VIBCTL, free_ports, vibd_client

SANITIZER_MARKS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehavior")


def vibctl(*args, timeout=120):
    r = subprocess.run([VIBCTL, *map(str, args)], capture_output=True, text=True,
                       timeout=timeout)
    for mark in SANITIZER_MARKS:
        assert mark not in r.stderr, r.stderr
    return r


def plot_ok(*args):
    r = vibctl("plot", *args)
    assert r.returncode == 0, r.stderr
    return r


# ---- reading the files back ----

def read_png(path):
    """(width, height, pixels as an h x w x 4 uint8 array, RGBA)."""
    data = open(path, "rb").read()
    assert data[:8] == b"\x89PNG\r\n\x1a\n", "not a PNG signature"
    pos, idat, ihdr = 8, b"", None
    while pos < len(data):
        length, kind = struct.unpack(">I4s", data[pos:pos + 8])
        body = data[pos + 8:pos + 8 + length]
        crc = struct.unpack(">I", data[pos + 8 + length:pos + 12 + length])[0]
        assert zlib.crc32(kind + body) & 0xFFFFFFFF == crc, f"bad CRC in {kind}"
        if kind == b"IHDR":
            ihdr = struct.unpack(">IIBBBBB", body)
        elif kind == b"IDAT":
            idat += body
        elif kind == b"IEND":
            break
        pos += 12 + length
    assert ihdr is not None, "no IHDR"
    w, h, depth, ctype, _, _, interlace = ihdr
    assert depth == 8 and ctype in (2, 6) and interlace == 0, ihdr
    bpp = 4 if ctype == 6 else 3
    raw = zlib.decompress(idat)
    stride = w * bpp
    assert len(raw) == h * (stride + 1)
    out = np.zeros((h, stride), dtype=np.uint8)
    prev = np.zeros(stride, dtype=np.int32)
    for y in range(h):
        f = raw[y * (stride + 1)]
        line = np.frombuffer(raw, dtype=np.uint8, count=stride,
                             offset=y * (stride + 1) + 1).astype(np.int32)
        cur = np.zeros(stride, dtype=np.int32)
        if f == 0:
            cur = line
        elif f == 2:
            cur = (line + prev) & 255
        else:
            for i in range(stride):   # Sub, Average, Paeth depend on the pixel to the left
                a = cur[i - bpp] if i >= bpp else 0
                b = prev[i]
                c = prev[i - bpp] if i >= bpp else 0
                if f == 1:
                    pred = a
                elif f == 3:
                    pred = (a + b) // 2
                else:
                    p = a + b - c
                    pa, pb, pc = abs(p - a), abs(p - b), abs(p - c)
                    pred = a if pa <= pb and pa <= pc else b if pb <= pc else c
                cur[i] = (line[i] + pred) & 255
        out[y] = cur
        prev = cur
    px = out.reshape(h, w, bpp)
    if bpp == 3:
        px = np.concatenate([px, np.full((h, w, 1), 255, np.uint8)], axis=2)
    return w, h, px


def png_size(path):
    data = open(path, "rb").read(33)
    assert data[:8] == b"\x89PNG\r\n\x1a\n" and data[12:16] == b"IHDR"
    return struct.unpack(">II", data[16:24])


def svg_size(path):
    text = open(path, encoding="utf-8").read(4000)
    m = re.search(r"<svg\b[^>]*>", text)
    assert m, "no <svg> root"
    root = m.group(0)
    w = re.search(r'\bwidth="([\d.]+)(px|pt)?"', root)
    h = re.search(r'\bheight="([\d.]+)(px|pt)?"', root)
    return float(w.group(1)), float(h.group(1))


def pdf_size(path):
    data = open(path, "rb").read()
    assert data.startswith(b"%PDF-1."), data[:8]
    assert data.rstrip().endswith(b"%%EOF")
    m = re.search(rb"/MediaBox\s*\[\s*0\s+0\s+([\d.]+)\s+([\d.]+)\s*\]", data)
    assert m, "no MediaBox"
    return float(m.group(1)), float(m.group(2))


def check_file(path, w, h):
    ext = os.path.splitext(str(path))[1]
    size = {".png": png_size, ".svg": svg_size, ".pdf": pdf_size}[ext](path)
    assert tuple(size) == (w, h), size


# ---- recordings ----

def write_wav(path, fs, x):
    scipy.io.wavfile.write(str(path), int(fs), np.asarray(x, dtype=np.float32))
    return path


def tone_wav(tmp_path, fs=25600, f0=1234.5, amp=0.5, seconds=2.0, name="tone.wav"):
    t = np.arange(int(fs * seconds)) / fs
    rng = np.random.default_rng(1)
    x = amp * np.sin(2 * np.pi * f0 * t + 0.4) + 1e-4 * rng.standard_normal(t.size)
    return write_wav(tmp_path / name, fs, x)


def decay_wav(tmp_path, fs=8000, fn=200.0, zeta=0.01, amp=0.8):
    """A free decay rung at 1 s and at 3 s, noise before (a hammer tap)."""
    rng = np.random.default_rng(2)
    t = np.arange(int(fs * 5)) / fs
    x = 2e-4 * rng.standard_normal(t.size)
    wd = 2 * np.pi * fn * np.sqrt(1 - zeta ** 2)
    for start in (1.0, 3.0):
        tt = t - start
        on = tt >= 0
        x[on] += amp * np.exp(-zeta * 2 * np.pi * fn * tt[on]) * np.sin(wd * tt[on])
    return write_wav(tmp_path / "decay.wav", fs, x)


def mapped(axis, v):
    """The axis mapping the layout states."""
    s = np.log10 if axis["log"] else (lambda z: z)
    return axis["p0"] + (axis["p1"] - axis["p0"]) * (s(v) - s(axis["min"])) / (
        s(axis["max"]) - s(axis["min"]))


def near_color(px, x, y, rgb, radius=2, tol=40):
    """Whether a pixel within radius of (x, y) has colour rgb (within tol)."""
    h, w, _ = px.shape
    xs = slice(max(0, int(round(x)) - radius), min(w, int(round(x)) + radius + 1))
    ys = slice(max(0, int(round(y)) - radius), min(h, int(round(y)) + radius + 1))
    d = np.abs(px[ys, xs, :3].astype(int) - np.array(rgb)).max(axis=2)
    return bool((d <= tol).any())


# ---- offline ----

@pytest.mark.parametrize("ext", ["png", "svg", "pdf"])
@pytest.mark.parametrize("size", [None, (640, 480)])
def test_offline_spectrum_file_of_the_asked_format_and_size(tmp_path, ext, size):
    wav = tone_wav(tmp_path)
    out = tmp_path / f"s.{ext}"
    args = [wav, "-o", out, "--db", "--logx"]
    if size:
        args += ["--size", f"{size[0]}x{size[1]}"]
    plot_ok(*args)
    check_file(out, *(size or (1200, 700)))


@pytest.mark.parametrize("logx,db", [(False, False), (True, True), (False, True)])
def test_a_tones_peak_lands_where_the_axis_mapping_predicts(tmp_path, logx, db):
    fs, f0, amp = 25600, 1234.5, 0.5
    wav = tone_wav(tmp_path, fs=fs, f0=f0, amp=amp)
    out, lay = tmp_path / "p.png", tmp_path / "p.json"
    args = [wav, "-o", out, "--scaling", "amplitude", "--unit", "g", "--emit-layout", lay]
    args += ["--logx"] * logx + ["--db"] * db
    plot_ok(*args)
    layout = json.loads(lay.read_text())
    assert layout["width"] == 1200 and layout["height"] == 700
    panel = layout["panels"][0]
    assert panel["kind"] == "spectrum"
    assert panel["x_axis"]["log"] is logx and panel["x_axis"]["label"] == "frequency [Hz]"
    assert panel["y_axis"]["label"] == ("amplitude [dB re 1 g]" if db else "amplitude [g]")
    top = panel["peaks"][0]
    # Predicted from the tone itself: frequency and amplitude (in dB: 20 log10).
    want_x = mapped(panel["x_axis"], f0)
    want_y = mapped(panel["y_axis"], 20 * np.log10(amp) if db else amp)
    assert abs(top["px"] - want_x) < 1.0, (top, want_x)
    assert abs(top["py"] - want_y) < 2.0, (top, want_y)
    w, h, px = read_png(out)
    assert (w, h) == (1200, 700)
    marker = layout["marker_rgb"]
    assert near_color(px, want_x, want_y, marker), "no marker colour at the predicted peak"
    # Far from the peak, at the same height, the marker colour is absent: the
    # check above can fail.
    assert not near_color(px, want_x - 60, want_y, marker, radius=3)


def test_an_aliased_tone_carries_the_aliasing_badge(tmp_path):
    fs, f_true = 8000, 5300.0            # above fs/2: sampled, it appears at 2700 Hz
    t = np.arange(fs * 2) / fs
    x = 0.5 * np.sin(2 * np.pi * f_true * t) + 1e-4 * np.random.default_rng(3).standard_normal(t.size)
    wav = write_wav(tmp_path / "alias.wav", fs, x)
    f_seen = fs - f_true

    out, lay = tmp_path / "a.png", tmp_path / "a.json"
    plot_ok(wav, "-o", out, "--emit-layout", lay, "--expect-hz", f_true, "--db", "--n", 1024)
    panel = json.loads(lay.read_text())["panels"][0]
    badges = {b["name"]: b for b in panel["badges"]}
    assert "aliasing" in badges, panel["badges"]
    b = badges["aliasing"]
    assert b["risk"] in ("possible", "likely")
    assert "5300" in b["text"] and "2700" in b["text"], b["text"]
    # The badge is drawn: most of its box holds its fill colour.
    _, _, px = read_png(out)
    box = px[int(b["y"]) + 2:int(b["y"] + b["h"]) - 2, int(b["x"]) + 2:int(b["x"] + b["w"]) - 2, :3]
    fill = np.abs(box.astype(int) - np.array(b["color"])).max(axis=2) <= 30
    assert fill.mean() > 0.5, fill.mean()
    # The tone's apparent frequency is marked with its true one.
    folds = panel["folds"]
    assert folds and abs(folds[0]["appears_hz"] - f_seen) < fs / 1024
    assert abs(folds[0]["px"] - mapped(panel["x_axis"], f_seen)) < 2
    # The same tone without the declaration: nothing says it is aliased.
    plot_ok(wav, "-o", out, "--emit-layout", lay, "--db", "--n", 1024)
    panel = json.loads(lay.read_text())["panels"][0]
    assert "aliasing" not in {b["name"] for b in panel["badges"]}, panel["badges"]


def test_multichannel_file_one_panel_per_channel(tmp_path):
    fs = 12800
    t = np.arange(fs) / fs
    x = np.stack([0.3 * np.sin(2 * np.pi * 500 * t), 0.2 * np.sin(2 * np.pi * 2000 * t)], axis=1)
    wav = write_wav(tmp_path / "two.wav", fs, x)
    lay = tmp_path / "m.json"
    plot_ok(wav, "-o", tmp_path / "m.png", "--emit-layout", lay, "--scaling", "amplitude")
    layout = json.loads(lay.read_text())
    assert [p["channel"] for p in layout["panels"]] == [0, 1]
    for p, f in zip(layout["panels"], (500, 2000)):
        assert abs(p["peaks"][0]["freq_hz"] - f) < fs / 4096 / 2
    plot_ok(wav, "-o", tmp_path / "m.png", "--emit-layout", lay, "--channel", 1)
    assert [p["channel"] for p in json.loads(lay.read_text())["panels"]] == [1]


def test_offline_waterfall_time_against_frequency_with_colour_bar(tmp_path):
    fs = 8000
    t = np.arange(fs * 4) / fs
    f_inst = 500 + 500 * t                   # a chirp 500 -> 2500 Hz
    x = 0.5 * np.sin(2 * np.pi * np.cumsum(f_inst) / fs)
    wav = write_wav(tmp_path / "chirp.wav", fs, x)
    out, lay = tmp_path / "w.png", tmp_path / "w.json"
    plot_ok(wav, "--waterfall", "-o", out, "--emit-layout", lay, "--n", 512, "--overlap", 0.5,
            "--unit", "g")
    layout = json.loads(lay.read_text())
    panel = layout["panels"][0]
    assert panel["kind"] == "waterfall"
    assert panel["columns"] == 1 + (4 * fs - 512) // 256
    assert panel["x_axis"]["label"] == "time [s]" and panel["y_axis"]["label"] == "frequency [Hz]"
    assert panel["colorbar"]["label"] == "PSD [dB re 1 g²/Hz]"
    w, h, px = read_png(out)
    # The chirp is the brightest thing in each column: at t = 2 s, 1500 Hz.
    x2 = mapped(panel["x_axis"], 2.0)
    col = px[int(panel["plot"]["y"]) + 1:int(panel["plot"]["y"] + panel["plot"]["h"]) - 1, int(x2), :3]
    bright = col.astype(int).sum(axis=1).argmax() + int(panel["plot"]["y"]) + 1
    assert abs(bright - mapped(panel["y_axis"], 1500.0)) < 6
    # The colour bar runs viridis from bottom (0x440154) to top (0xfde725).
    cb = panel["colorbar"]
    cx = int(cb["x"] + cb["w"] / 2)
    assert np.abs(px[int(cb["y"] + cb["h"]) - 2, cx, :3].astype(int) - [68, 1, 84]).max() < 12
    assert np.abs(px[int(cb["y"]) + 2, cx, :3].astype(int) - [253, 231, 37]).max() < 12


def test_offline_damping_one_panel_per_mode(tmp_path):
    fn, zeta = 200.0, 0.01
    wav = decay_wav(tmp_path, fn=fn, zeta=zeta)
    for ext in ("png", "svg", "pdf"):
        out, lay = tmp_path / f"d.{ext}", tmp_path / "d.json"
        plot_ok("damping", wav, "-o", out, "--emit-layout", lay, "--size", "1000x600")
        check_file(out, 1000, 600)
    layout = json.loads(lay.read_text())
    panels = layout["panels"]
    assert panels and panels[0]["kind"] == "damping"
    assert abs(panels[0]["fn_hz"] - fn) < 0.01 * fn
    assert panels[0]["peaks"] >= 3                   # the picked peaks are drawn
    assert panels[0]["x_axis"]["min"] == 0
    assert panels[0]["y_axis"]["label"] == "signal [FS]"
    box = panels[0]["box"]
    assert box["w"] > 100 and box["h"] > 60


def test_offline_damping_without_a_decay_says_so(tmp_path):
    wav = tone_wav(tmp_path)
    r = vibctl("plot", "damping", wav, "-o", tmp_path / "d.png")
    assert r.returncode == 1
    assert f"no decay event found in {wav}" in r.stderr, r.stderr
    assert not (tmp_path / "d.png").exists()


@pytest.mark.parametrize("ext", ["png", "svg", "pdf"])
def test_windows_picture(tmp_path, ext):
    out, lay = tmp_path / f"win.{ext}", tmp_path / "win.json"
    plot_ok("windows", "-o", out, "--emit-layout", lay)
    check_file(out, 1200, 700)
    panels = json.loads(lay.read_text())["panels"]
    names = [p["window"] for p in panels]
    assert names == ["rectangular", "hann", "hamming", "blackman", "blackmanharris", "nuttall",
                     "flattop", "hft95"]
    # The sidelobes drawn are the windows' own (closed forms: rectangular
    # -13.26 dB, hann -31.47 dB).
    assert abs(panels[0]["highest_sidelobe_db"] + 13.26) < 0.05
    assert abs(panels[1]["highest_sidelobe_db"] + 31.47) < 0.05
    r = plot_ok("windows", "-o", out, "--emit-layout", lay, "--window", "hann", "--window",
                "flattop", "--size", "800x400")
    check_file(out, 800, 400)
    assert [p["window"] for p in json.loads(lay.read_text())["panels"]] == ["hann", "flattop"]


@pytest.mark.parametrize("args,status,message", [
    (["windows"], 2, "no output file given"),
    (["windows", "-o", "x.jpg"], 2, "-o x.jpg: the extension must be .png, .svg or .pdf"),
    (["windows", "-o", "x.png", "--size", "10x10"], 2, "--size width"),
    (["windows", "-o", "x.png", "--size", "big"], 2, "--size 'big'"),
    (["windows", "-o", "x.png", "--bogus"], 2, "unknown option '--bogus'"),
    (["windows", "-o", "x.png", "--window", "nope"], 2, "nope"),
    (["windows", "-o", "x.png", "--waterfall"], 2, "--waterfall goes with spectra"),
    (["spectrum", "-o", "x.png"], 2, "no channel given"),
    (["spectrum", "ch", "-o", "x.png", "--n", "1024"], 2,
     "--n is an analysis option of offline plots"),
    (["spectrum", "bad name!", "-o", "x.png"], 2, "channel"),
    ([], 2, "nothing to plot"),
    (["no/such/file.wav", "-o", "x.png"], 1, "no/such/file.wav: no such file"),
])
def test_bad_command_lines(tmp_path, args, status, message):
    r = subprocess.run([VIBCTL, "plot", *args], capture_output=True, text=True, cwd=tmp_path,
                       timeout=30)
    assert r.returncode == status, (r.returncode, r.stderr)
    assert r.stderr.startswith("vibctl plot: ") and message in r.stderr, r.stderr
    assert not (tmp_path / "x.png").exists()


def test_bad_analysis_options_and_data(tmp_path):
    wav = tone_wav(tmp_path, seconds=0.5)
    for args, status, message in [
            (["--channel", "3"], 1, "--channel 3: "),
            (["--n", "1048576"], 1, "--n 1048576: longer than"),
            (["--window", "triangle"], 2, "triangle"),
            (["--expect-hz", "-5"], 2, "--expect-hz -5"),
            (["--db-range", "0"], 2, "--db-range 0"),
            (["--fmin", "100", "--fmax", "50"], 2, "--fmax 50 must exceed --fmin 100")]:
        r = vibctl("plot", wav, "-o", tmp_path / "x.png", *args)
        assert r.returncode == status, (args, r.stderr)
        assert message in r.stderr, (args, r.stderr)
    r = vibctl("plot", wav, "-o", tmp_path / "no/such/dir/x.png")
    assert r.returncode == 1 and "no/such/dir/x.png" in r.stderr, r.stderr


def test_an_unreachable_daemon_is_exit_2_naming_the_endpoint(tmp_path):
    (port,) = free_ports(1)
    for args in (["spectrum", "x"], ["spectrum", "x", "--waterfall"], ["damping", "x"]):
        r = vibctl("-e", f"tcp://127.0.0.1:{port}", "--timeout", 300, "plot", *args,
                   "-o", tmp_path / "x.png")
        assert r.returncode == 2, r.stderr
        assert f"tcp://127.0.0.1:{port}" in r.stderr and "vibctl plot" in r.stderr, r.stderr
        assert not (tmp_path / "x.png").exists()


# ---- from the daemon ----

@pytest.fixture
def daemon(tmp_path):
    d = clients_daemon.start(tmp_path)
    yield d
    d.stop()


def spectra_of(daemon, name, count):
    def done():
        try:
            chans = {c["name"]: c for c in daemon.client.list()}
        except vibd_client.NoDaemon:     # a slow answer on a loaded machine: ask again
            return None
        return chans if chans.get(name, {}).get("spectra", 0) >= count else None
    return daemon.wait_for(f"{count} spectra of {name}", done)


def test_daemon_spectrum_and_waterfall(daemon, tmp_path):
    fs, f0, amp = 25600.0, 3210.0, 0.4
    t = np.arange(int(fs * 3)) / fs
    vibd_client.send_samples(["tone"], fs, amp * np.sin(2 * np.pi * f0 * t),
                             endpoint=daemon.ingest, unit="g")
    spectra_of(daemon, "tone", 4)
    out, lay = tmp_path / "s.png", tmp_path / "s.json"
    r = daemon.vibctl("-e", daemon.query, "plot", "spectrum", "tone", "-o", str(out),
                      "--emit-layout", str(lay), "--db")
    assert r.returncode == 0, r.stderr
    layout = json.loads(lay.read_text())
    panel = layout["panels"][0]
    assert panel["y_axis"]["label"] == "amplitude [dB re 1 g]"
    top = panel["peaks"][0]
    want_x = mapped(panel["x_axis"], f0)
    want_y = mapped(panel["y_axis"], 20 * np.log10(amp))
    assert abs(top["px"] - want_x) < 1 and abs(top["py"] - want_y) < 2, top
    _, _, px = read_png(out)
    assert near_color(px, want_x, want_y, layout["marker_rgb"])

    out = tmp_path / "w.svg"
    r = daemon.vibctl("-e", daemon.query, "plot", "spectrum", "tone", "--waterfall", "-n", "8",
                      "-o", str(out), "--emit-layout", str(lay))
    assert r.returncode == 0, r.stderr
    check_file(out, 1200, 700)
    panel = json.loads(lay.read_text())["panels"][0]
    assert panel["kind"] == "waterfall" and 2 <= panel["columns"] <= 8

    r = daemon.vibctl("-e", daemon.query, "plot", "spectrum", "nope", "-o", str(tmp_path / "n.png"))
    assert r.returncode == 1 and "unknown channel 'nope'" in r.stderr, r.stderr
    assert not (tmp_path / "n.png").exists()


def test_daemon_damping(daemon, tmp_path):
    fs, fn, zeta = 8000.0, 150.0, 0.02
    rng = np.random.default_rng(4)
    t = np.arange(int(fs * 3)) / fs
    x = 1e-4 * rng.standard_normal(t.size)
    on = t >= 1.0
    tt = t[on] - 1.0
    x[on] += 0.8 * np.exp(-zeta * 2 * np.pi * fn * tt) * np.sin(2 * np.pi * fn * np.sqrt(1 - zeta ** 2) * tt)
    vibd_client.send_samples(["beam"], fs, x, endpoint=daemon.ingest, unit="g")
    out, lay = tmp_path / "d.png", tmp_path / "d.json"

    def plotted():
        r = daemon.vibctl("-e", daemon.query, "plot", "damping", "beam", "-o", str(out),
                          "--emit-layout", str(lay))
        if r.returncode == 0:
            return r
        assert "no decay event on channel 'beam' yet" in r.stderr or "unknown channel" in r.stderr, r.stderr
        return None
    daemon.wait_for("a decay event on beam", plotted)
    check_file(out, 1200, 700)
    panels = json.loads(lay.read_text())["panels"]
    assert panels and abs(panels[0]["fn_hz"] - fn) < 0.01 * fn
    assert panels[0]["y_axis"]["label"] == "signal [g]"     # the channel's unit, from list
