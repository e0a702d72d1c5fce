"""``calib inspect SESSION|FILE``: a plain-text report of channels, units, rates, durations,
gaps, quality flags and provenance. Reads through the session and the readers; never writes.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from nptdms import TdmsFile

from ingest.errors import DataFormatError
from ingest.mcap_export import PROFILE, read_recording_mcap
from ingest.readers.base import refuse_empty
from ingest.recording import Recording
from ingest.session import Session, load_session
from ingest.timestamps import check_timestamps

_HEADER = f"{'channel':<20} {'unit':<6} {'samples':>8} {'rate_hz':>9} {'start_s':>10} " \
          f"{'duration_s':>11}  time stamps"  # fmt: skip


def inspect_report(target: str | Path) -> str:
    """The inspect report of a session folder, a ``session.yaml``, an ``.mcap`` or ``.tdms`` file.

    Raises
    ------
    ManifestError, DataFormatError
        As `ingest.session.load_session` or the MCAP reader, one line each.
    """
    path = Path(target)
    if path.suffix.lower() in (".mcap", ".tdms"):  # an empty file would list nothing, exit 0
        refuse_empty(path, f"a {path.suffix.lower()} file with data")
    if path.suffix.lower() == ".mcap":
        return _mcap_report(path)
    if path.suffix.lower() == ".tdms":
        return _tdms_report(path)
    if path.is_file() and path.suffix.lower() not in (".yaml", ".yml"):
        raise DataFormatError(
            path,
            "expected a session folder, a session.yaml, an .mcap or a "
            ".tdms file (other raw files are inspected through their session)",
        )
    return _session_report(load_session(path))


def recording_table(recording: Recording, quality: dict | None = None) -> list[str]:
    """One line per Trace: unit, samples, median rate, start, duration, time-stamp problems."""
    lines = [_HEADER]
    for name, trace in recording.traces.items():
        report = check_timestamps(trace.time)
        flags = (quality or {}).get(name, {})
        extra = "".join(
            f", {count} {what}" for what, count in flags.items() if isinstance(count, int) and count
        )
        lines.append(
            f"{name:<20} {trace.unit:<6} {report.n_samples:>8} {report.rate_hz:>9.4g} "
            f"{trace.time[0]:>10.4g} {report.duration_s:>11.4g}  "
            f"{report.summary()}{extra}"
        )
    return lines


def _session_report(session: Session) -> str:
    rec = session.recording
    lines = [
        f"session {rec.session}  device {session.manifest.device}  "
        f"manifest {session.manifest_path}",
        "",
    ]
    lines += recording_table(rec, dict(rec.meta.get("quality", {})))
    lines += [
        "",
        "sync offsets [s]: "
        + ", ".join(f"{name} {offset:+.6g}" for name, offset in rec.meta.get("sync_s", {}).items()),
    ]
    for name, start in rec.meta.get("starts", {}).items():
        lines.append(f"start time of {name}: {start}")
    lines += ["", "inputs:"]
    for name, data in session.inputs_protocols.items():
        lines.append(
            f"  {name:<12} {data.kind} [{data.unit}], {data.time.size} points, "
            f"{data.interpolation}, from {data.source}"
        )
    lines += ["", "provenance:"]
    for name, trace in rec.traces.items():
        p = trace.provenance
        lines.append(f"  {name:<20} {p.path} ({p.locator}) sha256 {p.sha256[:16]}")
    return "\n".join(lines)


def _tdms_report(path: Path) -> str:
    """Groups and channels of a TDMS file: samples, waveform step, unit, start time."""
    try:
        tdms = TdmsFile.read_metadata(path)
    except (ValueError, OSError, KeyError, EOFError) as error:
        raise DataFormatError(path, f"not a readable TDMS file: {error}") from None
    lines = [f"tdms {path}", "", f"{'GROUP/CHANNEL':<48} {'samples':>8} {'step_s':>10} unit  start"]
    for group in tdms.groups():
        for channel in group.channels():
            props = channel.properties
            step = props.get("wf_increment")
            lines.append(
                f"{group.name + '/' + channel.name:<48} {len(channel):>8} "
                f"{format(step, '.6g') if step is not None else '-':>10} "
                f"{props.get('unit_string', '-') or '-'}  {props.get('wf_start_time', '-')}"
            )
    return "\n".join(lines)


def _mcap_report(path: Path) -> str:
    try:
        with open(path, "rb") as stream:
            reader = make_reader(stream)
            header = reader.get_header()
            summary = reader.get_summary()
            stamps: dict[str, list[int]] = {}
            for _, channel, message in reader.iter_messages(log_time_order=False):
                stamps.setdefault(channel.topic, []).append(message.log_time)
    except DataFormatError:
        raise
    except Exception as error:  # the mcap package raises several unrelated types on bad bytes
        raise DataFormatError(
            path, f"not a readable MCAP file: {error or type(error).__name__}"
        ) from None
    lines = [f"mcap {path}  profile '{header.profile}'  library '{header.library}'", ""]
    if header.profile == PROFILE:
        recording = read_recording_mcap(path)
        lines += [f"smacal recording {recording.session}", *recording_table(recording), ""]
    lines.append(f"{'topic':<32} {'encoding':<12} {'schema':<36} {'messages':>8}  log times")
    channels = summary.channels.values() if summary else []
    for channel in channels:
        schema = summary.schemas.get(channel.schema_id)
        times = np.array(stamps.get(channel.topic, []), dtype=np.int64)
        report = check_timestamps((times - times.min()) / 1e9) if times.size else None
        state = report.summary() if report else "no messages"
        lines.append(
            f"{channel.topic:<32} {channel.message_encoding:<12} "
            f"{schema.name if schema else '-':<36} {times.size:>8}  {state}"
        )
    return "\n".join(lines)
