"""The command-line options ``calib sweep`` and ``calib design`` share (argparse only, so that
building the parser imports nothing heavy)."""

from __future__ import annotations

import argparse
import os
from pathlib import Path

DEFAULT_DT = 0.01  # s, output spacing (as calib simulate); headlines interpolate between samples


def add_study_options(parser: argparse.ArgumentParser) -> None:
    """The options ``sweep`` and ``design`` share: material, parameters, protocol, pool."""
    parser.add_argument("model", help="a name from `calib models`")
    parser.add_argument(
        "--material", type=Path, metavar="FIT.json", help="take the fitted parameters of this fit"
    )
    parser.add_argument(
        "--params", type=Path, help="parameter YAML: {NAME: VALUE} or {NAME: {value, ...}}"
    )
    parser.add_argument(
        "--set", action="append", default=[], metavar="NAME=VALUE", help="override one parameter"
    )
    parser.add_argument("--protocol", type=Path, help="protocol YAML (default: the seed's)")
    parser.add_argument(
        "--geometry",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="change the seed geometry, e.g. kinetics=paper or wire.length_m=0.2",
    )
    parser.add_argument("--t-end", type=float, help="end time [s]")
    parser.add_argument("--dt", type=float, default=DEFAULT_DT, help="output spacing [s]")
    parser.add_argument(
        "--samples",
        type=int,
        default=0,
        help="material samples from the fit's covariance per point (needs --material)",
    )
    parser.add_argument("--seed", type=int, default=0, help="seed of the material samples")
    parser.add_argument(
        "--workers",
        type=int,
        default=os.cpu_count() or 1,
        help="local worker processes (default: one per core; 1 runs in this process)",
    )
