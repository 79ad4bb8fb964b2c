"""vibd --proxy in front of three real vibd instances on loopback: one
subscriber on the proxy's publish endpoint gets every instance's spectra,
byte for byte as the instance published them; list answers the union with
instance names; a command naming a channel reaches the instance owning it and
its reply frames come back unchanged; an unknown channel, a replay without an
instance and a bad instance name get error replies; an instance that is
stopped is reported unreachable while the others answer on, one that hangs
(SIGSTOP) times out without holding up the rest (requests beyond inflight are
refused at once) and is reached again after SIGCONT, one restarted on the same
endpoints is reached again for queries and spectra; bad proxy configs are
refused line by line; SIGTERM stops the proxy with exit 0."""
import json
import signal
import subprocess
import time

import numpy as np
import pytest
import zmq

from daemon_harness import (SANITIZER_MARKS, VIBCTL, VIBD, WAIT_S, Daemon, check_clean_exit,
                            config_text, free_ports, request_frames, start_until_bound, tone,
                            wait_for)

FS = 4096.0
N = 256
ANALYSIS = f"n = {N}\noverlap = 0\nscaling = amplitude\naverage = linear:2\nhistory = 3\n"
# instance -> {channel: tone Hz}: every channel its own bin (df = 16 Hz)
LAYOUT = {"a": {"a1": 512.0, "a2": 768.0}, "b": {"b1": 1024.0}, "c": {"c1": 256.0}}
TIMEOUT_MS = 400


class Proxy:
    def __init__(self, tmp_path, instances):
        self.ctx = zmq.Context()
        self.conf = tmp_path / "proxy.conf"
        self.log = tmp_path / "proxy.log"
        self.proc = None

        def start():
            q, p = free_ports(2)
            self.query_ep, self.publish_ep = f"tcp://127.0.0.1:{q}", f"tcp://127.0.0.1:{p}"
            text = (f"[proxy]\nquery = {self.query_ep}\npublish = {self.publish_ep}\n"
                    f"timeout_ms = {TIMEOUT_MS}\ninflight = 8\nrefresh_s = 1\n"
                    "log_level = debug\n")
            for name, d in instances.items():
                text += (f"\n[instance {name}]\nquery = {d.endpoint('query')}\n"
                         f"publish = {d.endpoint('publish')}\n")
            self.conf.write_text(text)
            check = subprocess.run([VIBD, "--proxy", "-c", str(self.conf), "--check"],
                                   capture_output=True, text=True, timeout=30)
            assert check.returncode == 0 and "3 instances" in check.stdout, check.stderr
            self.proc = subprocess.Popen([VIBD, "--proxy", "-c", str(self.conf)],
                                         cwd=tmp_path, stdout=subprocess.DEVNULL,
                                         stderr=open(self.log, "w"))
            return self.proc
        # Up when list reaches every instance.
        start_until_bound(start, self.all_answer, self.stderr, "the proxy",
                          "the proxy to reach the three instances")

    def stderr(self):
        return self.log.read_text(errors="replace")

    def all_answer(self):
        try:
            rep, _ = self.query({"cmd": "list"}, timeout=1.0)
        except AssertionError:
            return False
        return rep.get("ok") and rep["unreachable"] == []

    def request(self, frames, dealer=False, timeout=WAIT_S):
        return request_frames(self.ctx, self.query_ep, frames, dealer, timeout,
                              " from the proxy")

    def query(self, req, **kw):
        frames = self.request(json.dumps(req).encode(), **kw)
        return json.loads(frames[0]), frames[1:]

    def close(self):
        self.ctx.term()


