"""Host side of the VM suite: reads what /init printed on the console
(VMTEST lines, VMDATA blocks of gzip+base64: vibctl status/history JSON,
ip -s -j link, the candump -l log) and judges the seven scenarios of issue 5
(docs/can.md "VM tests").  Expectations come from signals.py (the same
constants that made the logs) and closed forms: an on-bin tone of amplitude
A under a Hann window with amplitude scaling reads A on its line, A/2 on the
two neighbours and nothing elsewhere.  Scenario 7's replay runs here: the
real vibd on the recorded log (candump source), compared with the live
spectra line by line."""
import base64
import binascii
import gzip
import json
import os
import re
import subprocess
import sys
import time

import numpy as np

import signals

SANITIZER_MARKS = ("AddressSanitizer", "LeakSanitizer", "runtime error:", "UndefinedBehavior")
TONE_TOL = 2e-3        # relative amplitude error of a clean on-bin tone (int16 counts: ~1e-4)
PURITY_TOL = 2e-3      # any other line, relative to the largest tone
WAIT_S = 20.0


class Fail(Exception):
    pass


def need(cond, msg):
    if not cond:
        raise Fail(msg)


def parse(lines):
    """(VMTEST messages, {name: bytes}, [decode problems])."""
    msgs, data, bad = [], {}, []
    cur, buf = None, []
    for line in lines:
        line = line.strip("\r")
        m = re.search(r"VMTEST (.*)$", line)   # a line may begin with terminal escapes
        if line.startswith("VMDATA-BEGIN "):
            cur, buf = line.split()[1], []
        elif line.startswith("VMDATA-END ") and cur:
            try:
                data[cur] = gzip.decompress(base64.b64decode("".join(buf)))
            except (binascii.Error, OSError, EOFError) as e:
                bad.append(f"{cur}: {e}")
            cur = None
        elif cur:
            buf.append(line.strip())
        elif m:
            msgs.append(m.group(1))
    return msgs, data, bad


class Run:
    """The console of one VM run."""

    def __init__(self, lines, ended):
        self.msgs, self.data, self.bad = parse(lines)
        self.ended = ended
        self.finished = any(m.startswith("end ") for m in self.msgs)
        self.errors = [m for m in self.msgs if m.startswith("error ")]

    def json(self, name):
        if name not in self.data:
            why = "; ".join(self.errors) or ("the VM did not finish: " + self.ended
                                              if not self.finished else "not printed")
            raise Fail(f"no '{name}' from the VM ({why})")
        text = self.data[name].decode(errors="replace")
        try:
            return json.loads(text)
        except json.JSONDecodeError:
            raise Fail(f"'{name}' is not JSON: {text[:300]!r}")

    def msg(self, prefix):
        for m in self.msgs:
            if m.startswith(prefix):
                return m
        return None


def source(st, name):
    for s in st["sources"]:
        if s["name"] == name:
            return s
    raise Fail(f"no source {name} in status")


def channel(st, name):
    for c in st["channels"]:
        if c["name"] == name:
            return c
    raise Fail(f"no channel {name} in status")


def find_key(obj, key):
    """The first value of key anywhere in obj (dicts and lists), else None."""
    if isinstance(obj, dict):
        if key in obj:
            return obj[key]
        for v in obj.values():
            r = find_key(v, key)
            if r is not None:
                return r
    elif isinstance(obj, list):
        for v in obj:
            r = find_key(v, key)
            if r is not None:
                return r
    return None


def route_ok(st, src, ch, frames):
    r = source(st, src)["channels"][ch]
    need(r["frames"] == frames, f"{src}/{ch}: {r['frames']} frames decoded, {frames} sent")
    bad = {k: v for k, v in r["rejected"].items() if v}
    need(not bad, f"{src}/{ch}: frames rejected: {bad}")
    return r


def spectra_of(hist, name):
    need(isinstance(hist, list), f"history of {name}: not a list: {str(hist)[:200]}")
    return hist


