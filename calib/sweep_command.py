"""``calib sweep``: the headline outputs of a device over a grid of parameters or setup values.

The reference run is the device's seed experiment, or ``--protocol`` with the seed geometry;
its parameters are the device's defaults, then ``--material FIT.json`` (every fitted value the
device shares), then ``--params``/``--set``. Each ``--vary`` adds one axis of the grid
(calib.sweep_spec says how names are addressed). The table and the figure are rendered before
anything is written, and each is written atomically.
"""

from __future__ import annotations

import argparse
import copy
import dataclasses
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from calib.errors import CalibError
from calib.sweep import StudyCase, column, run_points, sweep_table
from calib.sweep_spec import check_within, grid_points, grid_values, resolve_variable
from calib.sweep_uncertainty import Material, material_from_fit, sample_material, without

TAIL_S = 10.0  # s simulated after a protocol's last break point (as calib simulate)


def load_material(args: argparse.Namespace) -> Material | None:
    """The Material of ``--material`` (None without it); CalibError names the flag."""
    from calib.experiments import resolve_device
    from calib.result import FitResult

    if args.material is None:
        if args.samples:
            raise CalibError("--samples: needs --material FIT.json with standard errors")
        return None
    try:
        text = Path(args.material).read_text(encoding="utf-8")
    except OSError as error:
        raise CalibError(f"--material {args.material}: cannot read ({error.strerror})") from None
    try:
        fit = FitResult.from_json(text)
    except (ValueError, KeyError, TypeError) as error:
        raise CalibError(f"--material {args.material}: not a fit.json ({error})") from None
    material = material_from_fit(resolve_device(args.model), fit, str(args.material))
    return without(material, _overridden(args))


def reference_case(
    args: argparse.Namespace, names: Sequence[str], material: Material | None
) -> StudyCase:
    """The StudyCase of the command line, with the Variables ``names`` (not yet valued)."""
    from calib.experiments import resolve_device, to_inputs
    from calib.pipeline import initial_parameters
    from ingest.session import load_protocol_inputs

    device = resolve_device(args.model)
    if not args.dt > 0:
        raise CalibError(f"--dt: must be > 0 s, found {args.dt!r}")
    seed = device.seed_experiment()
    inputs, end = dict(seed.inputs), seed.t_end
    if args.protocol is not None:
        inputs = dict(to_inputs(device, load_protocol_inputs(args.protocol), str(args.protocol)))
        end = max(p.end_time for p in inputs.values()) + TAIL_S
    end = end if args.t_end is None else args.t_end
    if not end > 0:
        raise CalibError(f"--t-end: must be > 0 s, found {end!r}")
    params = initial_parameters(device, params_file=args.params, set_items=args.set)
    if material is not None:  # without the names --params/--set give (load_material)
        params = params.with_values(material.values, source=material.source, origin="file")
    geometry = with_geometry(seed.geometry, args.geometry)
    variables = tuple(resolve_variable(device, n, geometry, inputs, "--vary") for n in names)
    if len({v.name for v in variables}) < len(variables):
        raise CalibError("--vary: each NAME may be given once")
    return StudyCase(
        model=device.name,
        params=params,
        geometry=geometry,
        ambient_c=seed.ambient_c,
        inputs=inputs,
        time=np.arange(0.0, end + 0.5 * args.dt, args.dt),
        variables=variables,
    )


def with_geometry(geometry: Mapping[str, Any], items: Sequence[str]) -> dict[str, Any]:
    """``geometry`` with each ``--geometry KEY=VALUE`` set (a dotted KEY; a number or a word)."""
    result = copy.deepcopy(dict(geometry))
    for item in items:
        key, sep, text = item.partition("=")
        if not sep or not key.strip() or not text.strip():
            raise CalibError(f"--geometry {item}: expected KEY=VALUE, e.g. kinetics=paper")
        try:
            value: Any = float(text)
        except ValueError:
            value = text.strip()
        node = result
        parts = key.strip().split(".")
        for part in parts[:-1]:
            node = node.setdefault(part, {})
            if not isinstance(node, dict):
                raise CalibError(f"--geometry {item}: '{part}' is not a section of the geometry")
        old = node.get(parts[-1])
        if isinstance(old, int) and not isinstance(old, bool) and isinstance(value, float):
            value = int(value) if value == int(value) else value
        node[parts[-1]] = value
    return result


def _overridden(args: argparse.Namespace) -> set[str]:
    """Names that --params or --set give (they win over --material)."""
    from calib.config import read_parameter_file

    names = {item.partition("=")[0].strip() for item in args.set}
    document = read_parameter_file(args.params)
    return names | (set(document.overrides) if document is not None else set())


