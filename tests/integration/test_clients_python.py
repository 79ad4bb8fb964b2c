"""clients/python/vibd_client.py against the real vibd: send_samples as the
producer, subscribe/list/status/spectrum/history/reset/replay as the
consumer, and its exceptions.  The tones are generated here with numpy, so
their frequencies and amplitudes are known exactly."""
import threading

import numpy as np
import pytest

import clients_daemon
from clients_daemon import free_ports, vibd_client

FS = 25600.0
N = 4096
DF = FS / N
# Bin-centred tones (bins 80 and 480): a Hann amplitude spectrum reads them exactly.
TONES = ((80 * DF, 0.8), (480 * DF, 0.3))


@pytest.fixture
def daemon(tmp_path):
    d = clients_daemon.start(tmp_path)
    yield d
    d.stop()


def samples(seconds=1.0):
    t = np.arange(int(FS * seconds)) / FS
    return np.stack([a * np.sin(2 * np.pi * f * t) for f, a in TONES], axis=1)


def send(daemon, names=("px", "py"), **kw):
    return vibd_client.send_samples(list(names), FS, samples(), endpoint=daemon.ingest,
                                    unit="m/s^2", **kw)


def sent_and_analysed(daemon):
    send(daemon)

    def done():
        chans = {c["name"]: c for c in daemon.client.list()}
        return chans if all(chans.get(n, {}).get("spectra", 0) >= 2 for n in ("px", "py")) else None
    return daemon.wait_for("spectra of px and py", done)


def check_tone(header, values, freqs, tone):
    f, a = tone
    assert values.dtype == np.float32 and len(values) == len(freqs) == header["lines"]
    assert freqs[1] == header["df"] == DF
    k = int(np.argmax(values))
    assert freqs[k] == f
    assert values[k] == pytest.approx(a, rel=1e-5)
    assert header["unit"] == "m/s^2"


def test_queries_hand_back_numpy_spectra(daemon):
    chans = sent_and_analysed(daemon)
    assert chans["px"]["fs"] == FS and chans["px"]["unit"] == "m/s^2"
    for name, tone in zip(("px", "py"), TONES):
        h, values, freqs = daemon.client.spectrum(name)
        assert h["channel"] == name
        check_tone(h, values, freqs, tone)
    hist = daemon.client.history("px", 2)
    assert len(hist) == 2 and hist[0][0]["seq"] + 1 == hist[1][0]["seq"]
    for h, values, freqs in hist:
        check_tone(h, values, freqs, TONES[0])
    # The latest spectrum is the newest history entry.
    h, values, _ = daemon.client.spectrum("px")
    assert h["seq"] == hist[-1][0]["seq"]
    np.testing.assert_array_equal(values, hist[-1][1])
    st = daemon.client.status()
    assert {c["name"] for c in st["channels"]} == {"px", "py"}
    assert daemon.client.reset("px") == {"channel": "px"}


def test_subscribe_yields_spectra_of_one_channel(daemon):
    got = []
    stop = threading.Event()

    def produce():
        # Keep streaming until the subscriber has what it needs: the
        # subscription becomes effective only some time after connecting.
        seq = 0
        while not stop.is_set():
            seq = send(daemon, seq=seq)

    sub = daemon.client.subscribe("py", count=3, timeout=5)
    t = threading.Thread(target=produce)
    t.start()
    try:
        for h, values, freqs in sub:
            got.append(h)
            check_tone(h, values, freqs, TONES[1])
    finally:
        stop.set()
        t.join(timeout=30)
    assert [h["channel"] for h in got] == ["py"] * 3
    assert got[0]["seq"] < got[1]["seq"] < got[2]["seq"]


def test_error_replies_raise_error_reply(daemon):
    with pytest.raises(vibd_client.ErrorReply, match=r"^spectrum: unknown channel 'nope'$"):
        daemon.client.spectrum("nope")
    with pytest.raises(vibd_client.ErrorReply, match="unknown channel 'nope'"):
        daemon.client.history("nope", 3)
    with pytest.raises(vibd_client.ErrorReply, match=r"\.\."):
        daemon.client.replay("../x.wav", pace="max", channels={0: "r0"})
    with pytest.raises(vibd_client.ErrorReply, match="count"):
        daemon.client.history("px", 0)


def test_no_daemon_raises_no_daemon():
    q, p, i = free_ports(3)
    c = vibd_client.Client(f"tcp://127.0.0.1:{q}", publish=f"tcp://127.0.0.1:{p}", timeout=0.3)
    with pytest.raises(vibd_client.NoDaemon, match=f"tcp://127.0.0.1:{q} within 300 ms"):
        c.list()
    with pytest.raises(vibd_client.NoDaemon, match=f"nothing published at tcp://127.0.0.1:{p}"):
        next(c.subscribe())
    with pytest.raises(vibd_client.NoDaemon, match=f"tcp://127.0.0.1:{i}: no daemon took"):
        vibd_client.send_samples("x", FS, np.zeros(100), endpoint=f"tcp://127.0.0.1:{i}",
                                 timeout=0.3)


def test_send_samples_checks_its_arguments():
    with pytest.raises(ValueError, match="for 2 channels"):
        vibd_client.send_samples(["a", "b"], FS, np.zeros((10, 3)))
    with pytest.raises(ValueError, match="fs = 0"):
        vibd_client.send_samples("a", 0, np.zeros(10))
