"""The ``calib`` commands that describe and run the models: ``models`` and ``simulate``.

Each takes the parsed arguments and the command line as typed, and returns True (success).
"""

from __future__ import annotations

import argparse
import json

from rich.markup import escape
from rich.table import Table

from calib.terminal import stdout_console


def models_command(args: argparse.Namespace, command: str) -> bool:
    from calib.model_info import describe_models

    models = describe_models()
    if args.json:
        print(json.dumps(models, indent=1))
        return True
    console = stdout_console()
    for m in models:
        console.print(f"[bold]{m['name']}[/bold] (seed {m['seed']}): {escape(m['description'])}")
        console.print(
            "  inputs: "
            + escape("; ".join(f"{i['name']} ({'/'.join(i['kinds'])})" for i in m["inputs"]))
        )
        console.print(
            "  outputs: " + escape(", ".join(f"{o['name']} [{o['unit']}]" for o in m["outputs"]))
        )
        console.print(
            "  headline outputs: "
            + escape(", ".join(f"{h['name']} [{h['unit']}]" for h in m["headline_outputs"]))
        )
        table = Table(
            "parameter", "unit", "default", "min", "max", "source", caption="* fitted by default"
        )
        for p in m["parameters"]:
            name = p["name"] + (" *" if p["name"] in m["default_free"] else "")
            table.add_row(
                name,
                p["unit"],
                f"{p['default']:.6g}",
                f"{p['min']:.6g}",
                f"{p['max']:.6g}",
                escape(p["source"]),
            )
        console.print(table)
    return True


def simulate_command(args: argparse.Namespace, command: str) -> bool:
    from calib.experiments import resolve_device
    from calib.pipeline import initial_parameters
    from calib.simulate_run import run_simulation, simulation_table, summary_rows
    from ingest.atomic_file import atomic_write_text

    params = initial_parameters(
        resolve_device(args.model), params_file=args.params, set_items=args.set
    )
    run = run_simulation(
        args.model,
        params=params,
        protocol_file=args.protocol,
        session=args.session,
        t_end=args.t_end,
        dt=args.dt,
    )
    order = [o.name for o in resolve_device(args.model).outputs]
    atomic_write_text(args.out, simulation_table(run.simulation, order))
    table = Table(
        "output", "unit", "min", "max", "final", title=escape(f"{args.model}: {run.description}")
    )
    for name, unit, lo, hi, last in summary_rows(run.simulation):
        table.add_row(name, unit, f"{lo:.5g}", f"{hi:.5g}", f"{last:.5g}")
    stdout_console().print(table)
    if run.headlines:
        table = Table("seed experiment", "value", "unit", "paper", "source")
        for h in run.headlines:
            paper = "—" if h.paper is None else f"{h.paper:.5g}"
            table.add_row(escape(h.name), f"{h.value:.5g}", h.unit, paper, escape(h.source))
        stdout_console().print(table)
    print(f"wrote {args.out}")
    return True
