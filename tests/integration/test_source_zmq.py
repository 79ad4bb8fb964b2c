"""The real vibd's `type = zmq` source: a pyzmq producer BINDS on an ephemeral
loopback port and vibd connects to it (PULL to a PUSH, SUB to a PUB).  Tones
come out as spectra with the right peak, in the configured channel's unit and
scale; a malformed message or an unknown channel is counted in the source's
status while the daemon runs on; a producer that goes away and comes back on
the same port is reconnected to and its data flows again."""
import json
import time

import numpy as np
import pytest
import zmq

from daemon_harness import WAIT_S, Daemon, check_clean_exit, tone, wait_for

FS = 8192.0
N = 1024
# One spectrum per message of N samples: no averaging, no overlap, nothing pending.
ANALYSIS = f"n = {N}\nwindow = hann\noverlap = 0\nscaling = amplitude\naverage = none\n" \
           "peaks = 3\nhistory = 4\n"


def source_config(name, port, pattern):
    return f"[source {name}]\ntype = zmq\nendpoint = tcp://127.0.0.1:{port}\npattern = {pattern}\n"


def source_status(d, name):
    return next(s for s in d.status()["sources"] if s["name"] == name)


def wait_source(d, name, cond, what):
    return wait_for(lambda: (s := source_status(d, name)) and cond(s) and s, what)


def producer(ctx, kind):
    """A PUSH or PUB socket bound on an ephemeral loopback port."""
    s = ctx.socket(kind)
    s.setsockopt(zmq.LINGER, 0)
    s.setsockopt(zmq.SNDTIMEO, int(WAIT_S * 1000))
    port = s.bind_to_random_port("tcp://127.0.0.1")
    return s, port


def message(channel, freq, amp, seq, unit="g"):
    x = tone(FS, [freq], [amp], N)[:, 0].astype("<f4")
    h = {"channel": channel, "fs": FS, "format": "f32le", "scale": 1.0, "unit": unit, "seq": seq}
    return [json.dumps(h).encode(), x.tobytes()]


def check_peak(h, freq, value):
    assert h["fs"] == FS and h["n"] == N and h["df"] == FS / N
    peak = h["peaks"][0]
    assert abs(peak["freq_hz"] - freq) < h["df"] / 2, h["peaks"]
    assert peak["value"] == pytest.approx(value, rel=1e-3)


@pytest.fixture
def ctx():
    c = zmq.Context()
    yield c
    c.destroy(linger=0)


def test_pull_tone_arrives_in_the_channels_unit_and_scale(tmp_path, ctx):
    push, port = producer(ctx, zmq.PUSH)
    d = Daemon(tmp_path, analysis=ANALYSIS,
               extra=source_config("prod", port, "pull") +
               "[channel acc]\nsource = prod\nunit = g\nscale = 2\n")
    try:
        st = wait_source(d, "prod", lambda s: s["state"] == "running", "the source to connect")
        assert st["type"] == "zmq" and st["pattern"] == "pull" and st["connected"] is True
        assert st["endpoint"] == f"tcp://127.0.0.1:{port}" and st["connects"] == 1
        d.subscriber()
        # 1000 Hz is bin 125 exactly: amplitude 0.5, times the channel's scale 2.
        push.send_multipart(message("acc", 1000.0, 0.5, 0, unit="V"))
        h, values = d.next_spectrum("acc")
        check_peak(h, 1000.0, 1.0)
        assert h["channel_unit"] == "g" and len(values) == N // 2 + 1
        ch = d.channel_status("acc")
        assert ch["source"] == "prod"
        st = wait_source(d, "prod", lambda s: s["messages"] == 1, "the message counted")
        assert st["samples_in"] == N and st["bad_messages"] == 0
        # The ingest socket may not feed a channel configured on this source.
        d.push({"channel": "acc", "fs": FS, "format": "f32le"}, b"\0" * 16)
        ing = wait_for(lambda: (s := d.ingest_status()) and s["bad_messages"] == 1 and s,
                       "ingest to refuse the channel")
        assert "channel acc belongs to [source prod]" in ing["last_error"]
    finally:
        check_clean_exit(d)


def test_sub_tone_arrives_on_an_auto_channel(tmp_path, ctx):
    pub, port = producer(ctx, zmq.PUB)
    d = Daemon(tmp_path, analysis=ANALYSIS, extra=source_config("bus", port, "sub"))
    try:
        wait_source(d, "bus", lambda s: s["state"] == "running", "the source to connect")
        sub = d.subscriber()
        # Slow joiner: a connected SUB may not have its subscription at the PUB
        # yet, so publish until the first spectrum shows up (bounded).
        end = time.monotonic() + WAIT_S
        h = None
        seq = 0
        while h is None:
            assert time.monotonic() < end, "no spectrum of sv through the SUB source"
            pub.send_multipart(message("sv", 2504.0, 0.25, seq))
            seq += 1
            stop = time.monotonic() + 0.1
            while h is None and (left := stop - time.monotonic()) > 0:
                if sub.poll(int(left * 1000) + 1):
                    f = sub.recv_multipart()
                    if f[0] == b"spectrum/sv":
                        h = json.loads(f[1])
        check_peak(h, 2504.0, 0.25)    # bin 313
        ch = d.channel_status("sv")
        assert ch["source"] == "bus"   # created for this source (auto_channels on)
        st = source_status(d, "bus")
        assert st["pattern"] == "sub" and st["messages"] >= 1 and st["bad_messages"] == 0
        # An auto channel of this source is not fed by the ingest socket.
        d.push({"channel": "sv", "fs": FS, "format": "f32le"}, b"\0" * 16)
        ing = wait_for(lambda: (s := d.ingest_status()) and s["bad_messages"] == 1 and s,
                       "ingest to refuse the channel")
        assert "channel sv was created for source bus" in ing["last_error"]
    finally:
        check_clean_exit(d)


