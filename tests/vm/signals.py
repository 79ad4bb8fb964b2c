"""The VM suite's test signals and the vibd config that reads them, made on
the host at image-build time (numpy); the checker (check.py) takes its
expectations from the same constants.

All logs are `candump -l` text; canplayer sends them at their timestamps.
  phase A (scenarios 1-5, 7; one log, both interfaces, 2 s):
    0x181 vcan0  classic, counter byte 0 + 3 x i16le: tones 200 Hz 0.5 g, 612 Hz 0.2 g
    0x281 vcan1  FD ##1, 64 bytes, counter byte 0 + 31 x i16le: 300 Hz 0.4 g, 800 Hz 0.1 g
    0x200 vcan0  DBC 4|12@0- (0.01,-5): big-endian signed, -8 + 10 sin(2 pi 32 t)
    0x201 vcan0  DBC 10|16@1- (0.001,2): little-endian signed, counter in byte 7,
                 3 + 20 sin(2 pi 48 t)
    0x182 vcan0  classic, counter + 3 x i16le, 128 Hz 0.3 g at 1024 Hz, frames 100..103 and
                 400..403 left out (two counter gaps of 12 samples: a stitch would be a
                 phase jump of pi)
  phase B (scenario 6): more of 0x181 on vcan0 before the link goes down (b1) and after it
  comes back (b2), and 0x281 on vcan1 all the while (b_fd).
The bits of a DBC frame that are not the signal's are random: a decoder that reads past its
bits shows it."""
import numpy as np

T0 = 1765000000            # log time of the first frame (Unix s); canplayer only uses differences
SCALE = 2.0 ** -15         # counts -> g, exact in the config text
N = 512
K = 2                      # linear:2
ANALYSIS = {"n": N, "window": "hann", "overlap": 0.5, "scaling": "amplitude",
            "average": f"linear:{K}", "detrend": "none", "peaks": 5, "fftw_check": 10,
            "history": 64}

# name: can id, interface, fs, samples per frame, tones [(Hz, amplitude)], seconds
PACKED = {
    "tones": dict(can_id=0x181, ifname="vcan0", fs=2048.0, spf=3, fd=False,
                  tones=[(200.0, 0.5), (612.0, 0.2)], seconds=2.0),
    "fdtones": dict(can_id=0x281, ifname="vcan1", fs=2048.0, spf=31, fd=True,
                    tones=[(300.0, 0.4), (800.0, 0.1)], seconds=2.0),
    "drops": dict(can_id=0x182, ifname="vcan0", fs=1024.0, spf=3, fd=False,
                  tones=[(128.0, 0.3)], seconds=2.0),
}
DROP_SKIP = set(range(100, 104)) | set(range(400, 404))
DROP_GAPS = 2

# DBC-style single signals: one value per frame.
SIGNALS = {
    "sigbe": dict(can_id=0x200, start_bit=4, length=12, byte_order="big", signed=True,
                  factor=0.01, offset=-5.0, seq_byte=-1, fs=256.0, n=64,
                  dc=-8.0, tone=(32.0, 10.0), seconds=2.0),
    "sigle": dict(can_id=0x201, start_bit=10, length=16, byte_order="little", signed=True,
                  factor=0.001, offset=2.0, seq_byte=7, fs=256.0, n=64,
                  dc=3.0, tone=(48.0, 20.0), seconds=2.0),
}

# Scenario 5: cangen floods of ids no channel maps (same id in another format included).
FLOODS = [
    ("555", ["-I", "555", "-L", "8", "-g", "1", "-n", "1200"]),
    ("eff181", ["-e", "-I", "181", "-L", "8", "-g", "1", "-n", "1200"]),   # 29-bit 0x181
    ("rtr181", ["-R", "-I", "181", "-g", "2", "-n", "600"]),               # remote 0x181
]
FLOOD_FRAMES = 1200 + 1200 + 600

# Scenario 6.
B1_SECONDS = 0.8           # 0x181 before the link goes down
B2_SECONDS = 1.6           # 0x181 after it is back
BFD_SECONDS = 12.0         # 0x281 on vcan1 throughout (stopped at the end of phase B)
OUTAGE_FRAMES = 227        # 681 samples: 200 Hz and 612 Hz both ~pi out of phase
WAV = dict(fs=2048.0, tone=(100.0, 0.5), seconds=1.0)   # a file source, looped


