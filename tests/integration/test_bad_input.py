"""The bad-input catalogue (issue 6, docs/reliability.md "## Bad input"): every
case feeds the real vibd one piece of bad input and asserts both a clear error
(the reply, status last_error, or `vibd --check` output, naming the thing and
the value) and an unaffected daemon (it still answers, a tone pushed on a
fresh channel still comes out as a spectrum at its frequency, and the
accounting identity samples_in = analysed + pending + dropped holds for every
channel and source).

Cases already covered elsewhere are not repeated here; they are listed in
docs/reliability.md with their tests:
  config:   tests/integration/test_config_check.py (syntax, sections, duplicates,
            unknown keys, missing/unreadable/directory/garbage files, bad arguments),
            test_daemon_signals.py::test_sighup_broken_config_keeps_the_old_one
  ingest:   test_daemon_ingest.py::MALFORMED (bad JSON, 1 and 3 frames, ragged
            payload, unknown format, fs 0/-3/string, no channel, binary header,
            empty payload), ::test_nan_samples..., ::test_seq_gaps...,
            ::test_oversized_message..., ::test_auto_channels_off...
  query:    test_daemon_query.py::ERRORS and ::test_malformed_requests,
            test_daemon_damping.py::ERRORS
  sound:    test_source_file.py (missing, truncated, replay refusals)
  candump:  test_source_candump.py::test_malformed_lines_counted_daemon_up (5-digit
            fraction, garbage, non-hex, over-long line, timestamp backwards,
            unknown standard id)
"""
import json
import struct
import subprocess

import numpy as np
import pytest
import zmq

from daemon_harness import VIBD, Daemon, check_clean_exit, check_unaffected, wait_for, write_wav

ANALYSIS = "n = 1024\noverlap = 0.5\nscaling = amplitude\nhistory = 4\n"
_alive = iter(range(1, 100000))


def unaffected(d):
    """A fresh channel each time: its first spectrum is known to be new."""
    return check_unaffected(d, channel=f"alive{next(_alive)}")


def source_status(d, name):
    return next((s for s in d.status()["sources"] if s["name"] == name), None)


