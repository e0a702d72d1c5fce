"""``calib design``: the design variables that optimise one headline output under limits on
others, with the active constraints, sensitivities, a figure, and (with ``--samples``) the
probability that the optimum meets each constraint under the fitted material's uncertainty.

DESIGN.json: ``{"status", "optimum": {NAME: value}, "outputs": {NAME: value},
"active_constraints": [...]}`` plus ``units``, ``at_bounds``, ``constraints``, ``sensitivities``,
``shadow_prices``, ``starts`` and ``uncertainty``. Figure and JSON are rendered before either is
written; each is written atomically.
"""

from __future__ import annotations

import argparse
import json
import math
from typing import Any

import numpy as np

from calib.design import DesignResult, Problem, optimise, parse_constraint, parse_objective
from calib.errors import CalibError
from calib.sweep import column, evaluate, run_points
from calib.sweep_command import check_case, load_material, reference_case
from calib.sweep_spec import check_within, grid_points, range_values
from calib.sweep_uncertainty import Material, probability_met, sample_material

FIGURE_POINTS = {1: 41, 2: 15}  # grid points per axis of the design figure (1 or 2 variables)


def _to_si(value: float, unit: str, si_unit: str, where: str) -> float:
    from ingest.units import to_si

    return float(to_si(np.array([value]), unit, si_unit, what=where)[0])


def uncertainty(
    problem: Problem, result: DesignResult, material: Material, count: int, seed: int
) -> dict[str, Any]:
    """p5/p95 of every output at the optimum over ``count`` material samples, and the
    probability that each constraint is met."""
    samples = sample_material(material, count, np.random.default_rng(seed))
    names = [o.name for o in problem.case.outputs]
    table = np.full((count, len(names)), math.nan)
    for i, sample in enumerate(samples):
        try:
            outputs = evaluate(problem.case, result.optimum, sample)
        except ValueError:
            continue
        table[i] = [outputs[n] for n in names]
    spread = {}
    with np.errstate(all="ignore"):
        for j, n in enumerate(names):
            finite = table[np.isfinite(table[:, j]), j]
            spread[n] = (
                {"p5": float(np.percentile(finite, 5)), "p95": float(np.percentile(finite, 95))}
                if finite.size
                else {"p5": None, "p95": None}
            )
    probability = {
        c.text: probability_met(
            table[:, names.index(c.output)],
            [c.margin(v) >= 0 for v in table[:, names.index(c.output)]],
        )
        for c in problem.constraints
    }
    return {
        "samples": count,
        "seed": seed,
        "material": material.source,
        "sampled_parameters": list(material.names),
        "outputs": spread,
        "probability_met": probability,
    }


def design_figure(problem: Problem, result: DesignResult, fmt: str, workers: int) -> bytes:
    """Objective over the design space (line or contours), constraint limits, the optimum."""
    from reports.figures import figure_bytes
    from reports.sweep_figure import DesignView, figure_design

    variables = problem.case.variables
    n = FIGURE_POINTS[len(variables)]
    axes = [np.linspace(lo, hi, n) for lo, hi in zip(problem.lower, problem.upper, strict=True)]
    # the second variable varies slowest, so the values reshape to (len(y), len(x))
    points = [dict(reversed(list(p.items()))) for p in grid_points(variables[::-1], axes[::-1])]
    results = run_points(problem.case, points, workers=workers)
    names = [o.name for o in problem.case.outputs]
    shape = (n,) if len(variables) == 1 else (n, n)

    def surface(name: str) -> np.ndarray:
        return np.array([r.values[names.index(name)] for r in results]).reshape(shape)

    units = {o.name: o.unit for o in problem.case.outputs}
    objective = problem.objective
    view = DesignView(
        axis_labels=[column(v.name, v.unit) for v in variables],
        axes=axes,
        objective_label=column(objective.output, objective.unit),
        objective=surface(objective.output),
        constraints={
            column(c.output, units[c.output]): surface(c.output) for c in problem.constraints
        },
        limits={column(c.output, units[c.output]): c.limit for c in problem.constraints},
        optimum=[result.optimum[v.name] for v in variables],
    )
    title = f"{problem.case.model}: {objective.text} ({result.status})"
    return figure_bytes(figure_design(view, title), fmt)


