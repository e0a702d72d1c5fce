"""``calib serve``: the lab's calibration service on top of the batch engine and its catalog.

Rigs upload sessions over HTTP; each upload is validated like ``calib fit`` would read it and
stored content-addressed; fits run as jobs of a persistent queue in the catalog (SQLite), on
the batch engine; people browse sessions, fits, reports and parameter trends in a browser.
"""
