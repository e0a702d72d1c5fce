"""``calib dsc FILE``: transformation temperatures and enthalpies from a DSC export.

Reads the export (ingest.readers.dsc_text), analyses every heating and cooling scan
(calib.dsc_analysis), picks the headline scans (the slowest rate that has both a heating and a
cooling result, or ``--rate``), and writes DSC.json, a parameter file that ``calib fit --params``
takes as starting values, and a figure. Every output is rendered first, then each is written
atomically: an error leaves none of them half-written.
"""

from __future__ import annotations

import argparse
import json
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from calib import __version__
from calib.dsc_analysis import (
    BASELINE_WINDOW_K,
    MARGIN_K,
    DscPeak,
    ScanAnalysis,
    Tangent,
    analyse_scan,
)
from calib.errors import CalibError
from calib.outputs import figure_format
from ingest.atomic_file import atomic_write_bytes
from ingest.hashing import sha256_file
from ingest.readers.dsc_text import DscExport, DscSegment, read_dsc_text
from models.parameters import ParameterSet
from models.registry import get_device
from reports.dsc_figure import DscPanel, dsc_figure_file

J_PER_G = 1e3  # J/kg per J/g
W_PER_G = 1e3  # W/kg per W/g
FLANKS = ("main", "outer")
NAMES = {"heating": ("As", "Af"), "cooling": ("Mf", "Ms")}  # (low-T flank, high-T flank)
METHOD = {
    "temperature": "specimen temperature (the export's Sample Temperature) [degC]",
    "heat_flow": "Unsubtracted Heat Flow minus Baseline Heat Flow (the instrument's baseline run "
    "subtracted), or the export's Heat Flow, divided by the sample mass [W/g]",
    "baseline": f"linear: a least-squares line through the flat scan {BASELINE_WINDOW_K:g} K "
    f"wide, {MARGIN_K:g} K below and above the transformation (ASTM F2004, ISO 11357-1)",
    "temperatures": "ASTM F2004 tangent construction: the tangent at the inflection point of a "
    "peak's flank meets the baseline; low-temperature flank: As (heating), Mf (cooling); "
    "high-temperature flank: Af, Ms",
    "flanks": {
        "main": "both flanks of the largest peak",
        "outer": "the low flank of the lowest and the high flank of the highest peak whose "
        "tangent meets the baseline (on cooling an R-phase peak then gives Ms)",
    },
    "enthalpy": "area between heat flow and baseline over the transformation, integrated over "
    "time (= area over temperature / rate), per sample mass [J/g]",
    "sign": "dH > 0: heat absorbed (heating, endothermic); dH < 0: heat released (cooling, "
    "exothermic); top-level dH is the mean magnitude of the headline heating and cooling",
    "start_transient": "the first 60 s of every scan are not analysed",
}


def _heat_flow(segment: DscSegment) -> np.ndarray:
    columns = segment.columns
    if "heat_flow" in columns:
        return columns["heat_flow"]
    if "heat_flow_baseline" in columns:
        return columns["heat_flow_unsubtracted"] - columns["heat_flow_baseline"]
    return columns["heat_flow_unsubtracted"]


def _scans(export: DscExport) -> list[DscSegment]:
    scans = [s for s in export.segments if s.step is not None and s.step.kind in ("heat", "cool")]
    if not scans:
        raise CalibError(
            f"{export.path}: no heating or cooling scan; expected blocks such as "
            "'4) DSC Temperature Scan' whose method step heats or cools at a rate"
        )
    return scans


def _rate_k_per_min(segment: DscSegment) -> float:
    return round(segment.step.rate_k_per_s * 60.0, 3)  # type: ignore[union-attr]


def _tangent_json(tangent: Tangent | None) -> dict[str, float] | None:
    if tangent is None:
        return None
    return {
        "temperature_c": round(tangent.temperature_c, 3),
        "inflection_c": round(tangent.inflection_c, 3),
        "slope_w_per_g_k": tangent.slope / W_PER_G,
    }


def _peak_json(peak: DscPeak) -> dict[str, Any]:
    """A peak; its flank tangents are named by side, not As/Af..., as a peak of a staged
    transformation (an R-phase) is not the martensite or austenite one."""
    return {
        "temperature_c": round(peak.temperature_c, 3),
        "height_w_per_g": round(peak.height / W_PER_G, 6),
        "tangent_low": _tangent_json(peak.low),
        "tangent_high": _tangent_json(peak.high),
        "limits_c": [round(v, 3) for v in peak.limits_c],
        "area_j_per_g": round(peak.area_j_per_kg / J_PER_G, 4),
    }


