"""Overhead-camera videos -> marker tracks -> cam angle with its uncertainty.

Entry points: ``vision.pipeline.track_video(path, TrackConfig(...), progress)`` returns a
``TrackResult`` (per-frame angle, sigma, confidence, gaps); ``vision.overlay_video.write_overlay``
draws the QA video. vision imports no other project package: the ``calib track`` CSV is written
by ``ingest.angle_csv`` and the Trace made by ``ingest.video_sensor``.
"""