def test_malformed_and_unknown_are_counted_and_data_goes_on(tmp_path, ctx):
    push, port = producer(ctx, zmq.PUSH)
    d = Daemon(tmp_path, analysis=ANALYSIS, daemon_extra="auto_channels = false",
               extra=source_config("prod", port, "pull") + "[channel acc]\nsource = prod\n")
    try:
        wait_source(d, "prod", lambda s: s["state"] == "running", "the source to connect")
        push.send_multipart([b"{not json", b"\0" * 16])
        st = wait_source(d, "prod", lambda s: s["bad_messages"] == 1, "the bad message counted")
        assert st["last_error"].startswith(f"[source prod] zmq tcp://127.0.0.1:{port}: "
                                           "message from 127.0.0.1: ingest header")
        assert st["errors"] == 1 and st["messages"] == 0
        push.send_multipart([json.dumps({"channel": "nobody", "fs": FS,
                                         "format": "f32le"}).encode(), b"\0" * 16])
        st = wait_source(d, "prod", lambda s: s["bad_messages"] == 2, "the unknown channel")
        assert "unknown channel 'nobody' (auto_channels = false)" in st["last_error"]
        assert st["dropped"]["unknown_channel"] == 4 and st["dropped"]["refused"] == 0
        assert d.channel_status("nobody") is None
        d.subscriber()
        push.send_multipart(message("acc", 1000.0, 0.5, 0))
        h, _ = d.next_spectrum("acc")
        check_peak(h, 1000.0, 0.5)
        assert source_status(d, "prod")["state"] == "running"
    finally:
        check_clean_exit(d)


def test_producer_restarted_on_the_same_port_data_resumes(tmp_path, ctx):
    push, port = producer(ctx, zmq.PUSH)
    d = Daemon(tmp_path, analysis=ANALYSIS,
               extra=source_config("prod", port, "pull") + "[channel acc]\nsource = prod\n")
    try:
        wait_source(d, "prod", lambda s: s["state"] == "running", "the source to connect")
        d.subscriber()
        push.send_multipart(message("acc", 1000.0, 0.5, 0))
        check_peak(d.next_spectrum("acc")[0], 1000.0, 0.5)
        push.close(linger=0)
        st = wait_source(d, "prod", lambda s: s["state"] == "retrying", "the disconnect")
        assert st["connected"] is False and st["disconnects"] == 1
        assert "the producer went away" in st["last_error"]
        push = ctx.socket(zmq.PUSH)
        push.setsockopt(zmq.LINGER, 0)
        push.setsockopt(zmq.SNDTIMEO, int(WAIT_S * 1000))
        push.bind(f"tcp://127.0.0.1:{port}")
        st = wait_source(d, "prod", lambda s: s["state"] == "running", "the reconnect")
        assert st["connects"] == 2
        # Another tone, so the spectrum is known to come from the new producer.
        push.send_multipart(message("acc", 2000.0, 0.3, 1))
        check_peak(d.next_spectrum("acc")[0], 2000.0, 0.3)
        assert source_status(d, "prod")["messages"] == 2
        assert d.channel_status("acc")["seq_gaps"] == 0
    finally:
        check_clean_exit(d)


def test_producer_started_after_vibd_is_waited_for(tmp_path, ctx):
    push, port = producer(ctx, zmq.PUSH)
    push.close(linger=0)               # the port is known, nobody listens there
    d = Daemon(tmp_path, analysis=ANALYSIS,
               extra=source_config("prod", port, "pull") + "[channel acc]\nsource = prod\n")
    try:
        st = wait_source(d, "prod", lambda s: s["last_error"], "the failed connects told")
        assert st["state"] == "retrying" and st["connected"] is False and st["connects"] == 0
        assert st["last_error"] == (f"[source prod] endpoint = tcp://127.0.0.1:{port}: "
                                    "no producer to connect to; retrying")
        assert st["errors"] == 1        # once, not once per retry
        push = ctx.socket(zmq.PUSH)
        push.setsockopt(zmq.LINGER, 0)
        push.setsockopt(zmq.SNDTIMEO, int(WAIT_S * 1000))
        push.bind(f"tcp://127.0.0.1:{port}")
        wait_source(d, "prod", lambda s: s["state"] == "running", "the connect")
        d.subscriber()
        push.send_multipart(message("acc", 1000.0, 0.5, 0))
        check_peak(d.next_spectrum("acc")[0], 1000.0, 0.5)
        assert source_status(d, "prod")["errors"] == 1
    finally:
        check_clean_exit(d)