def stamp(t_s):
    ns = round(t_s * 1e9)
    sec, rem = divmod(ns, 10**9)
    return f"({sec}.{rem // 1000:06d})"


def packed_samples(p, count, start=0):
    """int16 counts of the tones, sample index start..start+count-1."""
    t = (start + np.arange(count)) / p["fs"]
    x = sum(a * np.sin(2 * np.pi * f * t) for f, a in p["tones"])
    return np.round(x / SCALE).astype("<i2")


def packed_lines(name, seconds=None, t_offset=0.0, skip=(), first_frame=0):
    """(time, line) for the frames of a packed channel; frame k carries
    counter k mod 256 and samples k*spf ..."""
    p = PACKED[name]
    spf = p["spf"]
    frames = int(np.ceil((seconds or p["seconds"]) * p["fs"] / spf))
    x = packed_samples(p, frames * spf, first_frame * spf)
    out = []
    for j in range(frames):
        k = first_frame + j
        if k in skip:
            continue
        payload = bytes([k % 256]) + x[j * spf:(j + 1) * spf].tobytes()
        payload += bytes((64 if p["fd"] else 8) - len(payload))
        t = T0 + t_offset + j * spf / p["fs"]
        sep = "##1" if p["fd"] else "#"
        out.append((t, f"{stamp(t)} {p['ifname']} {p['can_id']:03X}{sep}{payload.hex().upper()}"))
    return out


def dbc_insert(data, raw, start_bit, length, byte_order):
    """raw (an unsigned length-bit value) into the bit field of data, DBC
    sawtooth numbering (docs/can.md); written independently of lib/."""
    bits = []                     # positions, from the signal's LSB up
    if byte_order == "little":
        bits = [start_bit + i for i in range(length)]
    else:                         # start_bit is the MSB; walk down the sawtooth
        pos = start_bit
        seq = []
        for _ in range(length):
            seq.append(pos)
            pos = pos + 15 if pos % 8 == 0 else pos - 1
        bits = seq[::-1]
    for i, pos in enumerate(bits):
        byte, bit = divmod(pos, 8)
        if (raw >> i) & 1:
            data[byte] |= 1 << bit
        else:
            data[byte] &= ~(1 << bit) & 0xFF


def signal_values(s, count):
    t = np.arange(count) / s["fs"]
    f, a = s["tone"]
    return s["dc"] + a * np.sin(2 * np.pi * f * t)


def signal_lines(name, rng):
    s = SIGNALS[name]
    count = int(s["seconds"] * s["fs"])
    phys = signal_values(s, count)
    raw = np.round((phys - s["offset"]) / s["factor"]).astype(np.int64)
    lo, hi = -(1 << (s["length"] - 1)), (1 << (s["length"] - 1)) - 1
    assert raw.min() >= lo and raw.max() <= hi, name
    out = []
    for k in range(count):
        data = bytearray(rng.integers(0, 256, 8, dtype=np.uint8).tobytes())
        dbc_insert(data, int(raw[k]) & ((1 << s["length"]) - 1), s["start_bit"], s["length"],
                   s["byte_order"])
        if s["seq_byte"] >= 0:
            data[s["seq_byte"]] = k % 256
        t = T0 + k / s["fs"] + 0.0001   # not on the same stamps as the packed frames
        out.append((t, f"{stamp(t)} vcan0 {s['can_id']:03X}#{bytes(data).hex().upper()}"))
    return out


def merge(*parts):
    lines = sorted((t, i, line) for i, part in enumerate(parts) for t, line in part)
    return "".join(line + "\n" for _t, _i, line in lines)


def phase_a_log():
    rng = np.random.default_rng(5)
    return merge(packed_lines("tones"), packed_lines("fdtones"),
                 packed_lines("drops", skip=DROP_SKIP),
                 signal_lines("sigbe", rng), signal_lines("sigle", rng))


def frames_of(name, seconds=None):
    p = PACKED[name]
    return int(np.ceil((seconds or p["seconds"]) * p["fs"] / p["spf"]))


