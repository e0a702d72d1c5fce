"""Support code of the tests and benchmarks, kept out of the library packages.

On the tests' path (pyproject: ``pythonpath = [".", "tests"]``) as ``support``; the benchmarks
reach it through ``benchmarks/_support.py``.

- ``synthetic``: sma_wire sessions simulated with known truth plus white noise.
- ``isobaric_curves``: isobaric strain-temperature curves (ASTM E3097) as a joint problem.
- ``render``: the test-video generator (a rotating cam with its markers, known angle).
- ``hx711_csv``: a reader of the Arduino HX711 serial log behind tests/unit/ingest/test_hx711.py.
- ``bipennate_run``: the timed 30 s bipennate_rotary run of ``bench_simulate.py``.
"""