def check_case(case: StudyCase, point: dict[str, float], flag: str) -> None:
    """Configure and run ``point`` once in this process: a bad name or value fails before the
    pool, and the workers (forked) inherit the compiled kernels."""
    from calib.sweep import configure, evaluate
    from models.errors import ModelError

    try:
        configure(dataclasses.replace(case, variables=()), {})
    except ModelError as error:
        raise CalibError(f"the reference setup (seed geometry, --geometry): {error}") from None
    try:
        configure(case, point)
    except ModelError as error:
        raise CalibError(f"{flag}: {error}") from None
    try:
        evaluate(case, point)
    except ModelError:
        pass  # a point whose run fails is reported with the others


def sweep_figure(case: StudyCase, table, fmt: str) -> bytes:  # noqa: ANN001 (a DataFrame)
    """The sweep figure: every output against the first variable, lines for the second."""
    from reports.figures import figure_bytes
    from reports.sweep_figure import Curve, figure_sweep

    first = case.variables[0]
    second = case.variables[1] if len(case.variables) > 1 else None
    curves = []
    for out in case.outputs:
        label = column(out.name, out.unit)
        if not np.isfinite(table[label].to_numpy(float)).any():
            continue
        low, high = column(out.name, out.unit, "p5"), column(out.name, out.unit, "p95")
        curves.append(
            Curve(
                label=label,
                values=table[label].to_numpy(float),
                low=table[low].to_numpy(float) if low in table else None,
                high=table[high].to_numpy(float) if high in table else None,
            )
        )
    fig = figure_sweep(
        column(first.name, first.unit),
        table[column(first.name, first.unit)].to_numpy(float),
        curves,
        title=f"{case.model}: sweep of {', '.join(v.name for v in case.variables)}",
        group_label=None if second is None else column(second.name, second.unit),
        group=None if second is None else table[column(second.name, second.unit)].to_numpy(float),
    )
    return figure_bytes(fig, fmt)


def sweep_command(args: argparse.Namespace, command: str) -> bool:
    """Run the sweep of ``args``; write the CSV (and figure); True unless every point failed."""
    from rich.table import Table

    from calib.terminal import Progress, stdout_console
    from ingest.atomic_file import atomic_write_bytes, atomic_write_text

    if not args.vary:
        raise CalibError("--vary: give at least one NAME=START:STOP:N or NAME=v1,v2,...")
    if args.workers < 1:
        raise CalibError(f"--workers: must be >= 1, found {args.workers}")
    from calib.outputs import figure_format

    fmt = figure_format(args.figure, "--figure")
    if fmt is not None and len(args.vary) > 2:
        raise CalibError("--figure: a sweep figure shows one or two --vary axes")
    parsed = [grid_values(spec) for spec in args.vary]
    material = load_material(args)
    case = reference_case(args, [name for name, _ in parsed], material)
    for variable, (_, values) in zip(case.variables, parsed, strict=True):
        check_within(variable, values, "--vary")
    points = grid_points(case.variables, [values for _, values in parsed])
    check_case(case, points[0], "--vary")
    samples = []
    if args.samples:
        assert material is not None
        samples = sample_material(material, args.samples, np.random.default_rng(args.seed))
    with Progress(f"calib sweep {case.model}") as progress:
        results = run_points(
            case,
            points,
            samples=samples,
            workers=args.workers,
            on_done=lambda done: progress.update_points(done, len(points)),
        )
    table = sweep_table(case, points, results)
    csv = table.to_csv(index=False, float_format="%.10g", lineterminator="\n")
    figure = sweep_figure(case, table, fmt) if fmt is not None else None
    atomic_write_text(args.out, csv)
    if figure is not None:
        atomic_write_bytes(args.figure, figure)
    failed = [(p, r.error) for p, r in zip(points, results, strict=True) if r.error]
    summary = Table("output", "unit", "min", "max", title=f"{case.model}: {len(points)} points")
    for out in case.outputs:
        values = table[column(out.name, out.unit)].to_numpy(float)
        finite = values[np.isfinite(values)]
        lo, hi = (f"{finite.min():.5g}", f"{finite.max():.5g}") if finite.size else ("—", "—")
        summary.add_row(out.name, out.unit, lo, hi)
    stdout_console().print(summary)
    if failed:
        point, error = failed[0]
        where = ", ".join(f"{k}={v:g}" for k, v in point.items())
        print(f"{len(failed)} of {len(points)} points failed; first at {where}: {error}")
    if material is not None:
        print(f"material from {material.source}: {', '.join(material.values) or 'nothing'}")
    print(f"wrote {args.out}" + (f" and {args.figure}" if figure is not None else ""))
    return len(failed) < len(points)
