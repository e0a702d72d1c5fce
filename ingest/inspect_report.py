"""``calib inspect SESSION|FILE``: a plain-text report of channels, units, rates, durations,
gaps, quality flags and provenance. Reads through the session and the readers; never writes.

A session's report ends with what the cleaning stage flags (outliers and level changes per
channel, `ingest.glitches`) when the caller passes the stage as ``calib fit`` runs it. A
channel's missing samples are counted once, by `ingest.timestamps.missing_samples` (the
cleaning report's count too): samples dropped in time gaps, empty cells inside the record
among them.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

import numpy as np
from mcap.reader import make_reader
from nptdms import TdmsFile

from ingest.cleaning import CleanedRecording
from ingest.errors import DataFormatError, IngestError
from ingest.file_report import file_report, mcap_block, tdms_block
from ingest.glitches import ChannelGlitches, channel_glitches, largest_outliers
from ingest.mcap_export import PROFILE, read_recording_mcap
from ingest.readers.base import refuse_empty
from ingest.recording import Recording
from ingest.session import Session, load_session
from ingest.timestamps import TimestampReport, check_timestamps, missing_samples

_HEADER = f"{'channel':<20} {'unit':<6} {'samples':>8} {'missing':>8} {'rate_hz':>9} " \
          f"{'start_s':>10} {'duration_s':>11}  time stamps"  # fmt: skip
QUALITY_WORDS = {"missing": "dropped at ingest (empty or NaN)", "flagged": "logger tokens"}
"""How a sensor's quality counts read in the table (other keys print as they are)."""
OUTLIERS_SHOWN = 8  # the farthest from the smoothed level; the count says how many in all
STEPS_SHOWN = 12

Cleaner = Callable[[Session], CleanedRecording]
"""The cleaning stage as the fit runs it (``calib.cleaning_stage.clean_session``)."""


def inspect_report(target: str | Path, *, clean: Cleaner | None = None) -> str:
    """The inspect report of a session folder, a ``session.yaml``, or a raw file of any
    supported format (with the ``sensors:`` entry that reads it, `ingest.file_report`).

    ``clean`` runs the cleaning stage on a session; its flags end the session's report.

    Raises
    ------
    ManifestError, DataFormatError
        As `ingest.session.load_session` or the MCAP reader, one line each.
    """
    path = Path(target)
    if path.suffix.lower() in (".mcap", ".tdms"):  # an empty file would list nothing, exit 0
        refuse_empty(path, f"a {path.suffix.lower()} file with data")
    if path.suffix.lower() == ".mcap":
        return _mcap_report(path) + "\n" + "\n".join(mcap_block(path, str(target)))
    if path.suffix.lower() == ".tdms":
        return _tdms_report(path) + "\n" + "\n".join(tdms_block(path, str(target)))
    if path.is_file() and path.suffix.lower() not in (".yaml", ".yml"):
        return file_report(path, str(target))
    return _session_report(load_session(path), clean)


def recording_table(recording: Recording, quality: dict | None = None) -> list[str]:
    """One line per Trace: unit, samples, median rate, start, duration, time-stamp problems.

    A video's angle keeps only its tracked frames, so the steps of its time column mix tracking
    gaps with the camera's timing: its line gives the tracker's own counts instead
    (``quality[name]["summary"]``, the same line as ``calib track`` and the tracker's warning).
    """
    lines = [_HEADER]
    for name, trace in recording.traces.items():
        report = check_timestamps(trace.time)
        flags = (quality or {}).get(name, {})
        if isinstance(flags.get("summary"), str):  # a tracked video's one counts line
            state = flags["summary"]
        else:
            state = _time_stamps(report) + "".join(
                f", {count} {QUALITY_WORDS.get(what, what)}"
                for what, count in flags.items()
                if isinstance(count, int) and count
            )
        missing = missing_samples(trace.time, trace.values)
        lines.append(
            f"{name:<20} {trace.unit:<6} {report.n_samples:>8} {missing:>8} "
            f"{report.rate_hz:>9.4g} {trace.time[0]:>10.4g} {report.duration_s:>11.4g}  {state}"
        )
    return lines


def _time_stamps(report: TimestampReport) -> str:
    """``ok``, or the counts of backward steps, repeated stamps and gaps."""
    if report.ok:
        return "ok"
    found = [
        f"{len(items)} {what}"
        for what, items in (
            ("backwards", report.backwards),
            ("duplicated", report.duplicates),
            ("gaps", report.gaps),
        )  # fmt: skip
        if items
    ]
    return ", ".join(found)


def cleaning_lines(cleaned: CleanedRecording) -> list[str]:
    """Per cleaned channel: outliers (count, the farthest with time and value) and steps."""
    lines = []
    for cleaning in cleaned.channels.values():
        lines += _glitch_lines(channel_glitches(cleaning))
    others = [name for name in cleaned.raw.traces if name not in cleaned.channels]
    if others:
        lines.append(f"  not cleaned (passed through as read): {', '.join(others)}")
    return lines


def _glitch_lines(g: ChannelGlitches) -> list[str]:
    unit = g.unit
    lines = [
        f"  {g.channel} [{unit}]: {g.samples} samples, {g.outliers} outliers, "
        f"{g.level_changes} level-change samples in {len(g.steps)} steps, {g.missing} missing"
    ]
    if g.outliers:
        shown = largest_outliers(g, OUTLIERS_SHOWN)
        which = "" if shown.size == g.outliers else f" (the {shown.size} farthest from the level)"
        lines.append(f"    outliers{which}: t [s], value, smoothed level [{unit}]")
        lines += [
            f"      {g.outlier_times[i]:>10.6g}  {g.outlier_values[i]:>12.6g}  "
            f"{g.outlier_levels[i]:>12.6g}"
            for i in shown
        ]
    if g.steps:
        which = "" if len(g.steps) <= STEPS_SHOWN else f" (the first {STEPS_SHOWN})"
        lines.append(f"    steps{which}: from t .. to t [s], level before -> after [{unit}]")
        lines += [
            f"      {step.start_s:>10.6g} .. {step.end_s:<10.6g}  {step.before:>12.6g} -> "
            f"{step.after:.6g}"
            for step in g.steps[:STEPS_SHOWN]
        ]
    return lines


def _session_report(session: Session, clean: Cleaner | None) -> str:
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
    lines += _calibration_lines(dict(rec.meta.get("quality", {})))
    if clean is not None:
        lines += ["", "cleaning stage (as calib fit runs it; calib fit --no-clean skips it):"]
        try:
            lines += cleaning_lines(clean(session))
        except IngestError as error:  # e.g. a constant channel without sigma: the fit says so too
            lines.append(f"  cannot clean: {error}")
    return "\n".join(lines)


def _calibration_lines(quality: dict) -> list[str]:
    """Each channel calibrated from known points: the fit, its residual RMS, extrapolation."""
    fitted = {name: q for name, q in quality.items() if "calibration" in q}
    if not fitted:
        return []
    lines = [
        "",
        "calibrations (least-squares fits to the known points; residual in the result's unit):",
    ]
    for name, q in fitted.items():
        beyond = q.get("beyond calibration range", 0)
        extra = f"; {beyond} samples beyond the points' range (extrapolated)" if beyond else ""
        lines.append(f"  {name:<20} {q['calibration']}{extra}")
    return lines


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