def check_lines(h, tones, dc=None, what="", purity=True):
    """One spectrum: each (f, A) on its line within TONE_TOL, a peak in the
    header within df/2, nothing else above PURITY_TOL x the largest tone
    (the tones' Hann neighbours and, with dc, lines 0 and 1 excepted; not
    checked with purity=False: a block fitted by least squares over missing
    samples leaks by about its missing fraction).  Returns the worst
    relative error seen."""
    v = np.asarray(h["values"], dtype=float)
    df = h["df"]
    need(h["scaling"] == "amplitude" and len(v) == h["n"] // 2 + 1,
         f"{what}: unexpected spectrum {h['scaling']} n={h['n']} lines={len(v)}")
    amax = max(a for _f, a in tones)
    worst = 0.0
    mask = np.ones(len(v), bool)
    for f, a in tones:
        k = int(round(f / df))
        err = abs(v[k] - a) / a
        worst = max(worst, err)
        need(err <= TONE_TOL, f"{what}: line {k} ({k * df:g} Hz) reads {v[k]:.6g}, "
             f"the tone is {a:g} (rel. error {err:.2e} > {TONE_TOL:g})")
        need(any(abs(p["freq_hz"] - f) <= df / 2 for p in h["peaks"]),
             f"{what}: no peak within df/2 = {df / 2:g} Hz of {f:g} Hz: "
             f"{[round(p['freq_hz'], 2) for p in h['peaks']]}")
        mask[max(k - 1, 0):k + 2] = False
    if dc is not None:
        err = abs(v[0] - abs(dc)) / abs(dc)
        worst = max(worst, err)
        need(err <= TONE_TOL, f"{what}: DC line reads {v[0]:.6g}, the mean is {dc:g} "
             f"(magnitude {abs(dc):g}, rel. error {err:.2e})")
        mask[:2] = False
    other = float(v[mask].max()) / amax if mask.any() else 0.0
    if not purity:
        return worst
    need(other <= PURITY_TOL, f"{what}: a line at {np.argmax(np.where(mask, v, 0)) * df:g} Hz "
         f"reads {other:.2e} of the largest tone (> {PURITY_TOL:g}): the data are not the "
         f"clean tones (stitched or corrupted)")
    return max(worst, other)


def expected_spectra(samples, n, k=signals.K):
    blocks = (samples - n) // (n // 2) + 1 if samples >= n else 0
    return blocks // k