# ---------------------------------------------------------------- config ----
# (text of the whole file, the one --check line after "FILE:"): each also sent
# to a running daemon by SIGHUP, which must refuse it and run on.
CONFIG = {
    "unknown window": ("[analysis]\nwindow = bogus\n",
                       "2: [analysis] window = bogus: unknown window 'bogus' (known: "
                       "rectangular, boxcar, hann, hamming, blackman, blackmanharris, nuttall, "
                       "flattop, hft95, exponential, force)"),
    "n zero": ("[analysis]\nn = 0\n", "2: [analysis] n = 0: must be in [2, 16777216]"),
    "unknown scaling": ("[analysis]\nscaling = loud\n",
                        "2: [analysis] scaling = loud: unknown scaling 'loud' (amplitude, rms, "
                        "power, psd, asd)"),
    "overlap nan": ("[analysis]\noverlap = nan\n", "2: [analysis] overlap = nan: not a number"),
    "empty value": ("[analysis]\nn =\n", "2: [analysis] n = : empty value"),
    "bad endpoint": ("[daemon]\nquery = not-an-endpoint\n",
                     "2: [daemon] query = not-an-endpoint: not a ZeroMQ endpoint "
                     "(tcp://HOST:PORT, ipc://PATH or inproc://NAME)"),
    "same endpoint twice": ("[daemon]\nquery = tcp://127.0.0.1:5555\n"
                            "publish = tcp://127.0.0.1:5555\n",
                            "3: [daemon] publish = tcp://127.0.0.1:5555: same endpoint as query"),
    "bad boolean": ("[daemon]\nauto_channels = maybe\n",
                    "2: [daemon] auto_channels = maybe: not a boolean (true or false)"),
    "unknown source type": ("[source s]\ntype = serial\n",
                            "2: [source s] type = serial: not a source type (file, zmq, can, "
                            "candump)"),
    "file without path": ("[source s]\ntype = file\n",
                          "1: [source s] path: missing (the sound file to read)"),
    "pace negative": ("[source s]\ntype = file\npath = a.wav\npace = -2\n",
                      "4: [source s] pace = -2: speed factor must be in (0, 1000]"),
    "zmq without endpoint": ("[source z]\ntype = zmq\n",
                             "1: [source z] endpoint: missing (the producer to connect to, "
                             "e.g. tcp://host:5557)"),
    "zmq bad pattern": ("[source z]\ntype = zmq\nendpoint = tcp://127.0.0.1:5\npattern = bogus\n",
                        "4: [source z] pattern = bogus: not a socket pattern (pull, sub)"),
    "index negative": ("[source f]\ntype = file\npath = a.wav\n[channel a]\nsource = f\n"
                       "index = -1\n", "6: [channel a] index = -1: not an integer"),
    "duplicate channel": ("[source f]\ntype = file\npath = a.wav\n[channel a]\nsource = f\n"
                          "index = 0\n[channel a]\nsource = f\nindex = 1\n",
                          "7: [channel a] duplicate section (first at line 4)"),
    "can id too wide": ("[source c]\ntype = candump\npath = x.log\n[channel a]\nsource = c\n"
                        "can_id = 0x800\nfs = 100\n",
                        "4: [channel a] can_id = 0x800: wider than the 11 bits of a standard "
                        "id (set extended for a 29-bit id)"),
    "can format unknown": ("[source c]\ntype = candump\npath = x.log\n[channel a]\nsource = c\n"
                           "can_id = 0x80\nfs = 100\nformat = i17le\n",
                           "8: [channel a] format = i17le: unknown (i8 u8 i16le i16be u16le "
                           "u16be i24le i24be u24le u24be i32le i32be u32le u32be f32le f32be "
                           "f64le f64be)"),
    "can fs negative": ("[source c]\ntype = candump\npath = x.log\n[channel a]\nsource = c\n"
                        "can_id = 0x80\nfs = -100\n",
                        "7: [channel a] fs = -100: must be in (0, 1e+07] Hz"),
    "mapping past the frame": ("[source c]\ntype = candump\npath = x.log\n[channel a]\n"
                               "source = c\ncan_id = 0x80\nfs = 100\nsamples = 31\n"
                               "frame = classic\n",
                               "4: [channel a] offset = 0, samples = 31, format = i16le: the "
                               "samples end at byte 62, past the 8 bytes of a classic frame "
                               "(frame = classic)"),
    "scale zero": ("[source f]\ntype = file\npath = a.wav\n[channel a]\nsource = f\nindex = 0\n"
                   "scale = 0\n", "7: [channel a] scale = 0: must not be 0"),
    "channel without name": ("[channel]\n", "1: [channel] needs a name: [channel NAME]"),
    "source name of two words": ("[source bad name!]\ntype = file\npath = a.wav\n",
                                 "1: [source bad ...] a name is one word: [source NAME]"),
}


@pytest.fixture(scope="module")
def cfg_daemon(tmp_path_factory):
    d = Daemon(tmp_path_factory.mktemp("cfg"), analysis=ANALYSIS)
    yield d
    check_clean_exit(d)


def sighup_refused(d, text):
    """SIGHUP with the config file as it is now: refused, the old one runs on."""
    before = d.status()["config"]
    d.signal(__import__("signal").SIGHUP)
    st = wait_for(lambda: (s := d.status())["config"]["reload_failures"] ==
                  before["reload_failures"] + 1 and s, "the reload to be refused")
    err = st["config"]["last_reload_error"]
    assert text in err and "the previous configuration runs on" in err, err
    assert st["config"]["reloads"] == before["reloads"]
    assert st["endpoints"]["query"] == d.endpoint("query")


@pytest.mark.parametrize("case", sorted(CONFIG))
def test_config(cfg_daemon, case):
    text, line = CONFIG[case]
    d = cfg_daemon
    d.conf.write_text(text)
    r = subprocess.run([VIBD, "-c", str(d.conf), "--check"], capture_output=True, text=True,
                       timeout=30)
    assert r.returncode == 1 and r.stdout == ""
    assert r.stderr == f"{d.conf}:{line}\n"
    sighup_refused(d, f"{d.conf}:{line}")
    unaffected(d)


def test_config_file_deleted_before_sighup(cfg_daemon):
    d = cfg_daemon
    if d.conf.exists():
        d.conf.unlink()
    sighup_refused(d, f"{d.conf}: cannot open: No such file or directory")
    unaffected(d)


