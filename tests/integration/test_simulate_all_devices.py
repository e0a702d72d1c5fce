"""`calib simulate` runs every device from a protocol YAML and writes the DESIGN.md CSV."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
import yaml

from calib.cli import main
from ingest.protocol_schema import PROTOCOL_KINDS
from models.protocol import Protocol
from models.registry import DEVICES

# esmaa_bending_pplus has no inputs: its curvature reference is part of the geometry
DRIVEN = sorted(name for name, device in DEVICES.items() if device.inputs)
T_END, DT = 6.0, 0.1  # s


def protocol_entry(protocol: Protocol, folder: Path, name: str) -> dict:
    """A protocol YAML entry: steps for a held protocol, a CSV column for a sampled one, in the
    SI unit of the kind (which a model's protocol is in)."""
    unit = PROTOCOL_KINDS[protocol.kind]
    if protocol.interpolation == "hold":
        steps = [[float(t), float(v)] for t, v in zip(protocol.time, protocol.values, strict=True)]
        return {"kind": protocol.kind, "unit": unit, "steps": steps}
    path = folder / f"{name}.csv"
    pairs = zip(protocol.time.tolist(), protocol.values.tolist(), strict=True)
    rows = "\n".join(f"{t!r},{v!r}" for t, v in pairs)
    path.write_text("t_s,value\n" + rows + "\n")
    return {"kind": protocol.kind, "unit": unit, "file": path.name, "column": "value",
            "time": {"column": "t_s", "unit": "s"}}  # fmt: skip


@pytest.mark.parametrize("name", DRIVEN)
def test_simulate_from_a_protocol_file(name: str, tmp_path: Path) -> None:
    device = DEVICES[name]
    inputs = device.seed_experiment().inputs
    entries = {k: protocol_entry(p, tmp_path, k) for k, p in inputs.items()}
    document = next(iter(entries.values())) if len(entries) == 1 else {"inputs": entries}
    (tmp_path / "protocol.yaml").write_text(yaml.safe_dump(document))
    out = tmp_path / "sim.csv"
    argv = ["simulate", name, "--protocol", str(tmp_path / "protocol.yaml"),
            "--t-end", str(T_END), "--dt", str(DT), "--out", str(out)]  # fmt: skip
    assert main(argv) == 0
    header, *rows = out.read_text().splitlines()
    expected = ["time [s]"] + [f"{o.name} [{o.unit}]" for o in device.outputs]
    assert header.split(",") == expected
    values = np.array([[float(x) for x in row.split(",")] for row in rows])
    np.testing.assert_allclose(values[:, 0], np.arange(0.0, T_END + DT / 2, DT), atol=1e-12)
    assert np.all(np.isfinite(values))
