"""CURVE on the real vibd, with keys made by `vibctl keygen` (and read back by
pyzmq's own zmq.auth.load_certificate): an allowed client -- pyzmq with its
CURVE options, vibctl and vibsend with --curve-key/--server-key -- can query,
subscribe and ingest; a client whose key is not in curve_clients_dir and a
client without CURVE can do none of the three (no reply, nothing received,
samples never counted); no key ever shows in the daemon's log; SIGHUP re-reads
the clients' keys; broken certificates are clear errors at --check; the
non-loopback bind is logged; `user =` drops root for good."""
import os
import pwd
import signal
import stat
import subprocess
import time

import numpy as np
import pytest
import zmq
import zmq.auth

from daemon_harness import (VIBCTL, VIBD, BUILD, Daemon, check_clean_exit, free_ports, tone,
                            wait_for, write_wav)

VIBSEND = os.path.join(BUILD, "vibsend")
REFUSED_WAIT_S = 2.5     # > 2 status periods: a refused SUB would have seen one


def keygen(where, name):
    r = subprocess.run([VIBCTL, "keygen", name], cwd=where, capture_output=True, text=True,
                       timeout=10)
    assert r.returncode == 0, r.stderr
    pub_path, sec_path = where / f"{name}.key", where / f"{name}.key_secret"
    assert stat.S_IMODE(pub_path.stat().st_mode) == 0o644
    assert stat.S_IMODE(sec_path.stat().st_mode) == 0o600
    # pyzmq reads them as the ZeroMQ certificates they claim to be, and the
    # public key is the one libzmq derives from the secret one.
    pub, none = zmq.auth.load_certificate(str(pub_path))
    pub2, sec = zmq.auth.load_certificate(str(sec_path))
    assert none is None and pub == pub2 and len(pub) == 40 and len(sec) == 40
    assert zmq.curve_public(sec) == pub
    assert "fingerprint" in r.stdout and pub.decode() not in r.stdout
    return {"pub": pub, "sec": sec, "pub_file": pub_path, "sec_file": sec_path}


@pytest.fixture
def keys(tmp_path):
    k = {n: keygen(tmp_path, n) for n in ("server", "alice", "mallory")}
    clients = tmp_path / "clients"
    clients.mkdir()
    (clients / "alice.key").write_bytes(k["alice"]["pub_file"].read_bytes())
    return k


CURVE_CONF = "curve_secret_key_file = server.key_secret\ncurve_clients_dir = clients\n"


def curve_opts(sock, client, server):
    sock.curve_serverkey = server["pub"]
    sock.curve_publickey = client["pub"]
    sock.curve_secretkey = client["sec"]


class CurveDaemon(Daemon):
    """The harness's daemon, its own sockets CURVE clients with alice's keys."""

    def __init__(self, tmp_path, keys, **kw):
        self._keys = keys
        super().__init__(tmp_path, daemon_extra=CURVE_CONF + kw.pop("daemon_extra", ""), **kw)

    def try_status(self):
        if not getattr(self, "_curve_set", False):   # the context's socket defaults
            self.ctx.setsockopt(zmq.CURVE_SERVERKEY, self._keys["server"]["pub"])
            self.ctx.setsockopt(zmq.CURVE_PUBLICKEY, self._keys["alice"]["pub"])
            self.ctx.setsockopt(zmq.CURVE_SECRETKEY, self._keys["alice"]["sec"])
            self._curve_set = True
        return super().try_status()


@pytest.fixture
def cdaemon(tmp_path, keys):
    d = CurveDaemon(tmp_path, keys, analysis="n = 1024\noverlap = 0\naverage = none\n")
    yield d
    check_clean_exit(d)
    assert_no_keys_logged(d.stderr(), keys)


def assert_no_keys_logged(log, keys):
    for name, k in keys.items():
        for what in ("pub", "sec"):
            assert k[what].decode() not in log, f"{name}'s {what} key in the log"


def vibctl(d, *args, timeout_ms=1500):
    return subprocess.run([VIBCTL, "-e", d.endpoint("query"), "--timeout", str(timeout_ms),
                           *args], capture_output=True, text=True, timeout=30)