def flank_tangents(analysis: ScanAnalysis, flanks: str) -> tuple[Tangent | None, Tangent | None]:
    """The (low-T, high-T) flank tangents that give the scan's two temperatures."""
    if flanks == "main":
        return analysis.main_peak.low, analysis.main_peak.high
    lows = [p.low for p in analysis.peaks if p.low is not None]
    highs = [p.high for p in analysis.peaks if p.high is not None]
    return (lows[0] if lows else None), (highs[-1] if highs else None)


def _scan_json(
    segment: DscSegment, analysis: ScanAnalysis | None, error: str | None, flanks: str
) -> dict[str, Any]:
    step = segment.step
    record: dict[str, Any] = {
        "segment": segment.number,
        "direction": "heating" if step.kind == "heat" else "cooling",  # type: ignore[union-attr]
        "rate_k_per_min": _rate_k_per_min(segment),
        "lines": [int(segment.lines[0]), int(segment.lines[-1])],
    }
    if analysis is None:
        record["error"] = error
        return record
    names = NAMES[analysis.direction]
    low, high = flank_tangents(analysis, flanks)
    slope, intercept = analysis.baseline
    record.update(
        {
            names[0]: None if low is None else round(low.temperature_c, 3),
            names[1]: None if high is None else round(high.temperature_c, 3),
            "peak_temperature_c": round(analysis.main_peak.temperature_c, 3),
            "dH_j_per_g": round(analysis.enthalpy_j_per_kg / J_PER_G, 4),
            "measured_rate_k_per_min": round(analysis.rate_k_per_s * 60.0, 3),
            "transformation_c": [round(v, 3) for v in analysis.limits_c],
            "baseline": {
                "slope_w_per_g_k": slope / W_PER_G,
                "at_0c_w_per_g": intercept / W_PER_G,
                "windows_c": [[round(a, 3), round(b, 3)] for a, b in analysis.baseline_windows_c],
            },
            "noise_w_per_g": analysis.noise / W_PER_G,
            "peak_direction": "up" if analysis.peak_sign > 0 else "down",
            "main_peak": analysis.main,
            "peaks": [_peak_json(p) for p in analysis.peaks],
        }
    )
    return record


def _headline_rate(records: Sequence[dict[str, Any]], wanted: float | None, path: str) -> float:
    done = [r for r in records if "error" not in r]
    rates = {d: {r["rate_k_per_min"] for r in done if r["direction"] == d} for d in NAMES}
    for direction, found in rates.items():
        if not found:
            reasons = "; ".join(r["error"] for r in records if r["direction"] == direction)
            raise CalibError(
                f"{path}: no {direction} scan with a transformation peak; expected one "
                f"({reasons or 'the file has no ' + direction + ' scan'})"
            )
    both = sorted(rates["heating"] & rates["cooling"])
    if wanted is not None:
        if wanted not in both:
            raise CalibError(
                f"--rate {wanted:g}: expected a rate [K/min] with both a heating and a cooling "
                f"result: {', '.join(f'{r:g}' for r in both) or 'none'}"
            )
        return wanted
    return both[0] if both else min(rates["heating"] | rates["cooling"])


def _pick(records: Sequence[dict[str, Any]], direction: str, rate: float) -> dict[str, Any]:
    done = [r for r in records if "error" not in r and r["direction"] == direction]
    return min(done, key=lambda r: (abs(r["rate_k_per_min"] - rate), r["rate_k_per_min"]))