def test_config_file_replaced_by_a_directory_before_sighup(cfg_daemon):
    d = cfg_daemon
    if d.conf.exists():
        d.conf.unlink()
    d.conf.mkdir()
    try:
        sighup_refused(d, f"{d.conf}: not a regular file (a directory)")
        unaffected(d)
    finally:
        d.conf.rmdir()
        d.write_config()


# ---------------------------------------------------------------- ingest ----
G = {"channel": "bad", "fs": 8192.0, "format": "f32le"}
F = bytes(64)


def J(o):
    return json.dumps(o).encode()


# name -> (frames, the text the source's last_error must end with)
INGEST = {
    "header over 64 KiB": ([J({**G, "pad": "x" * 70000}), F],
                           "ingest header of 70062 bytes exceeds the 65536-byte limit"),
    "header an array": ([b"[1,2,3]", F], "ingest header: expected a JSON object, got an array"),
    "header null": ([b"null", F], "ingest header: invalid JSON at byte 4: '[' or '{' expected "
                                  "near 'null'"),
    "header empty": ([b"", F], "ingest header is empty: expected a JSON object"),
    "trailing bytes": ([J(G) + b" x", F],
                       "ingest header: invalid JSON at byte 53: end of file expected near 'x'"),
    "duplicate key": ([b'{"channel":"bad","channel":"b2","fs":8192,"format":"f32le"}', F],
                      "ingest header: invalid JSON at byte 26: duplicate object key near "
                      "'\"channel\"'"),
    "invalid UTF-8": ([b'{"channel":"\xff\xfe","fs":100,"format":"f32le"}', F],
                      "ingest header: invalid JSON at byte 12: unable to decode byte 0xff "
                      "near '\"'"),
    "NUL in a string": ([b'{"channel":"a\\u0000b","fs":100,"format":"f32le"}', F],
                        "\\u0000 is not allowed"),
    "fs NaN": ([b'{"channel":"bad","fs":NaN,"format":"f32le"}', F],
               "ingest header: invalid JSON at byte 25: invalid token near 'NaN'"),
    "fs infinite": ([b'{"channel":"bad","fs":1e999,"format":"f32le"}', F],
                    "real number overflow near '1e999'"),
    "fs null": ([J({**G, "fs": None}), F], "fs: expected a number (Hz), got null"),
    "fs huge": ([J({**G, "fs": 1e8}), F], "fs = 100000000: above the limit of 1e+07 Hz"),
    "fs missing": ([J({"channel": "bad", "format": "f32le"}), F],
                   "missing 'fs' (sampling rate in Hz)"),
    "format missing": ([J({"channel": "bad", "fs": 100.0}), F],
                       "missing 'format' (f32le, f64le, i16le or i32le)"),
    "format a number": ([J({**G, "format": 4}), F], "format: expected a string, got an integer"),
    "channel a number": ([J({**G, "channel": 7}), F],
                         "channel: expected a string, got an integer"),
    "channels a string": ([J({"channels": "a,b", "fs": 100.0, "format": "f32le"}), F],
                          "channels: expected an array of strings, got a string"),
    "channels empty": ([J({"channels": [], "fs": 100.0, "format": "f32le"}), F],
                       "channels is an empty array: name at least one channel"),
    "channels repeated": ([J({"channels": ["a", "a"], "fs": 100.0, "format": "f32le"}), F],
                          "channels[1] = 'a' repeats channels[0]"),
    "65 channels": ([J({"channels": [f"c{i}" for i in range(65)], "fs": 100.0,
                        "format": "f32le"}), bytes(65 * 4)],
                    "channels has 65 names: at most 64 allowed"),
    "channel and channels": ([J({"channel": "a", "channels": ["b"], "fs": 100.0,
                                 "format": "f32le"}), F],
                             "both 'channel' and 'channels' given: use one"),
    "name with a slash": ([J({**G, "channel": "a/b"}), F],
                          "channel = 'a/b': '/' is not allowed in a channel name (it is a topic "
                          "level)"),
    "name with a space": ([J({**G, "channel": "a b"}), F],
                          "channel = 'a b': byte 0x20 at 1 is not printable ASCII (space "
                          "excluded)"),
    "name of 65 bytes": ([J({**G, "channel": "x" * 65}), F],
                         "is 65 bytes long: at most 64 allowed"),
    "length disagrees with channels": ([J({"channels": ["a", "b", "c"], "fs": 100.0,
                                           "format": "f32le"}), bytes(64)],
                                       "payload of 64 bytes is not a whole number of f32le "
                                       "samples for 3 channels (12 bytes per frame)"),
    "i16le odd length": ([J({**G, "format": "i16le"}), bytes(33)],
                         "payload of 33 bytes is not a whole number of i16le samples for 1 "
                         "channel (2 bytes per frame)"),
    "f64le not a multiple of 8": ([J({**G, "format": "f64le"}), bytes(12)],
                                  "payload of 12 bytes is not a whole number of f64le samples "
                                  "for 1 channel (8 bytes per frame)"),
    "seq a string": ([J({**G, "seq": "1"}), F], "seq: expected an integer, got a string"),
    "seq negative": ([J({**G, "seq": -1}), F], "seq = -1: must be >= 0"),
    "seq fractional": ([J({**G, "seq": 1.5}), F], "seq: expected an integer, got a number"),
    "t0 a string": ([J({**G, "t0": "now"}), F], "t0: expected a number (seconds), got a string"),
    "scale zero": ([J({**G, "scale": 0}), F], "scale = 0: must be a finite nonzero number"),
    "scale a string": ([J({**G, "scale": "2"}), F], "scale: expected a number, got a string"),
    "unit of 40 bytes": ([J({**G, "unit": "u" * 40}), F], "is 40 bytes long: at most 32 allowed"),
    "unit with a control byte": ([J({**G, "unit": "g\u0001"}), F],
                                 "unit = 'g\\x01': control character at byte 1"),
    "unit a number": ([J({**G, "unit": 9}), F], "unit: expected a string, got an integer"),
    "four frames": ([J(G), F, F, F], "ingest message of 4 frames: expected 2 (JSON header, "
                                     "samples)"),
}


