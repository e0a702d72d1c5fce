"""Overhead-camera videos -> marker tracks -> cam angle with its uncertainty.

Entry points: ``vision.pipeline.track_video(path, TrackConfig(...), progress)`` returns a
``TrackResult`` (per-frame angle, sigma, confidence, gaps); ``vision.angle_csv.write_angle_csv``
writes the ``calib track`` CSV and ``vision.overlay_video.write_overlay`` the QA video.
"""