@pytest.fixture
def cluster(tmp_path):
    daemons = {}
    proxy = None
    try:
        for name in LAYOUT:
            (tmp_path / name).mkdir()
            (tmp_path / name / "recordings").mkdir()
            daemons[name] = Daemon(tmp_path / name, analysis=ANALYSIS)
        proxy = Proxy(tmp_path, daemons)
        yield daemons, proxy
    finally:
        if proxy is not None:
            running = proxy.proc.poll() is None
            if running:
                proxy.proc.send_signal(signal.SIGTERM)
            try:
                rc = proxy.proc.wait(WAIT_S)
            except subprocess.TimeoutExpired:
                proxy.proc.kill()
                proxy.proc.wait()
                rc = None
            proxy.close()
            log = proxy.stderr()
            for mark in SANITIZER_MARKS:
                assert mark not in log, f"sanitizer report in the proxy's stderr:\n{log[-5000:]}"
            assert running, f"the proxy died during the test:\n{log[-3000:]}"
            assert rc == 0, f"the proxy exited with {rc} on SIGTERM:\n{log[-3000:]}"
            assert "proxy: stopping" in log
        for d in daemons.values():
            if d.proc.poll() is None:
                check_clean_exit(d)
            else:
                d.close()


def block(freq):
    return tone(FS, [freq], [1.0], N).astype("<f4").tobytes()


def feed(daemons, blocks=2):
    """blocks blocks on every channel; waits for their blocks // 2 spectra each."""
    want = {}
    for name, chans in LAYOUT.items():
        d = daemons[name]
        for ch, f in chans.items():
            before = (d.channel_status(ch) or {}).get("spectra", 0)
            want[(name, ch)] = before + blocks // 2
            for _ in range(blocks):
                d.push({"channel": ch, "fs": FS, "format": "f32le", "unit": "g"}, block(f))
    for (name, ch), count in want.items():
        wait_for(lambda: (c := daemons[name].channel_status(ch)) and c["spectra"] == count,
                 f"{count} spectra of {ch} on instance {name}")


def test_one_subscriber_sees_every_instance(cluster):
    daemons, proxy = cluster
    sub = proxy.ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, b"")
    sub.connect(proxy.publish_ep)
    try:
        # Past the slow joiner: every instance's own status message has come
        # through (the subscription travelled proxy -> instances).
        pids = {d.proc.pid: name for name, d in daemons.items()}
        seen_status = set()
        end = time.monotonic() + WAIT_S
        while seen_status != set(LAYOUT):
            assert time.monotonic() < end, f"status only from {seen_status} through the proxy"
            if sub.poll(100):
                f = sub.recv_multipart()
                if f[0] == b"status":
                    seen_status.add(pids[json.loads(f[1])["pid"]])
        feed(daemons, blocks=4)       # 2 spectra per channel
        got = {}
        want = {ch for chans in LAYOUT.values() for ch in chans}
        end = time.monotonic() + WAIT_S
        while len({c for c, _ in got}) < len(want) or len(got) < 2 * len(want):
            assert time.monotonic() < end, f"spectra through the proxy: {sorted(got)}"
            if not sub.poll(100):
                continue
            f = sub.recv_multipart()
            if f[0].startswith(b"spectrum/"):
                assert len(f) == 3
                h = json.loads(f[1])
                assert f[0] == f"spectrum/{h['channel']}".encode()
                got[(h["channel"], h["seq"])] = (f[1], f[2])
        # Each is what its instance published: the same header and payload
        # bytes as the instance's own history holds for that seq.
        for name, chans in LAYOUT.items():
            for ch, freq in chans.items():
                rep, frames = daemons[name].query({"cmd": "history", "channel": ch})
                assert rep["ok"] and rep["count"] == 2
                for i in range(0, len(frames), 2):
                    h = json.loads(frames[i])
                    hdr, payload = got[(ch, h["seq"])]
                    assert json.loads(hdr) == h and payload == frames[i + 1]
                    v = np.frombuffer(payload, "<f4")
                    k = int(np.argmax(v))
                    assert k * h["df"] == freq and v[k] == pytest.approx(1.0, rel=1e-3)
        # The forwarding's own count (zmq_proxy_steerable STATISTICS, whole
        # messages): every spectrum seen and the three status messages.
        st = proxy.query({"cmd": "status"})[0]["proxy"]["publish"]
        assert st["from_instances_messages"] >= len(got) + 3
        assert st["to_subscribers_messages"] >= len(got) + 3
        assert st["from_subscribers_messages"] >= 1          # the subscription
    finally:
        sub.close()