def stitched_error(p, cuts, total, n=signals.N, k=signals.K):
    """What a daemon that stitches would have published: the tones of p with
    the samples cuts [(first, count), ...] (indices of the signal) cut out
    and the rest joined, total samples after the cut, analysed as vibd does
    (blocks of n, hop n/2, Hann, amplitude scaling, linear:k).  Returns the
    worst relative error of a tone line over those spectra: check_lines()
    fails anything above TONE_TOL, so this shows the check can see a stitch."""
    idx = np.arange(total + sum(c for _f, c in cuts))
    for first, count in sorted(cuts, reverse=True):
        idx = np.delete(idx, np.arange(first, first + count))
    x = sum(a * np.sin(2 * np.pi * f * idx / p["fs"]) for f, a in p["tones"])
    w = np.hanning(n + 1)[:n]
    blocks = [np.abs(np.fft.rfft(w * x[s:s + n])) * 2 / w.sum()
              for s in range(0, len(x) - n + 1, n // 2)]
    worst = 0.0
    for j in range(0, len(blocks) - k + 1, k):
        spec = np.mean(blocks[j:j + k], axis=0)
        for f, a in p["tones"]:
            worst = max(worst, abs(spec[int(round(f * n / p["fs"]))] - a) / a)
    return worst


# ---------------------------------------------------------------- scenarios

def s1_classic(run):
    st = run.json("status_a")
    p = signals.PACKED["tones"]
    frames = signals.frames_of("tones")
    route_ok(st, "can0", "tones", frames)
    r = source(st, "can0")["channels"]["tones"]
    need(r["gaps"] == 0 and r["dropped_frames"] == 0, f"tones: gaps {r['gaps']}")
    ch = channel(st, "tones")
    need(ch["samples_in"] == frames * 3, f"tones: samples_in {ch['samples_in']} != {frames * 3}")
    hist = spectra_of(run.json("hist_a_tones"), "tones")
    want = expected_spectra(frames * 3, signals.N)
    need(len(hist) == want, f"tones: {len(hist)} spectra, {want} expected")
    worst = 0.0
    hop = signals.K * signals.N // 2 / p["fs"]
    for j, h in enumerate(hist):
        need(h["seq"] == j and h["fs"] == p["fs"] and h["average"]["count"] == signals.K,
             f"tones: spectrum {j}: seq {h['seq']} fs {h['fs']} average {h['average']}")
        worst = max(worst, check_lines(h, p["tones"], what=f"tones #{h['seq']}"))
        if j:
            need(abs(h["t_start"] - hist[j - 1]["t_start"] - hop) < 1e-6,
                 f"tones #{h['seq']}: t_start steps {h['t_start'] - hist[j - 1]['t_start']} s")
    m = run.msg("phase-a canplayer")
    mm = re.search(r"rc=(\d+) from=([\d.]+) to=([\d.]+)", m or "")
    need(mm and mm.group(1) == "0", f"canplayer: {m}")
    took = float(mm.group(3)) - float(mm.group(2))
    need(took >= 0.95 * p["seconds"], f"canplayer took {took:.2f} s for {p['seconds']} s of "
         "log: not at real-time pace")
    return (f"{frames} frames via canplayer in {took:.2f} s (log {p['seconds']} s), "
            f"{len(hist)} spectra, peaks {', '.join(f'{f:g} Hz' for f, _ in p['tones'])}, "
            f"worst rel. error {worst:.1e}")


def s2_fd(run):
    st = run.json("status_a")
    p = signals.PACKED["fdtones"]
    frames = signals.frames_of("fdtones")
    s = source(st, "can1")
    need(s["fd"] is True and s["state"] == "running", f"can1: fd {s['fd']} state {s['state']}")
    route_ok(st, "can1", "fdtones", frames)
    need(s["bad_records"] == 0, f"can1: {s['bad_records']} bad records")
    ch = channel(st, "fdtones")
    need(ch["samples_in"] == frames * 31, f"fdtones: samples_in {ch['samples_in']}")
    hist = spectra_of(run.json("hist_a_fdtones"), "fdtones")
    want = expected_spectra(frames * 31, signals.N)
    need(len(hist) == want, f"fdtones: {len(hist)} spectra, {want} expected")
    worst = max(check_lines(h, p["tones"], what=f"fdtones #{h['seq']}") for h in hist)
    return (f"{frames} FD frames of 64 bytes on vcan1 (mtu 72), {len(hist)} spectra, "
            f"worst rel. error {worst:.1e}")


def s3_signals(run):
    st = run.json("status_a")
    out = []
    for name, s in signals.SIGNALS.items():
        count = int(s["seconds"] * s["fs"])
        r = route_ok(st, "can0", name, count)
        need(r["gaps"] == 0, f"{name}: {r['gaps']} counter gaps")
        ch = channel(st, name)
        need(ch["samples_in"] == count, f"{name}: samples_in {ch['samples_in']} != {count}")
        hist = spectra_of(run.json(f"hist_a_{name}"), name)
        want = expected_spectra(count, s["n"])
        need(len(hist) == want, f"{name}: {len(hist)} spectra, {want} expected")
        worst = max(check_lines(h, [s["tone"]], dc=s["dc"], what=f"{name} #{h['seq']}")
                    for h in hist)
        out.append(f"{name} {s['start_bit']}|{s['length']}@{0 if s['byte_order'] == 'big' else 1}"
                   f"- ({s['factor']:g},{s['offset']:g}): mean {s['dc']:g} and "
                   f"{s['tone'][1]:g} at {s['tone'][0]:g} Hz, worst rel. error {worst:.1e}")
    return "; ".join(out)


def s4_drops(run):
    st = run.json("status_a")
    p = signals.PACKED["drops"]
    lost = len(signals.DROP_SKIP)
    frames = signals.frames_of("drops") - lost
    r = route_ok(st, "can0", "drops", frames)
    need(r["gaps"] == signals.DROP_GAPS and r["dropped_frames"] == lost and
         r["missing_samples"] == lost * 3,
         f"drops: gaps {r['gaps']}, dropped_frames {r['dropped_frames']}, missing_samples "
         f"{r['missing_samples']}; {signals.DROP_GAPS}, {lost}, {lost * 3} expected")
    ch = channel(st, "drops")
    need(ch["samples_in"] == frames * 3,
         f"drops: samples_in {ch['samples_in']}: {frames * 3} received (missing ones invented?)")
    gap_samples = find_key(ch, "gap_samples")
    if gap_samples is not None:
        mode = "missing positions (gap_samples)"
        need(gap_samples == lost * 3, f"drops: gap_samples {gap_samples} != {lost * 3}")
        gapped = find_key(ch, "blocks_gapped")
        need(gapped is not None and gapped >= 1, f"drops: blocks_gapped {gapped}")
        skipped = find_key(ch, "blocks_skipped") or 0
        detail = f"gap_samples {gap_samples}, blocks_gapped {gapped}, blocks_skipped {skipped}"
        if "gap_positions" in r:
            need(r["gap_positions"] == lost * 3, f"drops: gap_positions {r['gap_positions']}")
    else:
        mode = "analysis restarted at each gap (no gap_samples in this build)"
        need(r["dropped"]["gap"] > 0 and ch["dropped"]["restart"] == r["dropped"]["gap"],
             f"drops: dropped.gap {r['dropped']['gap']}, channel dropped.restart "
             f"{ch['dropped']['restart']}")
        detail = f"dropped.gap {r['dropped']['gap']} (partial blocks discarded)"
    hist = spectra_of(run.json("hist_a_drops"), "drops")
    need(len(hist) >= 1, "drops: no spectrum at all")
    worst, fitted = 0.0, 0
    for h in hist:
        missing = (h.get("diagnostics", {}).get("gaps") or {}).get("missing_samples", 0)
        fitted += missing > 0
        worst = max(worst, check_lines(h, p["tones"], what=f"drops #{h['seq']}",
                                       purity=missing == 0))
    if gap_samples is not None and not find_key(ch, "blocks_skipped"):
        # Missing positions keep their place in the stream: the blocks and
        # spectra are those of the whole stream, gaps included.
        want = expected_spectra((frames + lost) * 3, signals.N)
        need(len(hist) == want, f"drops: {len(hist)} spectra, {want} expected over "
             f"{(frames + lost) * 3} positions")
        hop = signals.K * signals.N // 2 / p["fs"]
        for j in range(1, len(hist)):
            dt = hist[j]["t_start"] - hist[j - 1]["t_start"]
            need(abs(dt - hop) < 1e-6, f"drops #{hist[j]['seq']}: t_start steps {dt} s, "
                 f"{hop} s expected (missing positions must keep the time base)")
    runs = sorted(signals.DROP_SKIP)
    cuts = [(f * 3, 12) for f in runs if f - 1 not in signals.DROP_SKIP]
    sens = stitched_error(p, cuts, frames * 3)
    need(sens > 5 * TONE_TOL, f"drops: a stitched stream would deviate only {sens:.1e}: this "
         "check could not see one")
    return (f"{signals.DROP_GAPS} gaps, {lost} frames / {lost * 3} samples counted missing, "
            f"none invented; {mode}: {detail}; {len(hist)} spectra ({fitted} over missing "
            f"samples) with the tone line right (worst {worst:.1e}; stitching would show "
            f"{sens:.2f})")


def link_tx(run, name):
    j = run.json(name)
    return j[0]["stats64"]["tx"]["packets"]


def s5_filters(run):
    st = run.json("status_a")
    exp = signals.expected_phase_a()
    s = source(st, "can0")
    need(s["records"] == exp["vcan0"] and s["frames"] == exp["vcan0"],
         f"can0: {s['records']} records, {s['frames']} frames; only the {exp['vcan0']} mapped "
         "frames may reach the daemon")
    need(s["unmatched_frames"] == 0 and s["malformed_frames"] == 0,
         f"can0: unmatched {s['unmatched_frames']}, malformed {s['malformed_frames']}")
    for ch in s["channels"]:
        route = s["channels"][ch]
        need(route["rejected"]["remote frame"] == 0 and route["rejected"]["wrong id"] == 0,
             f"can0/{ch}: rejected {route['rejected']}")
    need(s["kernel_drops"] == 0, f"can0: {s['kernel_drops']} frames dropped by the kernel")
    floods = []
    for name, _args in signals.FLOODS:
        m = run.msg(f"flood {name} ")
        need(m and "rc=0" in m, f"cangen {name}: {m or 'no result'}")
        floods.append(name)
    tx = link_tx(run, "link_a1") - link_tx(run, "link_a0")
    need(tx >= exp["vcan0"] + signals.FLOOD_FRAMES,
         f"vcan0 carried {tx} frames, at least {exp['vcan0'] + signals.FLOOD_FRAMES} expected")
    return (f"vcan0 carried {tx} frames ({signals.FLOOD_FRAMES} from cangen: ids 0x555, "
            f"29-bit 0x181, remote 0x181); the daemon received {s['records']} = the mapped "
            f"ones, unmatched 0, kernel drops 0")


def s6_loss(run):
    b0, b1, b2, b3 = (run.json(f"status_b{i}") for i in range(4))
    c0 = [source(b, "can0") for b in (b0, b1, b2, b3)]
    need(c0[0]["state"] == "running" and c0[0]["opens"] == 1,
         f"before: can0 {c0[0]['state']}, opens {c0[0]['opens']}")
    for i in (1, 2):
        e = c0[i]["last_error"] or ""
        need(c0[i]["state"] == "retrying", f"vcan0 down: can0 state {c0[i]['state']}")
        need("vcan0" in e and "down" in e, f"vcan0 down: can0 last_error {e!r}")
    need(c0[2]["open_failures"] > c0[1]["open_failures"] or c0[1]["open_failures"] >= 1,
         f"no reopen attempts: {c0[1]['open_failures']}, {c0[2]['open_failures']}")
    # The others run on while vcan0 is down.
    f = [source(b, "can1")["frames"] for b in (b0, b1, b2)]
    need(f[0] < f[1] < f[2], f"vcan1 frames did not grow during the outage: {f}")
    sp = [channel(b, "fdtones")["spectra"] for b in (b0, b1, b2)]
    need(sp[0] < sp[2], f"fdtones spectra did not grow during the outage: {sp}")
    w = [source(b, "wav")["frames_played"] for b in (b0, b1, b2)]
    need(w[0] < w[1] < w[2], f"the file source did not run on: {w}")
    q = [b["query"]["requests"] for b in (b1, b2)]
    # Back.
    m = run.msg("vcan0 up ")
    need(m and "reopened" in m, f"vcan0 up: {m}")
    need(c0[3]["state"] == "running" and c0[3]["opens"] == 2,
         f"after: can0 {c0[3]['state']}, opens {c0[3]['opens']}")
    p = signals.PACKED["tones"]
    b2_frames = signals.frames_of("tones", signals.B2_SECONDS)
    t_in = [channel(b, "tones")["samples_in"] for b in (b0, b2, b3)]
    need(t_in[0] == t_in[1], f"tones got samples while vcan0 was down: {t_in}")
    need(t_in[2] - t_in[1] == b2_frames * 3,
         f"tones: {t_in[2] - t_in[1]} samples after the reopen, {b2_frames * 3} sent")
    before = channel(b0, "tones")["spectra"]
    hist = spectra_of(run.json("hist_b_tones"), "tones")
    after = [h for h in hist if h["seq"] >= before]
    want = expected_spectra(b2_frames * 3, signals.N)
    need(len(after) >= want, f"tones: {len(after)} spectra after the reopen, >= {want} expected")
    worst = max(check_lines(h, p["tones"], what=f"tones #{h['seq']} (after the outage)")
                for h in after)
    cut = t_in[0]    # samples of 'tones' before the outage
    sens = stitched_error(p, [(cut, signals.OUTAGE_FRAMES * 3)], t_in[2])
    need(sens > 5 * TONE_TOL, f"spectra stitched over the outage would deviate only {sens:.1e}: "
         "the check could not see it")
    restart = channel(b3, "tones")["dropped"]["restart"]
    return (f"down: state retrying, last_error {c0[1]['last_error']!r}; vcan1 frames {f[0]}->"
            f"{f[2]}, file frames {w[0]}->{w[2]}, queries answered {q}; up: reopened "
            f"(opens 2), {len(after)} clean spectra after it (worst {worst:.1e}; stitched over "
            f"the outage they would show {sens:.2f}); partial block dropped at the "
            f"loss: {restart} samples")


def free_ports(n):
    """n distinct free loopback ports: the integration harness's helper."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                    "integration"))
    from daemon_harness import free_ports as harness_free_ports
    return harness_free_ports(n)


def vibctl(build, port, *args):
    p = subprocess.run([os.path.join(build, "vibctl"), "-e", f"tcp://127.0.0.1:{port}",
                        "--format", "json", *args], capture_output=True, text=True, timeout=30)
    if p.returncode:
        raise Fail(f"vibctl {' '.join(args)} (host): {p.stderr.strip()}")
    return json.loads(p.stdout)


def s7_roundtrip(run, build, tmp):
    if "candump_log" not in run.data:
        raise Fail(f"no candump -l log from the VM ({'; '.join(run.errors) or run.ended})")
    text = run.data["candump_log"].decode()
    lines = [ln for ln in text.splitlines() if ln.strip()]
    frames = signals.frames_of("tones")
    need(len(lines) == frames, f"candump -l recorded {len(lines)} frames, {frames} were sent")
    need(all(" vcan0 181#" in ln for ln in lines), "candump -l recorded frames of other ids")
    stamps = [float(ln[1:ln.index(")")]) for ln in lines]
    log = os.path.join(tmp, "vm_candump.log")
    with open(log, "w") as f:
        f.write(text)
    ports = free_ports(3)
    conf = os.path.join(tmp, "replay.conf")
    with open(conf, "w") as f:
        f.write(signals.replay_config(ports, log))
    vibd = os.path.join(build, "vibd")
    errlog = open(os.path.join(tmp, "replay.log"), "w")
    d = subprocess.Popen([vibd, "-c", conf], cwd=tmp, stdout=subprocess.DEVNULL, stderr=errlog)
    try:
        end = time.monotonic() + WAIT_S
        while True:
            need(d.poll() is None, f"host vibd exited ({d.returncode}) on {conf}")
            try:
                st = vibctl(build, ports[0], "--timeout", "500", "status")
                if source(st, "rec")["state"] == "done":
                    break
            except Fail:
                pass
            need(time.monotonic() < end, f"the replay did not finish within {WAIT_S} s")
            time.sleep(0.1)
        rec = source(st, "rec")
        need(rec["frames"] == frames and rec["bad_lines"] == 0,
             f"replay: {rec['frames']} frames, {rec['bad_lines']} bad lines")
        time.sleep(0.2)
        replay = vibctl(build, ports[0], "history", "tones", "-n", "64")
    finally:
        d.terminate()
        try:
            d.wait(10)
        except subprocess.TimeoutExpired:
            d.kill()
            d.wait()
        errlog.close()
    with open(os.path.join(tmp, "replay.log"), errors="replace") as f:
        text_log = f.read()
    need(d.returncode == 0 and not any(m in text_log for m in SANITIZER_MARKS),
         f"host vibd: exit status {d.returncode} after SIGTERM, log: {text_log[-500:]!r}")
    live = run.json("hist_a_tones")
    need(len(replay) == len(live) and len(live) > 0,
         f"{len(replay)} spectra from the replay, {len(live)} live")
    worst_v = worst_t = 0.0
    for a, b in zip(live, replay):
        need(a["seq"] == b["seq"] and a["n"] == b["n"] and a["fs"] == b["fs"],
             f"spectrum {a['seq']}/{b['seq']}: headers differ")
        va, vb = np.asarray(a["values"]), np.asarray(b["values"])
        dv = float(np.max(np.abs(va - vb)) / np.max(va))
        dt = max(abs(a["t_start"] - b["t_start"]), abs(a["t_end"] - b["t_end"]))
        worst_v, worst_t = max(worst_v, dv), max(worst_t, dt)
        need(dv <= 1e-6, f"spectrum #{a['seq']}: live and replay differ by {dv:.2e} of the peak")
        need(dt <= 2e-6, f"spectrum #{a['seq']}: times differ by {dt:.2e} s")
    return (f"candump -l recorded {len(lines)} frames over {stamps[-1] - stamps[0]:.3f} s; "
            f"host vibd (candump source) gave the same {len(live)} spectra: values within "
            f"{worst_v:.1e} of the peak, t_start/t_end within {worst_t:.1e} s")


def judge(lines, ended, build, tmp):
    run = Run(lines, ended)
    notes = []
    m = run.msg("boot ")
    if m:
        notes.append(f"kernel up to /init: {m}")
    for name in ("vibd up", "phase-a done", "phase-b done", "end "):
        mm = run.msg(name)
        if mm:
            notes.append(mm)
    if run.errors:
        notes.append("in the VM: " + "; ".join(run.errors))
    if run.bad:
        notes.append("undecodable console blocks: " + "; ".join(run.bad))
    if not run.finished:
        notes.append(f"the VM did not reach the end of /init ({ended}); last console lines "
                     "are in console.log")
    checks = [(1, s1_classic), (2, s2_fd), (3, s3_signals), (4, s4_drops), (5, s5_filters),
              (6, s6_loss), (7, lambda r: s7_roundtrip(r, build, tmp))]
    # A daemon that crashed or reported a sanitizer error: nothing it said counts.
    vlog = run.data.get("vibd_log", b"").decode(errors="replace")
    exit_msg = run.msg("vibd exit ")
    daemon_bad = None
    if any(m in vlog for m in SANITIZER_MARKS):
        daemon_bad = "vibd in the VM printed a sanitizer report: " + next(
            ln for ln in vlog.splitlines() if any(m in ln for m in SANITIZER_MARKS))
    elif exit_msg and exit_msg != "vibd exit rc=0":
        daemon_bad = f"vibd in the VM did not exit cleanly on SIGTERM: {exit_msg}; log tail: " \
            + " | ".join(vlog.splitlines()[-3:])
    if daemon_bad:
        notes.append(daemon_bad)
    results = []
    for n, fn in checks:
        try:
            need(run.msg(f"scenario-{n} ran") is not None,
                 f"the VM did not get through scenario {n} "
                 f"({'; '.join(run.errors) or run.ended})")
            results.append((n, "PASS", fn(run)))
        except Fail as e:
            results.append((n, "FAIL", str(e)))
        except (KeyError, IndexError, TypeError, ValueError, OSError) as e:
            results.append((n, "FAIL", f"unexpected data: {type(e).__name__}: {e}"))
        if daemon_bad and results[-1][1] == "PASS":
            results[-1] = (n, "FAIL", daemon_bad)
    return results, notes