@pytest.fixture(scope="module")
def daemon(tmp_path_factory):
    d = Daemon(tmp_path_factory.mktemp("ingest"), analysis=ANALYSIS)
    yield d
    check_clean_exit(d)


@pytest.mark.parametrize("case", sorted(INGEST))
def test_ingest(daemon, case):
    frames, text = INGEST[case]
    d = daemon
    before = d.ingest_status()
    names_before = {c["name"] for c in d.status()["channels"]}
    d.push(frames[0], frames[1:])
    ing = wait_for(lambda: (s := d.ingest_status())["bad_messages"] ==
                   before["bad_messages"] + 1 and s, "the bad message counted")
    assert ing["last_error"].startswith(f"ingest {d.endpoint('ingest')}: message from ")
    assert ing["last_error"].endswith(text) or text in ing["last_error"], ing["last_error"]
    # Refused whole: nothing taken, no channel made.
    assert ing["messages"] == before["messages"]
    assert ing["accounting"]["samples_in"] == before["accounting"]["samples_in"]
    assert {c["name"] for c in d.status()["channels"]} == names_before
    unaffected(d)


def test_ingest_mid_stream_unit_change_restarts_and_counts(daemon):
    """Not refused but accounted: a unit change on a live channel restarts it,
    its pending samples counted as dropped (restart)."""
    d = daemon
    d.push({"channel": "unitchg", "fs": 4096.0, "format": "f32le", "unit": "g"}, bytes(4 * 300))
    d.push({"channel": "unitchg", "fs": 4096.0, "format": "f32le", "unit": "m/s^2"},
           bytes(4 * 100))
    c = wait_for(lambda: (c := d.channel_status("unitchg")) and c["samples_in"] == 400 and c,
                 "both messages")
    assert c["restarts"] == 1 and c["dropped"]["restart"] == 300
    assert "unit 'g' -> 'm/s^2'" in c["last_restart"]
    assert c["samples_pending"] == 100
    unaffected(d)


def test_ingest_zero_frame_payload_of_two_channels(daemon):
    """A payload shorter than one frame (4 bytes for 2 f32 channels)."""
    d = daemon
    before = d.ingest_status()["bad_messages"]
    d.push({"channels": ["z0", "z1"], "fs": 100.0, "format": "f32le"}, bytes(4))
    ing = wait_for(lambda: (s := d.ingest_status())["bad_messages"] == before + 1 and s,
                   "the message refused")
    assert "payload of 4 bytes is not a whole number of f32le samples for 2 channels" in \
        ing["last_error"]
    unaffected(d)