def dsc_document(
    export: DscExport, *, rate: float | None, flanks: str, command: str
) -> tuple[dict[str, Any], list[tuple[DscSegment, ScanAnalysis]]]:
    """DSC.json as a dict, and the analysed scans (for the figure)."""
    records, analysed = [], []
    for segment in _scans(export):
        what = f"{export.path}: segment {segment.number} (line {int(segment.lines[0])})"
        try:
            analysis = analyse_scan(
                segment.columns["time"],
                segment.columns["sample_temperature"],
                _heat_flow(segment) / export.sample_mass_kg,
                what=what,
            )
        except CalibError as error:
            records.append(_scan_json(segment, None, str(error), flanks))
            continue
        records.append(_scan_json(segment, analysis, None, flanks))
        analysed.append((segment, analysis))
    headline = _headline_rate(records, rate, export.path)
    heating, cooling = _pick(records, "heating", headline), _pick(records, "cooling", headline)
    warnings = [
        f"segment {r['segment']} not analysed: {r['error']}" for r in records if "error" in r
    ]
    temps = {
        name: record.get(name)
        for record in (heating, cooling)
        for name in NAMES[record["direction"]]
    }
    for name, value in temps.items():
        if value is None:
            raise CalibError(
                f"{export.path}: {name}: the flank has no tangent that meets the baseline"
            )
    for record in (heating, cooling):
        if len(record["peaks"]) > 1:
            warnings.append(
                f"segment {record['segment']} ({record['direction']}) has "
                f"{len(record['peaks'])} peaks at "
                + ", ".join(f"{p['temperature_c']:.1f}" for p in record["peaks"])
                + f" degC; --flanks {flanks}: {METHOD['flanks'][flanks]}"
            )
    if {r["peak_direction"] for r in (heating, cooling)} == {"up", "down"}:
        convention = "endothermic up" if heating["peak_direction"] == "up" else "endothermic down"
    else:
        convention = "unclear: heating and cooling peaks point the same way"
        warnings.append(f"{convention}; check the heat flow column")
    dh = 0.5 * (abs(heating["dH_j_per_g"]) + abs(cooling["dH_j_per_g"]))
    document = {
        **{name: temps[name] for name in ("As", "Af", "Ms", "Mf")},
        "dH": round(dh, 4),
        "dH_heating": heating["dH_j_per_g"],
        "dH_cooling": cooling["dH_j_per_g"],
        "units": {"As": "degC", "Af": "degC", "Ms": "degC", "Mf": "degC", "dH": "J/g"},
        "headline": {
            "rate_k_per_min": headline,
            "heating_segment": heating["segment"],
            "cooling_segment": cooling["segment"],
            "rule": "--rate"
            if rate is not None
            else "the slowest rate with both a heating and "
            "a cooling result (least thermal lag between specimen and sensor)",
            "flanks": flanks,
        },
        "sample": {
            "id": export.sample_id,
            "mass_mg": export.sample_mass_kg * 1e6,
            "mass_line": export.mass_line,
        },
        "heat_flow_convention": convention,
        "method": METHOD,
        "scans": records,
        "warnings": warnings,
        "input": {"path": export.path, "sha256": sha256_file(export.path)},
        "command": command,
        "version": __version__,
    }
    return document, analysed


def params_yaml(document: dict[str, Any], model: str) -> str:
    """The parameter file: As, Af, Ms, Mf [degC] and dH [J/kg] that ``model`` declares, as
    ``{NAME: {value: V}}`` (bounds and vary stay the model's and the command line's)."""
    device = get_device(model)
    params = ParameterSet.from_specs(device.parameters)
    values = {n: document[n] for n in ("As", "Af", "Ms", "Mf")} | {"dH": document["dH"] * J_PER_G}
    lines = [
        f"# starting values from calib dsc {document['input']['path']}",
        f"# ({document['headline']['rate_k_per_min']:g} K/min scans, segments "
        f"{document['headline']['heating_segment']} and {document['headline']['cooling_segment']};"
        " ASTM F2004 tangents)",
        "# calib has no priors: emcee samples uniformly within each parameter's min..max, so these",
        "# are starting values only. Use: calib fit SESSION --params THIS.yaml",
    ]
    for name, value in values.items():
        if name not in params:
            lines.append(f"# {name} = {value:.6g}: not a parameter of model '{model}'")
            continue
        entry = params.parameter(name)
        if not entry.lower <= value <= entry.upper:
            lines.append(
                f"# {name} = {value:.6g} {entry.unit}: outside model '{model}' bounds "
                f"[{entry.lower:g}, {entry.upper:g}], left out"
            )
            continue
        lines.append(f"{name}: {{value: {value:.6g}}}  # [{entry.unit}]")
    return "\n".join(lines) + "\n"


