"""The ``calib`` commands that read lab data without fitting: ``track``, ``inspect``, ``ingest``.

Each takes the parsed arguments and the command line as typed, and returns True (success).
"""

from __future__ import annotations

import argparse
import sys

from calib.terminal import Progress


def track_command(args: argparse.Namespace, command: str) -> bool:
    import warnings

    from ingest.angle_csv import write_angle_csv
    from ingest.atomic_file import atomic_output
    from vision.config import TrackConfig
    from vision.errors import TrackConfigError, TrackingWarning
    from vision.overlay_video import write_overlay
    from vision.pipeline import track_video

    if args.cam_id is not None and args.markers != "aruco":
        raise TrackConfigError("--cam-id names fiducial ids: only with --markers aruco")
    config = TrackConfig(markers=args.markers, dictionary=args.dictionary, cam_id=args.cam_id)
    with (
        warnings.catch_warnings(record=True) as caught,
        Progress(f"tracking {args.video.name}") as bar,
    ):
        warnings.simplefilter("always", TrackingWarning)
        result = track_video(args.video, config, progress=bar.update_frames)
        write_angle_csv(result, args.out)
        if args.overlay is not None:
            # the temporary file keeps the extension: the encoder picks the container by it
            suffix = args.overlay.suffix or ".mp4"
            with atomic_output(args.overlay, suffix=suffix) as temporary:
                write_overlay(args.video, result, temporary, progress=bar.update_frames)
    for warning in caught:
        if issubclass(warning.category, TrackingWarning):
            print(f"calib track: warning: {warning.message}", file=sys.stderr)
    written = f"{args.out}" + (f" and {args.overlay}" if args.overlay else "")
    print(f"wrote {written}: {result.counts.describe()}")
    return True


def inspect_command(args: argparse.Namespace, command: str) -> bool:
    from calib.cleaning_stage import clean_session
    from ingest.inspect_report import inspect_report

    # a session's report lists what the cleaning stage flags, run as calib fit runs it
    print(inspect_report(args.target, clean=clean_session))
    return True


def ingest_command(args: argparse.Namespace, command: str) -> bool:
    from ingest.mcap_export import ingest_to_mcap

    print(f"wrote {ingest_to_mcap(args.session, args.out)}")
    return True