# ----------------------------------------------------------------- query ----
QUERY = [
    ({"cmd": "status", "verbose": True},
     "status: unknown argument 'verbose' (it takes no arguments)"),
    ({"cmd": "list", "channel": "ch"}, "list: unknown argument 'channel' (it takes no arguments)"),
    ({"cmd": 5}, "cmd: expected a string, got an integer"),
    ({"cmd": None}, "cmd: expected a string, got null"),
    ({"channel": "ch"}, "request has no 'cmd'"),
    ({"cmd": "history"}, "history: missing argument 'channel'"),
    ({"cmd": "history", "channel": "ch", "count": 2000},
     "history: count = 2000: must be from 1 to 1024"),
    ({"cmd": "history", "channel": "ch", "count": -1},
     "history: count = -1: must be from 1 to 1024"),
    ({"cmd": "history", "channel": "ch", "count": 2.5},
     "history: count: expected an integer, got a number"),
    ({"cmd": "history", "channel": "ch", "cnt": 2},
     "history: unknown argument 'cnt' (it takes: channel, count)"),
    ({"cmd": "reset"}, "reset: missing argument 'channel'"),
    ({"cmd": "reset", "channel": ["ch"]}, "reset: channel: expected a string, got an array"),
    ({"cmd": "reset", "channel": "ch", "all": True},
     "reset: unknown argument 'all' (it takes: channel)"),
    ({"cmd": "replay"}, "replay: missing argument 'path'"),
    ({"cmd": "replay", "path": 3}, "replay: path: expected a string, got an integer"),
    ({"cmd": "replay", "path": ""}, "replay: path is empty"),
    ({"cmd": "replay", "path": "a\u0001.wav"},
     "replay: path 'a\\x01.wav': control character at byte 1"),
    ({"cmd": "replay", "path": "a.wav", "pace": "fast"},
     "replay: pace = 'fast': expected \"realtime\", \"max\" or a speed factor (a number > 0)"),
    ({"cmd": "replay", "path": "a.wav", "pace": -1},
     "replay: pace = -1: a speed factor must be > 0 and <= 1e+06"),
    ({"cmd": "replay", "path": "a.wav", "pace": 1e7},
     "replay: pace = 10000000: a speed factor must be > 0 and <= 1e+06"),
    ({"cmd": "replay", "path": "a.wav", "channels": ["x"]},
     "replay: channels: expected an object {\"index\": \"name\"}, got an array"),
    ({"cmd": "replay", "path": "a.wav", "channels": {"01": "x"}},
     "replay: channels key '01': expected a file channel index from 0 to 1023"),
    ({"cmd": "replay", "path": "a.wav", "channels": {"0": "x", "1": "x"}},
     "replay: channel 'x' is mapped from file channels 0 and 1"),
    ({"cmd": "replay", "path": "a.wav", "channels": {"0": 5}},
     "replay: channels[\"0\"]: expected a channel name, got an integer"),
    ({"cmd": "replay", "path": "a.wav", "channels": {"0": "a/b"}},
     "replay: channels[\"0\"] = 'a/b': '/' is not allowed in a channel name (it is a topic "
     "level)"),
    ({"cmd": "replay", "path": "a.wav", "channels": {str(i): f"c{i}" for i in range(65)}},
     "replay: channels has 65 entries: at most 64"),
    ({"cmd": "replay", "path": "a.wav", "loop": True},
     "replay: unknown argument 'loop' (it takes: path, pace, channels)"),
    ({"cmd": "spectrum", "channel": ""},
     "spectrum: channel is empty: a channel name needs 1 to 64 characters"),
    ({"cmd": "spectrum", "channel": "x" * 100}, "is 100 bytes long: at most 64 allowed"),
    ({"cmd": "damping", "channel": "ch", "signal": None},
     "damping: signal: expected true or false, got null"),
]