def _panel(segment: DscSegment, analysis: ScanAnalysis, flanks: str, mass_kg: float) -> DscPanel:
    used = analysis.used
    temperature = segment.columns["sample_temperature"][used]
    heat_flow = _heat_flow(segment)[used] / mass_kg / W_PER_G
    slope, intercept = analysis.baseline
    (a, _), (_, b) = analysis.baseline_windows_c
    grid = np.linspace(a, b, 50)
    names = NAMES[analysis.direction]
    tangents, marks = [], {}
    for name, tangent in zip(names, flank_tangents(analysis, flanks), strict=True):
        if tangent is None:
            continue
        t0, t1 = sorted((tangent.temperature_c, tangent.inflection_c))
        t0, t1 = t0 - 2.0, t1 + 2.0
        q = [
            (tangent.heat_flow + tangent.slope * (t - tangent.inflection_c)) / W_PER_G
            for t in (t0, t1)
        ]
        tangents.append(((t0, q[0]), (t1, q[1])))
        marks[name] = (tangent.temperature_c, (slope * tangent.temperature_c + intercept) / W_PER_G)
    rate = _rate_k_per_min(segment)
    return DscPanel(
        title=f"segment {segment.number}: {analysis.direction} at {rate:g} K/min",
        heating=analysis.direction == "heating",
        temperature_c=np.asarray(temperature),
        heat_flow_w_per_g=np.asarray(heat_flow),
        baseline=(grid, (slope * grid + intercept) / W_PER_G),
        tangents=tangents,
        marks=marks,
        peaks=[p.temperature_c for p in analysis.peaks],
        note=f"dH = {analysis.enthalpy_j_per_kg / J_PER_G:+.1f} J/g",
    )


def _panels(
    export: DscExport,
    analysed: Sequence[tuple[DscSegment, ScanAnalysis]],
    records: Sequence[dict[str, Any]],
    flanks: str,
) -> list[DscPanel | str | None]:
    """One row per rate (slowest first): heating left, cooling right; a scan that could not be
    analysed shows why."""
    done = {s.number: (s, a) for s, a in analysed}
    places: list[DscPanel | str | None] = []
    for rate in sorted({r["rate_k_per_min"] for r in records}):
        for direction in ("heating", "cooling"):
            record = next(
                (r for r in records if r["rate_k_per_min"] == rate and r["direction"] == direction),
                None,
            )
            if record is None:
                places.append(None)
            elif record["segment"] in done:
                segment, analysis = done[record["segment"]]
                places.append(_panel(segment, analysis, flanks, export.sample_mass_kg))
            else:
                reason = record["error"].split("): ", 1)[-1]
                places.append(
                    f"segment {record['segment']}: {direction} at {rate:g} K/min not analysed:\n"
                    + reason
                )
    return places


def _check_output(path: Path | None, option: str) -> None:
    if path is not None and path.is_dir():
        raise CalibError(f"{option} {path}: is a folder; expected a file name")


def dsc_command(args: argparse.Namespace, command: str) -> bool:
    """Analyse the DSC export ``args.file``; write the files asked for; print the summary."""
    if args.flanks not in FLANKS:
        raise CalibError(f"--flanks {args.flanks}: expected one of {', '.join(FLANKS)}")
    for path, option in (
        (args.out, "--out"),
        (args.params_out, "--params-out"),
        (args.figure, "--figure"),
    ):
        _check_output(path, option)
    fmt = figure_format(args.figure, "--figure")
    try:
        get_device(args.model)
    except KeyError as error:
        raise CalibError(f"--model: {error.args[0]}") from None
    export = read_dsc_text(args.file)
    document, analysed = dsc_document(export, rate=args.rate, flanks=args.flanks, command=command)
    outputs: list[tuple[Path, bytes]] = []
    if args.out is not None:
        outputs.append((args.out, (json.dumps(document, indent=2) + "\n").encode()))
    if args.params_out is not None:
        outputs.append((args.params_out, params_yaml(document, args.model).encode()))
    if args.figure is not None:
        title = f"{Path(export.path).name}: {export.sample_id}, {export.sample_mass_kg * 1e6:g} mg"
        panels = _panels(export, analysed, document["scans"], args.flanks)
        outputs.append((args.figure, dsc_figure_file(panels, title, fmt)))
    for path, data in outputs:
        atomic_write_bytes(path, data)
    head = document["headline"]
    print(
        f"{export.path}: {head['rate_k_per_min']:g} K/min (segments {head['heating_segment']}, "
        f"{head['cooling_segment']}): As {document['As']:.1f}  Af {document['Af']:.1f}  "
        f"Ms {document['Ms']:.1f}  Mf {document['Mf']:.1f} degC  dH {document['dH']:.1f} J/g"
    )
    for record in document["scans"]:
        if "error" in record:
            continue
        names = NAMES[record["direction"]]
        print(
            f"  segment {record['segment']}: {record['direction']} {record['rate_k_per_min']:g} "
            f"K/min  {names[0]} {record[names[0]]}  {names[1]} {record[names[1]]}  peaks "
            + ", ".join(f"{p['temperature_c']:.1f}" for p in record["peaks"])
            + f" degC  dH {record['dH_j_per_g']:+.1f} J/g"
        )
    for warning in document["warnings"]:
        print(f"calib dsc: warning: {warning}")
    for path, _ in outputs:
        print(f"wrote {path}")
    return True