def design_document(
    problem: Problem, result: DesignResult, command: str, extra: dict[str, Any]
) -> dict[str, Any]:
    """DESIGN.json as a dict (NaN written as null)."""

    def num(x: float) -> float | None:
        return float(x) if math.isfinite(x) else None

    units = {o.name: o.unit for o in problem.case.outputs}
    return {
        "status": result.status,
        "message": result.message,
        "model": problem.case.model,
        "objective": {"text": problem.objective.text, "output": problem.objective.output},
        "optimum": result.optimum,
        "outputs": {n: num(v) for n, v in result.outputs.items()},
        "active_constraints": result.active_constraints,
        "at_bounds": result.at_bounds,
        "units": {
            **{v.name: v.unit for v in problem.case.variables},
            **units,
        },
        "ranges": {
            v.name: [float(lo), float(hi)]
            for v, lo, hi in zip(problem.case.variables, problem.lower, problem.upper, strict=True)
        },
        "constraints": [
            {
                "text": c.text,
                "output": c.output,
                "op": c.op,
                "limit": c.limit,
                "unit": c.unit,
                "value": num(result.outputs.get(c.output, math.nan)),
                "met": bool(c.margin(result.outputs.get(c.output, math.nan)) >= -1e-4),
            }
            for c in problem.constraints
        ],
        "sensitivities": {
            n: {v: num(d) for v, d in row.items()} for n, row in result.sensitivities.items()
        },
        "shadow_prices": result.shadow_prices,
        "starts": [
            {
                "start": s.start,
                "end": s.end,
                "objective": num(s.objective),
                "worst_margin": num(s.worst_margin),
                "success": s.success,
                "message": s.message,
                "evaluations": s.nfev,
            }
            for s in result.starts
        ],
        **extra,
        "command": command,
    }


def design_command(args: argparse.Namespace, command: str) -> bool:
    """Optimise; write DESIGN.json and the figure if asked; True when the status is optimal."""
    from rich.table import Table

    from calib.terminal import Progress, stdout_console
    from ingest.atomic_file import atomic_write_bytes, atomic_write_text

    if not args.vary:
        raise CalibError("--vary: give at least one design variable NAME=LO:HI")
    if args.starts < 1:
        raise CalibError(f"--starts: must be >= 1, found {args.starts}")
    if args.workers < 1:
        raise CalibError(f"--workers: must be >= 1, found {args.workers}")
    from calib.outputs import figure_format

    fmt = figure_format(args.figure, "--figure")
    if fmt is not None and len(args.vary) > 2:
        raise CalibError("--figure: a design figure needs one or two --vary variables")
    ranges = [range_values(spec) for spec in args.vary]
    material = load_material(args)
    case = reference_case(args, [name for name, _, _ in ranges], material)
    for variable, (_, lo, hi) in zip(case.variables, ranges, strict=True):
        check_within(variable, [lo, hi], "--vary")
    outputs = {o.name: o for o in case.outputs}
    objective = parse_objective(args.objective, outputs)
    constraints = tuple(parse_constraint(t, outputs, _to_si) for t in args.constraint)
    problem = Problem(
        case=case,
        lower=np.array([lo for _, lo, _ in ranges]),
        upper=np.array([hi for _, _, hi in ranges]),
        objective=objective,
        constraints=constraints,
    )
    check_case(case, problem.point(np.full(len(ranges), 0.5)), "--vary")
    with Progress(f"calib design {case.model}") as progress:
        progress.status.update(f"calib design {case.model}: {args.starts} SLSQP starts")
        result = optimise(problem, starts=args.starts, seed=args.seed, workers=args.workers)
        extra: dict[str, Any] = {"material": None if material is None else material.source}
        if args.samples:
            assert material is not None
            progress.status.update(f"calib design {case.model}: {args.samples} material samples")
            extra["uncertainty"] = uncertainty(problem, result, material, args.samples, args.seed)
        figure = None
        if fmt is not None:
            progress.status.update(f"calib design {case.model}: figure")
            figure = design_figure(problem, result, fmt, args.workers)
    document = design_document(problem, result, command, extra)
    if args.out is not None:
        atomic_write_text(args.out, json.dumps(document, indent=1) + "\n")
    if figure is not None:
        atomic_write_bytes(args.figure, figure)
    table = Table("", "value", "unit", title=f"{case.model}: {objective.text} — {result.status}")
    units = document["units"]
    for name, value in result.optimum.items():
        table.add_row(name, f"{value:.6g}", units[name])
    for name, value in result.outputs.items():
        table.add_row(name, f"{value:.6g}", units[name])
    stdout_console().print(table)
    print("active constraints: " + (", ".join(result.active_constraints) or "none"))
    if result.at_bounds:
        print("at bounds: " + ", ".join(f"{n} ({b})" for n, b in result.at_bounds.items()))
    if "uncertainty" in extra:
        for text, p in extra["uncertainty"]["probability_met"].items():
            print(f"P({text}) = {p:.3f} over {args.samples} material samples")
    written = [str(p) for p in (args.out, args.figure) if p is not None]
    if written:
        print("wrote " + " and ".join(written))
    return result.status == "optimal"