RAW = [
    (b'{"cmd":"list","cmd":"status"}',
     "request: invalid JSON at byte 19: duplicate object key near '\"cmd\"'"),
    (b'{"cmd":"list"} x', "request: invalid JSON at byte 16: end of file expected near 'x'"),
    (b'"list"', "request: invalid JSON at byte 6: '[' or '{' expected near '\"list\"'"),
    (b'{"cmd":"li\xffst"}', "request: invalid JSON at byte 10: unable to decode byte 0xff"),
    (b"null", "request: invalid JSON at byte 4: '[' or '{' expected near 'null'"),
    (b'{"cmd":"list"}\x00', "request: invalid JSON at byte 15: end of file expected"),
    (bytes(range(256)), "request: invalid JSON"),
]


def query_refused(d, frames, text, exact=False):
    before = d.status()["query"]
    reply = d.request(frames)
    rep = json.loads(reply[0])
    assert rep["ok"] is False and len(reply) == 1, rep
    assert (rep["error"] == text) if exact else (text in rep["error"]), rep
    q = d.status()["query"]
    assert q["errors"] == before["errors"] + 1 and q["last_error"] == rep["error"]


@pytest.mark.parametrize("req,text", QUERY, ids=[json.dumps(r)[:60] for r, _ in QUERY])
def test_query(daemon, req, text):
    query_refused(daemon, json.dumps(req).encode(), text,
                  exact=not text.startswith("is ") and "x" * 100 not in json.dumps(req))
    unaffected(daemon)


@pytest.mark.parametrize("raw,text", RAW, ids=[repr(r[:16]) for r, _ in RAW])
def test_query_raw(daemon, raw, text):
    query_refused(daemon, raw, text)
    unaffected(daemon)


def test_query_of_16_mib_gets_an_error_reply(daemon):
    big = b'{"cmd":"list","x":"' + b"a" * (16 * 1024 * 1024 - 21) + b'"}'
    assert len(big) == 16 * 1024 * 1024
    query_refused(daemon, big, "request of 16777216 bytes exceeds the 65536-byte limit",
                  exact=True)
    unaffected(daemon)


def test_query_over_16_mib_drops_that_connection_only(daemon):
    """Beyond ZMQ_MAXMSGSIZE libzmq drops the connection: no reply, and the
    daemon serves everyone else."""
    d = daemon
    s = d.ctx.socket(zmq.DEALER)
    s.setsockopt(zmq.LINGER, 0)
    s.connect(d.endpoint("query"))
    try:
        s.send(b"{" + b" " * (16 * 1024 * 1024 + 1) + b"}")
        assert not s.poll(1000), "a reply to a frame beyond ZMQ_MAXMSGSIZE"
    finally:
        s.close()
    unaffected(d)


# ---------------------------------------------------------- sound files ----
def sound_files(rec):
    write_wav(rec / "good.wav", np.zeros((1000, 1), "<f4"), 8000)
    good = (rec / "good.wav").read_bytes()
    files = {}

    def put(name, data):
        (rec / f"{name}.wav").write_bytes(data)
        files[name] = f"{name}.wav"

    write_wav(rec / "zero_frames.wav", np.zeros((0, 1), "<f4"), 8000)
    files["zero_frames"] = "zero_frames.wav"
    put("corrupted_header", good[:12] + b"\xde\xad\xbe\xef" * 8 + good[44:])
    put("not_audio", b"hello, this is not audio\n" * 10)
    b = bytearray(good)
    b[24:28] = struct.pack("<I", 0)                  # sample rate 0 Hz
    put("zero_hz", bytes(b))
    b = bytearray(good)
    b[20:22] = struct.pack("<H", 0x55)              # MPEG layer 3 in a WAV: unsupported
    put("unsupported_encoding", bytes(b))
    b = bytearray(good)
    b[22:24] = struct.pack("<H", 0)                  # zero channels
    put("zero_channels", bytes(b))
    put("empty_file", b"")
    (rec / "a_directory.wav").mkdir()
    files["a_directory"] = "a_directory.wav"
    return files


SOUND = {
    "zero_frames": "no frames (an empty recording)",
    "corrupted_header": "not a sound file libsndfile can read (Error in WAV file. No 'data' "
                        "chunk marker.)",
    "not_audio": "not a sound file libsndfile can read (Format not recognised.)",
    "zero_hz": "not a sound file libsndfile can read (Internal error : SF_INFO struct "
               "incomplete.)",
    "unsupported_encoding": "not a sound file libsndfile can read (Error in WAV/W64/RF64 "
                            "file. Malformed 'fmt ' chunk.)",
    "zero_channels": "not a sound file libsndfile can read (Channel count is zero.)",
    "empty_file": "not a sound file libsndfile can read (Format not recognised.)",
    "a_directory": "not a regular file",
}