def header(channel, seq=0):
    return {"channel": channel, "fs": 1024.0, "format": "f32le", "scale": 1.0, "unit": "g",
            "seq": seq, "t0": 0.0}


def samples():
    return tone(1024.0, [100.0], [1.0], 1024)[:, 0].astype("<f4").tobytes()


def test_allowed_client_queries_subscribes_and_ingests(cdaemon, keys, tmp_path):
    st = cdaemon.status()                      # pyzmq DEALER/REQ with alice's key
    assert st["curve"]["on"] is True and st["curve"]["clients"] == 1
    assert st["curve"]["allowed"] >= 1 and st["curve"]["denied"] == 0
    cdaemon.subscriber()                       # has seen a status message
    cdaemon.push(header("ok_ch"), samples())   # PUSH with alice's key
    h, values = cdaemon.next_spectrum("ok_ch")
    assert h["channel"] == "ok_ch" and len(values) == 513
    # vibctl: by the certificate files, the server key as a file and as Z85.
    for server in (str(keys["server"]["pub_file"]), keys["server"]["pub"].decode()):
        r = vibctl(cdaemon, "--curve-key", str(keys["alice"]["sec_file"]), "--server-key",
                   server, "list", "--format", "json")
        assert r.returncode == 0, r.stderr
        assert "ok_ch" in r.stdout
    # Options before the command work too.
    r = subprocess.run([VIBCTL, "--curve-key", str(keys["alice"]["sec_file"]), "--server-key",
                        str(keys["server"]["pub_file"]), "-e", cdaemon.endpoint("query"),
                        "status"], capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    # vibsend: a WAV, every sample counted by the daemon.
    wav = tmp_path / "sent.wav"
    write_wav(wav, tone(2048.0, [50.0], [0.5], 4096).astype(np.float32), 2048)
    before = cdaemon.ingest_status()["samples_in"]
    r = subprocess.run([VIBSEND, "-e", cdaemon.endpoint("ingest"), "--pace", "max",
                        "--names", "sent", "--curve-key", str(keys["alice"]["sec_file"]),
                        "--server-key", str(keys["server"]["pub_file"]), str(wav)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 0, r.stderr
    wait_for(lambda: cdaemon.ingest_status()["samples_in"] == before + 4096,
             "vibsend's 4096 samples to arrive")


def test_vibctl_watch_with_curve(cdaemon, keys):
    base = [VIBCTL, "watch", "--publish", cdaemon.endpoint("publish"), "--timeout", "3000",
            "--server-key", str(keys["server"]["pub_file"]), "--format", "json"]
    watch = subprocess.Popen(base + ["--curve-key", str(keys["alice"]["sec_file"]), "w_ch",
                                     "--count", "1"], stdout=subprocess.PIPE,
                             stderr=subprocess.PIPE, text=True)
    try:
        time.sleep(1.5)     # past its first status message: subscribed
        cdaemon.push(header("w_ch"), samples())
        out, err = watch.communicate(timeout=20)
    finally:
        if watch.poll() is None:
            watch.kill()
            watch.wait()
    assert watch.returncode == 0, err
    assert '"channel":"w_ch"' in out.replace(" ", "")
    # mallory hears nothing, not even status: "no daemon" (exit 2).
    r = subprocess.run(base + ["--curve-key", str(keys["mallory"]["sec_file"]), "--count", "1"],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2, (r.returncode, r.stderr)


def refused_client(ctx, kind, keys):
    """A socket of the refused kinds: mallory's key (not allowed), or no CURVE."""
    def make(t):
        s = ctx.socket(t)
        s.setsockopt(zmq.LINGER, 0)
        if kind == "mallory":
            curve_opts(s, keys["mallory"], keys["server"])
        return s
    return make


@pytest.mark.parametrize("kind", ["mallory", "plain"])
def test_refused_client_can_neither_query_subscribe_nor_ingest(cdaemon, keys, kind):
    cdaemon.subscriber()
    make = refused_client(zmq.Context.instance(), kind, keys)
    denied0 = cdaemon.status()["curve"]["denied"]
    ing0 = cdaemon.ingest_status()
    # Query: no reply.
    q = make(zmq.REQ)
    q.connect(cdaemon.endpoint("query"))
    q.send(b'{"cmd":"status"}')
    assert q.poll(int(REFUSED_WAIT_S * 1000)) == 0, "a refused client got a reply"
    # Subscribe: nothing, though status goes out every second.
    s = make(zmq.SUB)
    s.setsockopt(zmq.SUBSCRIBE, b"")
    s.connect(cdaemon.endpoint("publish"))
    # Ingest: the samples never arrive.
    p = make(zmq.PUSH)
    p.connect(cdaemon.endpoint("ingest"))
    import json
    for seq in range(3):
        try:
            p.send_multipart([json.dumps(header("intruder", seq)).encode(), samples()],
                             zmq.NOBLOCK)
        except zmq.Again:
            pass
    assert s.poll(int(REFUSED_WAIT_S * 1000)) == 0, "a refused subscriber received something"
    st = cdaemon.status()
    assert all(c["name"] != "intruder" for c in st["channels"])
    ing = cdaemon.ingest_status()
    assert ing["messages"] == ing0["messages"] and ing["samples_in"] == ing0["samples_in"]
    assert ing["bad_messages"] == ing0["bad_messages"]
    if kind == "mallory":   # the ZAP handler said no to each of the three
        assert st["curve"]["denied"] >= denied0 + 3
    for sock in (q, s, p):
        sock.close(0)
    # The clients refuse the same way: vibctl and vibsend time out (exit 2).
    args = ["--curve-key", str(keys["mallory"]["sec_file"]), "--server-key",
            str(keys["server"]["pub_file"])] if kind == "mallory" else []
    r = vibctl(cdaemon, *args, "status", timeout_ms=800)
    assert r.returncode == 2 and "no reply" in r.stderr, (r.returncode, r.stderr)
    wav = cdaemon.tmp / "intruder.wav"
    write_wav(wav, tone(2048.0, [50.0], [0.5], 2048).astype(np.float32), 2048)
    r = subprocess.run([VIBSEND, "-e", cdaemon.endpoint("ingest"), "--pace", "max",
                        "--timeout", "800", "--names", "intruder", *args, str(wav)],
                       capture_output=True, text=True, timeout=30)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert cdaemon.ingest_status()["samples_in"] == ing0["samples_in"]
    if kind == "mallory":
        assert "refused a client" in cdaemon.stderr()
    # The allowed client is unaffected.
    assert cdaemon.status()["ok"]


def test_client_options_half_given(cdaemon, keys):
    r = vibctl(cdaemon, "--curve-key", str(keys["alice"]["sec_file"]), "status")
    assert r.returncode == 2 and "--curve-key needs --server-key" in r.stderr
    r = vibctl(cdaemon, "--server-key", str(keys["server"]["pub_file"]), "status")
    assert r.returncode == 2 and "--server-key needs --curve-key" in r.stderr
    # The public certificate where the secret one is needed, and the reverse.
    r = vibctl(cdaemon, "--curve-key", str(keys["alice"]["pub_file"]), "--server-key",
               str(keys["server"]["pub_file"]), "status")
    assert r.returncode == 2 and "alice.key: curve: no secret-key" in r.stderr, r.stderr
    r = vibctl(cdaemon, "--curve-key", str(keys["alice"]["sec_file"]), "--server-key",
               str(keys["server"]["sec_file"]), "status")
    assert r.returncode == 2 and "holds a secret-key" in r.stderr, r.stderr
    assert keys["alice"]["sec"].decode() not in r.stderr + r.stdout


def test_sighup_rereads_client_keys(cdaemon, keys, tmp_path):
    def can_query(who):
        s = zmq.Context.instance().socket(zmq.REQ)
        s.setsockopt(zmq.LINGER, 0)
        curve_opts(s, keys[who], keys["server"])
        s.connect(cdaemon.endpoint("query"))
        s.send(b'{"cmd":"status"}')
        ok = s.poll(1500) != 0
        s.close(0)
        return ok

    assert can_query("alice") and not can_query("mallory")
    clients = tmp_path / "clients"
    (clients / "mallory.key").write_bytes(keys["mallory"]["pub_file"].read_bytes())
    reloads = cdaemon.status()["config"]["reloads"]
    cdaemon.signal(signal.SIGHUP)
    wait_for(lambda: cdaemon.status()["config"]["reloads"] == reloads + 1, "the reload")
    assert can_query("mallory") and can_query("alice")
    assert cdaemon.status()["curve"]["clients"] == 2
    # A broken certificate refuses the reload: the keys before it stay.
    (clients / "broken.key").write_text("curve\n    public-key = \"tooshort\"\n")
    fails = cdaemon.status()["config"]["reload_failures"]
    cdaemon.signal(signal.SIGHUP)
    st = wait_for(lambda: (s := cdaemon.status())["config"]["reload_failures"] == fails + 1
                  and s, "the refused reload")
    assert "broken.key:2: public-key" in st["config"]["last_reload_error"]
    assert st["curve"]["clients"] == 2 and can_query("mallory")
    # alice removed: out after the next reload.
    (clients / "broken.key").unlink()
    (clients / "alice.key").unlink()
    cdaemon.signal(signal.SIGHUP)
    wait_for(lambda: not can_query("alice"), "alice's key to be dropped")
    assert can_query("mallory")


def check(tmp_path, text):
    conf = tmp_path / "check.conf"
    conf.write_text("[daemon]\n" + text)
    return subprocess.run([VIBD, "-c", str(conf), "--check"], cwd=tmp_path,
                          capture_output=True, text=True, timeout=30)


def test_check_reports_bad_certificates(tmp_path, keys):
    r = check(tmp_path, CURVE_CONF)
    assert r.returncode == 0, r.stderr
    assert "curve on (server key fingerprint " in r.stdout and "1 client certificate" in r.stdout
    cases = [
        ("curve_secret_key_file = nothere\ncurve_clients_dir = clients\n",
         "nothere: cannot open: No such file"),
        ("curve_secret_key_file = server.key\ncurve_clients_dir = clients\n",
         "server.key: curve: no secret-key"),
        ("curve_secret_key_file = server.key_secret\ncurve_clients_dir = none\n",
         "curve_clients_dir = none: cannot open"),
        ("curve_secret_key_file = server.key_secret\n",
         "CURVE needs both curve_secret_key_file and curve_clients_dir"),
        ("curve_clients_dir = clients\n",
         "CURVE needs both curve_secret_key_file and curve_clients_dir"),
        ("user = no_such_user_here\n", "user = no_such_user_here: no such user"),
        ("user = -x\n", "not a user name"),
    ]
    for text, want in cases:
        r = check(tmp_path, text)
        assert r.returncode == 1 and want in r.stderr, (text, r.stdout, r.stderr)
    # A loose mode on the secret certificate.
    loose = tmp_path / "loose.key_secret"
    loose.write_bytes(keys["server"]["sec_file"].read_bytes())
    loose.chmod(0o644)
    r = check(tmp_path, "curve_secret_key_file = loose.key_secret\ncurve_clients_dir = clients\n")
    assert r.returncode == 1 and "mode 0644): chmod 600 it" in r.stderr, r.stderr
    # Broken client certificates name file and line; a secret one is refused.
    clients = tmp_path / "clients"
    bad = [("bad1.key", "metadata\ncurve\n\tpublic-key = \"x\"\n", "bad1.key:3: a tab"),
           ("bad2.key", "curve\n    public-key = \"" + keys["alice"]["pub"].decode()[:-1] + "~\"\n",
            "bad2.key:2: public-key: character 40 of the key is not Z85"),
           ("bad3.key", "curve\n    secret = 1\n", "bad3.key:2: secret: unknown key in curve"),
           ("bad4.key", "# only a comment\n", "bad4.key: no curve section"),
           ("alice.key_secret", keys["alice"]["sec_file"].read_text(),
            "a secret certificate in curve_clients_dir")]
    for name, text, want in bad:
        (clients / name).write_text(text)
        r = check(tmp_path, CURVE_CONF)
        assert r.returncode == 1 and want in r.stderr, (name, r.stderr)
        assert keys["alice"]["sec"].decode() not in r.stderr
        (clients / name).unlink()
    # The daemon refuses to start the same way (exit 1, the file named).
    (clients / "bad1.key").write_text("curve\n    public-key = \"x\"\n")
    conf = tmp_path / "start.conf"
    q, p, i = free_ports(3)
    conf.write_text(f"[daemon]\nquery = tcp://127.0.0.1:{q}\npublish = tcp://127.0.0.1:{p}\n"
                    f"ingest = tcp://127.0.0.1:{i}\n" + CURVE_CONF)
    r = subprocess.run([VIBD, "-c", str(conf)], cwd=tmp_path, capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 1 and "bad1.key:2: public-key" in r.stderr, r.stderr


def test_non_loopback_bind_is_logged(tmp_path, keys):
    q, p, i = free_ports(3)
    conf = tmp_path / "wide.conf"
    conf.write_text(f"[daemon]\nquery = tcp://127.0.0.1:{q}\npublish = tcp://0.0.0.0:{p}\n"
                    f"ingest = tcp://127.0.0.1:{i}\n" + CURVE_CONF)
    log = tmp_path / "wide.log"
    proc = subprocess.Popen([VIBD, "-c", str(conf)], cwd=tmp_path, stderr=open(log, "w"),
                            stdout=subprocess.DEVNULL)
    try:
        wait_for(lambda: "running" in log.read_text(), "vibd to start")
    finally:
        proc.send_signal(signal.SIGTERM)
        assert proc.wait(10) == 0
    text = log.read_text()
    assert f"publish = tcp://0.0.0.0:{p}: not loopback" in text
    assert "CURVE lets in only the keys in curve_clients_dir" in text
    assert "query = tcp://127.0.0.1" not in text.split("not loopback")[0].split("\n")[-1]
    assert text.count("not loopback") == 1
    assert_no_keys_logged(text, keys)


def proc_ids(pid):
    """The real, effective, saved and fs uids and gids of every thread."""
    out = set()
    for tid in os.listdir(f"/proc/{pid}/task"):
        with open(f"/proc/{pid}/task/{tid}/status") as f:
            lines = dict(line.split(":", 1) for line in f if ":" in line)
        out.add((tuple(lines["Uid"].split()), tuple(lines["Gid"].split()),
                 lines["Groups"].strip()))
    return out


def test_user_drops_root(tmp_path):
    nobody = pwd.getpwnam("nobody")
    # LeakSanitizer stops the world with ptrace, which a process that changed
    # its ids (no longer dumpable) cannot do: leak checking off here only.
    d = Daemon(tmp_path, analysis="n = 1024\noverlap = 0\naverage = none\n",
               daemon_extra="user = nobody\n",
               env={"ASAN_OPTIONS": "detect_leaks=0"})
    try:
        st = d.status()          # bound before the drop, answering after it
        assert st["ok"]
        log = d.stderr()
        if os.geteuid() == 0:
            ids = proc_ids(d.proc.pid)
            want_u = (str(nobody.pw_uid),) * 4
            want_g = (str(nobody.pw_gid),) * 4
            assert all(u == want_u and g == want_g for u, g, _ in ids), ids
            assert all("0" not in groups.split() for _, _, groups in ids), ids
            assert len(ids) == 1, ids            # every thread the same
            assert f"dropped root: running as nobody (uid {nobody.pw_uid}" in log
        else:
            assert "user = nobody: not started as root" in log
        d.push(header("after_drop"), samples())  # ingest and publish still work
        d.subscriber()
        d.push(header("after_drop", 1), samples())
        d.next_spectrum("after_drop")
    finally:
        check_clean_exit(d)


def test_root_without_user_warns(tmp_path):
    d = Daemon(tmp_path)
    try:
        if os.geteuid() == 0:
            assert "running as root: set [daemon] user = NAME" in d.stderr()
        else:
            assert "running as root" not in d.stderr()
    finally:
        check_clean_exit(d)