def expected_phase_a():
    """Mapped frames per interface, frames per channel."""
    sig = {n: int(s["seconds"] * s["fs"]) for n, s in SIGNALS.items()}
    per = {"tones": frames_of("tones"), "fdtones": frames_of("fdtones"),
           "drops": frames_of("drops") - len(DROP_SKIP), **sig}
    return {"vcan0": per["tones"] + per["drops"] + sig["sigbe"] + sig["sigle"],
            "vcan1": per["fdtones"], "channels": per}


def phase_b_logs():
    """b1: 0x181 before the outage, b2: after it, b_fd: 0x281 on vcan1
    throughout.  b2 goes on OUTAGE_FRAMES frames later in the signal (the
    sensor ran on while the link was down), where both tones are half a
    period out of phase with b1's continuation: a block stitched across the
    outage would show it."""
    a_frames = frames_of("tones")
    b1_frames = frames_of("tones", B1_SECONDS)
    b1 = packed_lines("tones", B1_SECONDS, first_frame=a_frames)
    b2 = packed_lines("tones", B2_SECONDS, first_frame=a_frames + b1_frames + OUTAGE_FRAMES)
    bfd = packed_lines("fdtones", BFD_SECONDS, first_frame=frames_of("fdtones"))
    return merge(b1), merge(b2), merge(bfd)


def wav_bytes():
    """A mono 16-bit WAV (written here, no sox in the VM)."""
    import io
    import wave
    fs = int(WAV["fs"])
    n = int(WAV["seconds"] * fs)
    f, a = WAV["tone"]
    x = np.round(a * np.sin(2 * np.pi * f * np.arange(n) / fs) * 32767).astype("<i2")
    buf = io.BytesIO()
    with wave.open(buf, "wb") as w:
        w.setnchannels(1)
        w.setsampwidth(2)
        w.setframerate(fs)
        w.writeframes(x.tobytes())
    return buf.getvalue()


def analysis_text():
    return "".join(f"{k} = {v}\n" for k, v in ANALYSIS.items())


def packed_channel(name, source):
    p = PACKED[name]
    return (f"[channel {name}]\nsource = {source}\ncan_id = 0x{p['can_id']:03X}\n"
            f"layout = packed\nformat = i16le\nsamples = {p['spf']}\noffset = 1\n"
            f"seq_byte = 0\nfs = {p['fs']}\nscale = {SCALE!r}\nunit = g\n")


def signal_channel(name, source):
    s = SIGNALS[name]
    return (f"[channel {name}]\nsource = {source}\ncan_id = 0x{s['can_id']:03X}\n"
            f"layout = signal\nstart_bit = {s['start_bit']}\nlength = {s['length']}\n"
            f"byte_order = {s['byte_order']}\nsigned = {str(s['signed']).lower()}\n"
            f"factor = {s['factor']!r}\noffset = {s['offset']!r}\nseq_byte = {s['seq_byte']}\n"
            f"fs = {s['fs']}\nn = {s['n']}\nunit = V\n")


def vm_config():
    return ("[daemon]\nquery = tcp://127.0.0.1:5555\npublish = tcp://127.0.0.1:5556\n"
            "ingest = tcp://127.0.0.1:5557\nrecordings = /data\nlog_level = info\n\n"
            f"[analysis]\n{analysis_text()}\n"
            "[source can0]\ntype = can\ninterface = vcan0\nfd = false\n\n"
            "[source can1]\ntype = can\ninterface = vcan1\nfd = true\n\n"
            "[source wav]\ntype = file\npath = /data/tone.wav\npace = realtime\nloop = true\n\n"
            "[channel wavtone]\nsource = wav\nindex = 0\nunit = g\n\n"
            + packed_channel("tones", "can0") + "\n" + packed_channel("drops", "can0") + "\n"
            + signal_channel("sigbe", "can0") + "\n" + signal_channel("sigle", "can0") + "\n"
            + packed_channel("fdtones", "can1"))


def replay_config(ports, log_path):
    """Scenario 7 on the host: the candump source on the log recorded in the
    VM, the same channel settings as the live 'tones'."""
    q, p, i = ports
    return (f"[daemon]\nquery = tcp://127.0.0.1:{q}\npublish = tcp://127.0.0.1:{p}\n"
            f"ingest = tcp://127.0.0.1:{i}\nlog_level = info\n\n[analysis]\n{analysis_text()}\n"
            f"[source rec]\ntype = candump\npath = {log_path}\npace = max\nloop = false\n\n"
            + packed_channel("tones", "rec"))