@pytest.fixture(scope="module")
def sound_daemon(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("sound")
    rec = tmp / "recordings"
    rec.mkdir()
    files = sound_files(rec)
    extra = "".join(f"[source s_{n}]\ntype = file\npath = recordings/{f}\npace = max\n"
                    f"[channel c_{n}]\nsource = s_{n}\nindex = 0\n" for n, f in files.items())
    d = Daemon(tmp, analysis=ANALYSIS, extra=extra)
    yield d
    check_clean_exit(d)


@pytest.mark.parametrize("case", sorted(SOUND))
def test_sound_file(sound_daemon, case):
    d, text = sound_daemon, SOUND[case]
    # As a configured source: state error, the reason in status.
    s = source_status(d, f"s_{case}")
    assert s["state"] == "error", s
    assert s["last_error"].startswith(f"[source s_{case}] recordings/{case}.wav: ")
    assert text in s["last_error"], s["last_error"]
    assert d.channel_status(f"c_{case}")["samples_in"] == 0
    # As a replay: refused with the reason, nothing made.
    rep, _ = d.query({"cmd": "replay", "path": f"{case}.wav", "pace": "max",
                      "channels": {"0": f"r_{case}"}})
    assert rep["ok"] is False and rep["error"].startswith(f"replay: '{case}.wav': "), rep
    assert text in rep["error"], rep
    assert d.channel_status(f"r_{case}") is None
    unaffected(d)


# ------------------------------------------------------- candump and CAN ----
FS = 8192.0
T0 = 1700000000


def good_line(k, can_id="181"):
    """Frame k: counter k, three int16 samples of a 1024 Hz tone."""
    x = np.round(8000 * np.sin(2 * np.pi * 1024.0 * (3 * k + np.arange(3)) / FS)).astype("<i2")
    return f"({T0}.{k * 100:06d}) can0 {can_id}#{k % 256:02X}{x.tobytes().hex().upper()}"


def bad_stamp(k):
    return f"({T0}.{k * 100 + 50:06d})"


GOOD_FRAMES = 40
BAD_AT = 20      # the bad line comes after good frame BAD_AT - 1 (line BAD_AT + 1)

# name -> (the bad line after frame BAD_AT - 1, expected text): malformed lines
CANDUMP = {
    "classic of 9 bytes": ("can0 181#001122334455667788",
                           "more than 8 data bytes in a classic frame"),
    "odd hex digits": ("can0 181#012", "data byte 1 has a single hex digit"),
    "FD of 9 bytes": ("can0 181##1" + "00" * 9,
                      "FD frame of 9 data bytes; FD lengths are 0..8, 12, 16, 20, 24, 32, 48, 64"),
    "FD flags not hex": ("can0 181##G00", "'G' after '##'; one hex flags digit expected"),
    "id of 4 digits": ("can0 1234#00", "CAN id of 4 hex digits; 3 (standard) or 8 (extended) "
                                      "expected"),
    "no frame": ("can0", "no frame after interface can0"),
    "interface too long": ("thisnameistoolongforcan 181#00",
                           "interface name longer than 15 characters"),
    "remote of length 9": ("can0 181#R9", "remote frame length 9; 0..8 expected"),
    "trailing text": ("can0 181#00112233445566 trailing", "'t' after the frame"),
    "error frame as remote": ("can0 20000004#R", "an error frame cannot be remote"),
}

# name -> (the frame text, counter key in the route's rejected, or a source counter)
CANFRAME = {
    "too short for the mapping": ("181#0011", "frame too short"),
    "FD frame on a classic mapping": ("181##1" + "00" * 12, "FD frame on a classic mapping"),
    "remote frame": ("181#R", "remote frame"),
    "duplicate counter": (None, "duplicate counter"),
    "error frame (bus off)": ("20000040#0000000000000000", "bus_off"),
    "error frame (error-passive)": ("20000004#0010000000000000", "error_passive"),
    "error frame (rx warning)": ("20000004#0004000000000000", "other"),
    "unknown extended id": ("12345678#0011223344556677", "unmatched_frames"),
}


def candump_log(path, bad_text):
    lines = [good_line(k) for k in range(GOOD_FRAMES)]
    if bad_text is None:        # a repeat of the previous frame's counter
        bad = f"{bad_stamp(BAD_AT - 1)} {good_line(BAD_AT - 1).split(' ', 1)[1]}"
    else:
        bad = f"{bad_stamp(BAD_AT - 1)} {bad_text}"
    lines.insert(BAD_AT, bad)
    path.write_text("\n".join(lines) + "\n")


def can_channel(name, source):
    return (f"[channel {name}]\nsource = {source}\ncan_id = 0x181\nlayout = packed\n"
            f"format = i16le\nsamples = 3\noffset = 1\nseq_byte = 0\nfs = {FS}\n"
            f"scale = 0.0001\nunit = g\n")


def key(name):
    return "".join(ch if ch.isalnum() else "_" for ch in name)


@pytest.fixture(scope="module")
def can_daemon(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("can")
    extra = ""
    for name, (line, _) in CANDUMP.items():
        candump_log(tmp / f"{key(name)}.log", line)
        extra += (f"[source l_{key(name)}]\ntype = candump\npath = {tmp / key(name)}.log\n"
                  f"pace = max\n" + can_channel(f"l_{key(name)}", f"l_{key(name)}"))
    for name, (frame, _) in CANFRAME.items():
        candump_log(tmp / f"{key(name)}.log", None if frame is None else f"can0 {frame}")
        extra += (f"[source f_{key(name)}]\ntype = candump\npath = {tmp / key(name)}.log\n"
                  f"pace = max\n" + can_channel(f"f_{key(name)}", f"f_{key(name)}"))
    d = Daemon(tmp, analysis=ANALYSIS, extra=extra)
    yield d
    check_clean_exit(d)


def done(d, name):
    return wait_for(lambda: (s := source_status(d, name))["state"] == "done" and s,
                    f"source {name} to finish")


@pytest.mark.parametrize("case", sorted(CANDUMP))
def test_candump_line(can_daemon, case):
    d, name = can_daemon, f"l_{key(case)}"
    s = done(d, name)
    _, text = CANDUMP[case]
    assert s["bad_lines"] == 1 and s["errors"] == 1, s
    assert s["last_error"].startswith(f"[source {name}] ") and \
        f".log line {BAD_AT + 1}: column " in s["last_error"], s["last_error"]
    assert text in s["last_error"], s["last_error"]
    # Skipped, the rest decoded: every good frame's samples went in.
    assert s["frames"] == GOOD_FRAMES and s["channels"][name]["frames"] == GOOD_FRAMES
    assert d.channel_status(name)["samples_in"] == 3 * GOOD_FRAMES
    unaffected(d)


@pytest.mark.parametrize("case", sorted(CANFRAME))
def test_can_frame(can_daemon, case):
    d, name = can_daemon, f"f_{key(case)}"
    s = done(d, name)
    _, what = CANFRAME[case]
    assert s["bad_lines"] == 0 and s["frames"] == GOOD_FRAMES + 1, s
    route = s["channels"][name]
    if what in route["rejected"]:
        assert route["rejected"][what] == 1, route
        assert sum(route["rejected"].values()) == 1
        assert f"CAN id 0x181: {what}" in d.stderr() or what in s["last_error"]
        assert s["errors"] == 1 and what in s["last_error"], s["last_error"]
    elif what == "unmatched_frames":
        assert s["unmatched_frames"] == 1 and sum(route["rejected"].values()) == 0
    else:
        assert s["error_frames"]["total"] == 1 and s["error_frames"][what] == 1, s
        assert s["last_error"].startswith(f"[source {name}]: ") and \
            any(w in s["last_error"] for w in ("bus off", "error-passive", "error frame 0x"))
    # The good frames all decoded, no gap made of the bad one.
    assert route["frames"] == GOOD_FRAMES and route["gaps"] == 0
    assert d.channel_status(name)["samples_in"] == 3 * GOOD_FRAMES
    unaffected(d)


def test_catalogue_has_at_least_40_cases():
    n = (len(CONFIG) + 2 + len(INGEST) + 2 + len(QUERY) + len(RAW) + 2 + len(SOUND)
         + len(CANDUMP) + len(CANFRAME))
    assert n >= 40, n