def test_queries_are_routed(cluster):
    daemons, proxy = cluster
    feed(daemons, blocks=4)
    # list: the union, each entry as its instance lists it plus "instance".
    rep, more = proxy.query({"cmd": "list"})
    assert rep["ok"] is True and more == []
    assert rep["instances"] == ["a", "b", "c"] and rep["unreachable"] == []
    assert rep["errors"] == {} and rep["duplicates"] == []
    expect = []
    for name, d in daemons.items():
        direct, _ = d.query({"cmd": "list"})
        expect += [{**c, "instance": name} for c in direct["channels"]]
    assert rep["channels"] == expect
    assert sorted(c["name"] for c in expect) == ["a1", "a2", "b1", "c1"]

    # spectrum and history: the instance's reply, frame for frame.
    for name, chans in LAYOUT.items():
        for ch in chans:
            for req in ({"cmd": "spectrum", "channel": ch},
                        {"cmd": "history", "channel": ch, "count": 2}):
                direct = daemons[name].request(json.dumps(req).encode())
                via = proxy.request(json.dumps(req).encode())
                assert via == direct, (req, via[:1], direct[:1])
                assert len(via) == 1 + 2 * json.loads(via[0])["count"]
    # A DEALER peer, with and without the delimiter.
    via = proxy.request(json.dumps({"cmd": "spectrum", "channel": "b1"}).encode(), dealer=True)
    assert json.loads(via[0])["channel"] == "b1" and len(via) == 3
    via = proxy.request([b"", json.dumps({"cmd": "damping", "channel": "c1"}).encode()],
                        dealer=True)
    assert via[0] == b"" and json.loads(via[1])["channel"] == "c1"
    # reset reaches the owner only.
    rep, _ = proxy.query({"cmd": "reset", "channel": "a2"})
    assert rep == {"ok": True, "channel": "a2"}
    # status: every instance's own status, and the proxy's.
    rep, _ = proxy.query({"cmd": "status"})
    assert rep["ok"] and rep["unreachable"] == []
    for name, d in daemons.items():
        st = rep["instances"][name]
        assert st["ok"] is True and st["pid"] == d.proc.pid
    own = rep["proxy"]
    assert own["pid"] == proxy.proc.pid and own["endpoints"]["query"] == proxy.query_ep
    assert [r["name"] for r in own["routes"]] == ["a", "b", "c"]
    assert set(own["publish"]) == {f"{d}_{w}_{u}" for d in ("from", "to")
                                   for w in ("instances", "subscribers")
                                   for u in ("messages", "bytes")}
    assert own["routes"][0]["channels"] == 2

    # Errors: the proxy's own, and the instance's passed through.
    rep, more = proxy.query({"cmd": "spectrum", "channel": "ghost"})
    assert rep == {"ok": False, "error": "spectrum: unknown channel 'ghost'"} and more == []
    rep, _ = proxy.query({"cmd": "spectrum", "chanel": "a1"})
    assert rep["ok"] is False and "unknown argument 'chanel'" in rep["error"]
    rep, _ = proxy.query({"cmd": "replay", "path": "x.wav"})
    assert rep["ok"] is False and "instance" in rep["error"] and "a, b, c" in rep["error"]
    rep, _ = proxy.query({"cmd": "replay", "path": "x.wav", "instance": "zz"})
    assert rep == {"ok": False,
                   "error": "replay: instance 'zz': no such instance (instances: a, b, c)"}
    rep, _ = proxy.query({"cmd": "replay", "path": "missing.wav", "instance": "b"})
    assert rep == {"ok": False, "error": "replay: 'missing.wav': No such file or directory "
                                         "(in the recordings directory 'recordings')"}
    assert daemons["b"].status()["query"]["last_error"] == rep["error"]
    frames = proxy.request([b'{"cmd":"list"}', b"second"])
    assert "request of 2 frames" in json.loads(frames[0])["error"]

    # vibctl, pointed at the proxy, lists every instance's channels.
    r = subprocess.run([VIBCTL, "-e", proxy.query_ep, "list"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 0, r.stderr
    rows = [line.split() for line in r.stdout.splitlines()[1:]]
    assert sorted((row[0], row[-1]) for row in rows) == [("a1", "a"), ("a2", "a"),
                                                         ("b1", "b"), ("c1", "c")]

    # A channel created after the map was made is found (a miss asks again).
    daemons["c"].push({"channel": "c_new", "fs": FS, "format": "f32le"}, block(256.0) * 2)
    wait_for(lambda: (c := daemons["c"].channel_status("c_new")) and c["spectra"] == 1,
             "a spectrum of c_new")
    rep, frames = proxy.query({"cmd": "spectrum", "channel": "c_new"})
    assert rep["ok"] and json.loads(frames[0])["channel"] == "c_new"


def test_an_instance_down_or_stuck(cluster):
    daemons, proxy = cluster
    feed(daemons)
    rep, _ = proxy.query({"cmd": "list"})     # the proxy learns where c1 is
    assert {c["name"]: c["instance"] for c in rep["channels"]}["c1"] == "c"
    # Stuck (SIGSTOP): its requests time out, the others answer meanwhile.
    daemons["c"].signal(signal.SIGSTOP)
    try:
        # One more request than inflight (8): the last ones are refused at
        # once, the rest time out; a1 on instance a answers meanwhile.
        s = proxy.ctx.socket(zmq.DEALER)
        s.setsockopt(zmq.LINGER, 0)
        s.connect(proxy.query_ep)
        t0 = time.monotonic()
        for _ in range(9):
            s.send(json.dumps({"cmd": "spectrum", "channel": "c1"}).encode())
        rep, frames = proxy.query({"cmd": "spectrum", "channel": "a1"})
        fast = time.monotonic() - t0
        assert rep["ok"] and len(frames) == 2
        ep = daemons["c"].endpoint("query")
        busy = (f"spectrum: instance c ({ep}): 8 requests under way, the most (inflight): "
                "try again")
        late = f"spectrum: instance c ({ep}) did not answer within {TIMEOUT_MS} ms"
        replies = []
        while len(replies) < 9:
            assert s.poll(int(WAIT_S * 1000)), f"only {len(replies)} of 9 replies"
            replies.append((json.loads(s.recv()), time.monotonic() - t0))
        s.close()
        texts = [r["error"] for r, _ in replies]
        assert all(r["ok"] is False for r, _ in replies)
        assert busy in texts and set(texts) == {busy, late}, texts
        first_late = min(t for r, t in replies if r["error"] == late)
        assert all(t < first_late for r, t in replies if r["error"] == busy)
        # a1 did not wait for c (generous bound: shared machines, sanitizers).
        assert fast < first_late, (fast, first_late)
        rep, _ = proxy.query({"cmd": "list"}, timeout=5)
        assert rep["unreachable"] == ["c"] and f"within {TIMEOUT_MS} ms" in rep["errors"]["c"]
        assert {c["instance"] for c in rep["channels"]} == {"a", "b"}
    finally:
        daemons["c"].signal(signal.SIGCONT)
    # Back: reached again (the proxy reopened its socket to c).
    wait_for(lambda: proxy.all_answer(), "instance c answering again")
    rep, _ = proxy.query({"cmd": "spectrum", "channel": "c1"})
    assert rep["ok"]

    # Down (SIGTERM): reported at once, the others answer on, nothing hangs.
    assert daemons["b"].stop() == 0
    for _ in range(3):
        t = time.monotonic()
        rep, _ = proxy.query({"cmd": "list"}, timeout=5)
        assert time.monotonic() - t < 5
        assert rep["ok"] and rep["instances"] == ["a", "c"] and rep["unreachable"] == ["b"]
        assert sorted(c["name"] for c in rep["channels"]) == ["a1", "a2", "c1"]
        assert "instance b" in rep["errors"]["b"]
    rep, _ = proxy.query({"cmd": "spectrum", "channel": "b1"}, timeout=5)
    assert rep["ok"] is False and rep["error"].startswith("spectrum: instance b (")
    rep, _ = proxy.query({"cmd": "status"}, timeout=5)
    assert rep["unreachable"] == ["b"] and rep["instances"]["b"]["ok"] is False
    assert rep["instances"]["a"]["ok"] is True
    rep, _ = proxy.query({"cmd": "spectrum", "channel": "a2"})
    assert rep["ok"]
    # A channel nobody has, with b down: said so.
    rep, _ = proxy.query({"cmd": "history", "channel": "ghost"}, timeout=5)
    assert rep == {"ok": False, "error": "history: unknown channel 'ghost' (instances not "
                                         "answering: b)"}

    # Restarted on the same endpoints: the proxy reaches it again by itself,
    # for queries and for spectra (the XSUB reconnects and subscribes again).
    b = daemons["b"]
    sub = proxy.ctx.socket(zmq.SUB)
    sub.setsockopt(zmq.LINGER, 0)
    sub.setsockopt(zmq.SUBSCRIBE, b"spectrum/b1")
    sub.connect(proxy.publish_ep)
    push = proxy.ctx.socket(zmq.PUSH)
    push.setsockopt(zmq.LINGER, 0)
    conf = b.tmp / "again.conf"
    conf.write_text(config_text(b.ports, ANALYSIS))
    log = b.tmp / "again.log"
    again = subprocess.Popen([VIBD, "-c", str(conf)], cwd=b.tmp, stdout=subprocess.DEVNULL,
                             stderr=open(log, "w"))
    try:
        wait_for(lambda: proxy.all_answer(), "instance b answering again")
        push.connect(b.endpoint("ingest"))
        header = json.dumps({"channel": "b1", "fs": FS, "format": "f32le"}).encode()
        end = time.monotonic() + WAIT_S
        while True:
            assert time.monotonic() < end, "no spectrum of b1 through the proxy after the restart"
            push.send_multipart([header, block(1024.0)])
            if sub.poll(100):
                f = sub.recv_multipart()
                assert f[0] == b"spectrum/b1" and json.loads(f[1])["channel"] == "b1"
                break
        rep, frames = proxy.query({"cmd": "spectrum", "channel": "b1"})
        assert rep["ok"] and json.loads(frames[0])["channel"] == "b1"
    finally:
        sub.close()
        push.close()
        again.send_signal(signal.SIGTERM)
        assert again.wait(WAIT_S) == 0
        text = log.read_text(errors="replace")
        for mark in SANITIZER_MARKS:
            assert mark not in text, text[-5000:]


def test_bad_proxy_configs(tmp_path):
    conf = tmp_path / "proxy.conf"
    conf.write_text("[proxy]\nquery = tcp://127.0.0.1:x\nnope = 1\n"
                    "[instance a]\nquery = tcp://*:5555\n[instance a]\n[other]\n")
    r = subprocess.run([VIBD, "--proxy", "-c", str(conf), "--check"], capture_output=True,
                       text=True, timeout=30)
    assert r.returncode == 1 and r.stdout == ""
    lines = r.stderr.splitlines()
    f = str(conf)
    assert lines == [
        f"{f}:2: [proxy] query = tcp://127.0.0.1:x: tcp port must be 0..65535 or *",
        f"{f}:3: [proxy] nope: unknown key (keys of [proxy]: publish, query, timeout_ms, "
        "inflight, refresh_s, log_level)",
        f"{f}:4: [instance a] publish: missing (the endpoint the instance's vibd publishes on)",
        f"{f}:5: [instance a] query = tcp://*:5555: the proxy connects here: give the host "
        "and port vibd binds (no '*', no inproc://)",
        f"{f}:6: [instance a] duplicate section (first at line 4)",
        f"{f}:7: [other] unknown section (sections: [proxy], [instance NAME])",
    ], r.stderr
    conf.write_text("[proxy]\n")
    r = subprocess.run([VIBD, "--proxy", "-c", str(conf)], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 1
    assert "no [instance NAME] section" in r.stderr
    r = subprocess.run([VIBD, "--proxy", "--bogus"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 2 and "unknown argument '--bogus'" in r.stderr
