"""latency_us in status (docs/protocol.md): from the receipt of the ingest
message that carries a block's last sample to its spectrum leaving the PUB
socket.  Checked against what the test itself sees from outside: each
latency lies within the time from our send of the message to our receipt of
the spectrum, one latency per spectrum published, per channel and for the
daemon, and a channel without spectra reports nulls."""
import time

import pytest

from daemon_harness import Daemon, check_clean_exit, tone, wait_for

FS = 8192.0
N = 1024
K = 2
COUNT = N + (K - 1) * N // 2     # one average of K blocks per message
ANALYSIS = f"n = {N}\noverlap = 0.5\naverage = linear:{K}\nhistory = 4\n"


@pytest.fixture
def daemon(tmp_path):
    d = Daemon(tmp_path, analysis=ANALYSIS)
    yield d
    check_clean_exit(d)


def test_latency_bounded_by_what_the_client_sees(daemon):
    daemon.subscriber()
    hop = N // 2
    x = tone(FS, [440.0], [0.3], COUNT + 2 * K * hop).astype("<f4")
    # Message 0 holds the first average's K blocks (COUNT frames), each later
    # one K more hops: every message completes exactly one spectrum.
    bounds = [0, COUNT, COUNT + K * hop, COUNT + 2 * K * hop]
    outside = []
    for k in range(3):
        sent = time.monotonic()
        daemon.push({"channel": "lat", "fs": FS, "format": "f32le", "seq": k,
                     "t0": 1765000000.0 + bounds[k] / FS},
                    x[bounds[k]:bounds[k + 1]].tobytes())
        h, _ = daemon.next_spectrum("lat")
        assert h["seq"] == k
        outside.append((time.monotonic() - sent) * 1e6)
    # A short message for another channel: no block, no spectrum, no latency.
    daemon.push({"channel": "quiet", "fs": FS, "format": "f32le", "seq": 0},
                x[:100].tobytes())
    st = wait_for(lambda: (lambda s: s if any(c["name"] == "quiet" and c["samples_in"] == 100
                                              for c in s["channels"]) else None)(daemon.status()),
                  "channel quiet in status")
    ch = {c["name"]: c for c in st["channels"]}
    lat = ch["lat"]["latency_us"]
    assert lat["count"] == ch["lat"]["spectra"] == 3
    assert 0 < lat["p50"] <= lat["p99"] <= lat["max"]
    assert lat["max"] <= max(outside) + 1, (lat, outside)
    assert ch["quiet"]["latency_us"] == {"p50": None, "p99": None, "max": None, "count": 0}
    top = st["latency_us"]
    assert top["count"] == lat["count"] and top["max"] == lat["max"]
