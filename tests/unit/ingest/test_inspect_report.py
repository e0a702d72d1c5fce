"""`calib inspect` report: channels, units, rates, durations, gaps, flags, provenance."""

from __future__ import annotations

import numpy as np
import pytest
import yaml
from unit.ingest.external_paths import CDR_TEST, REACT, TDMS, requires_shared

from ingest.errors import ManifestError
from ingest.inspect_report import inspect_report
from ingest.mcap_export import write_recording_mcap
from ingest.recording import Provenance, Recording, Trace

REPORT_RTOL = 5e-4  # the report prints 4 significant digits


def test_session_report_lists_channels_rates_sync_and_provenance(tmp_path):
    manifest = {"session": "bend-34", "device": "sma_wire", "ambient_c": 23.0,
                "protocol": {"kind": "current", "unit": "A", "steps": [[0, 0.0]]},
                "sensors": {"mts": {"file": str(REACT / "mts_3cycle.txt"), "format": "mts",
                                    "time": {"column": "Time (s)", "unit": "s"},
                                    "channels": {"force": {"column": "Load (N)", "unit": "N"}}}}}  # fmt: skip
    (tmp_path / "session.yaml").write_text(yaml.safe_dump(manifest), encoding="utf-8")
    report = inspect_report(tmp_path)
    force = next(line for line in report.splitlines() if line.startswith("force"))
    # 2882 rows, 0.4 s .. 15780.7 s (lines 8 and 2889 of the file); of the 2881 steps 2448 are
    # 6.4 s and 424 are 0.2 s (awk over column 1), so the median rate is 1 / 6.4 s
    name, unit, samples, missing, rate, start, duration = force.split()[:7]
    assert (name, unit, samples, missing, start) == ("force", "N", "2882", "0", "0.4")
    assert float(rate) == pytest.approx(1 / 6.4, rel=REPORT_RTOL)
    assert float(duration) == pytest.approx(15780.7 - 0.4, rel=REPORT_RTOL)
    assert "sync offsets [s]: mts +0" in report
    assert "start time of mts: 09:32:03" in report
    assert f"{REACT / 'mts_3cycle.txt'} (column 'Load (N)')" in report


def test_gaps_are_reported_per_channel(tmp_path):
    time = np.concatenate([np.arange(10) * 0.1, 1.5 + np.arange(5) * 0.1])  # 0.9 -> 1.5 s
    trace = Trace(
        channel="force",
        unit="N",
        time=time,
        values=np.zeros(time.size),
        provenance=Provenance("f", "0" * 64, "c"),
    )
    path = write_recording_mcap(Recording("gappy", {"force": trace}), tmp_path / "g.mcap")
    report = inspect_report(path)
    assert "smacal recording gappy" in report
    row = next(line.split() for line in report.splitlines() if line.startswith("force"))
    assert row[:4] == ["force", "N", "15", "5"] and row[-2:] == ["1", "gaps"]  # 1.0 .. 1.4 s
    assert "/smacal/force" in report


def test_foreign_mcap_lists_topics_encodings_and_counts():
    report = inspect_report(CDR_TEST)
    assert "profile 'ros2'  library 'libmcap 0.8.0'" in report
    line = next(line for line in report.splitlines() if line.startswith("/array_topic"))
    assert line.split() == ["/array_topic", "cdr", "test_msgs/msg/Arrays", "4", "ok"]


@requires_shared(TDMS)
def test_tdms_file_lists_its_channels():
    report = inspect_report(TDMS / "raw1.tdms")
    line = next(ln for ln in report.splitlines() if ln.startswith("Layer Data/First  Channel"))
    # 2000 samples at wf_increment 2e-5 s, unit_string Volts (npTDMS properties of the file)
    assert line.split()[3:6] == ["2000", "2e-05", "Volts"]


def test_a_missing_file_is_one_line(tmp_path):
    with pytest.raises(ManifestError, match="gone.csv: session folder or manifest not found$"):
        inspect_report(tmp_path / "gone.csv")
