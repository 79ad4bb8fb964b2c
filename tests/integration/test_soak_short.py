"""The 10-second version of the soak (tests/soak/soak.py; `make soak` runs the
long one): 64 channels at 51.2 kHz through ingest at full speed, a normal
subscriber (no spectrum lost), one that never reads, 500 queries/s; the
accounting identity, flat RSS after warm-up and the query p99 asserted."""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(os.path.dirname(HERE), "soak"))

import soak  # noqa: E402


def test_soak_10_seconds():
    summary, problems = soak.run(10.0, build=os.environ.get("VIB_BUILD", "build"))
    print("\n" + soak.report(summary, problems))
    assert not problems, soak.report(summary, problems)
    assert summary["reader"]["spectra"] == summary["spectra"] > 0
