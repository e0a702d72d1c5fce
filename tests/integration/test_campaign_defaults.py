"""Issue 11, item 4: defaults follow the campaign. Four isobaric sessions at 50/100/150/200 MPa
fitted with no option free CA and CM (the stress levels separate them from the transformation
temperatures), give each session its own strain offset (the export zeroes the strain at the hot
end) and start from the tangent method; the known truth is recovered.

The sessions are written as real session folders (CSV + session.yaml), simulated by the
isobaric device with Flexinol-like values (calib.fit is not involved in making them).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from calib.cleaning_stage import CleaningChoice
from calib.pipeline import fit_sessions
from models.devices.isobaric import Isobaric
from models.parameters import ParameterSet
from models.protocol import Protocol

DEVICE = Isobaric()
# Flexinol-like truth (CA 8.8, CM 7.4 MPa/K as the hand-freed fit of the real curves)
TRUTH = {"As": 68.0, "Af": 86.0, "Ms": 62.0, "Mf": 47.0, "CA": 8.8e6, "CM": 7.4e6, "eps_L": 0.04}
STRESSES_MPA = (50, 100, 150, 200)
NOISE = 2e-5  # strain, 1 sigma: an extensometer's resolution
RECOVERY_SIGMAS = 3.0  # a correct fit lands within 3 standard errors of the truth
LITERATURE_DEFAULT = 10.3e6  # Pa/degC, Liang & Rogers: where CA and CM would stay if fixed


def write_session(root: Path, mpa: int, rng: np.random.Generator) -> Path:
    folder = root / f"iso{mpa}"
    folder.mkdir()
    time = np.arange(0.0, 220.0, 0.5)
    temperature = 30.0 + 110.0 * (1.0 - np.abs(time - 110.0) / 110.0)  # 30 -> 140 -> 30 degC
    inputs = {
        "temperature": Protocol(
            kind="temperature", time=time, values=temperature, interpolation="linear"
        ),
        "stress": Protocol.steps("stress", [[0.0, mpa * 1e6]]),
    }
    truth = ParameterSet.from_specs(DEVICE.parameters).with_values(TRUTH)
    strain = DEVICE.simulate(truth, inputs, time, setup=DEVICE.setup({}, 23.0))["strain"]
    strain = strain + rng.normal(0.0, NOISE, time.size)
    strain = strain - strain[np.argmax(temperature)]  # the export zeroes the hot end
    rows = "\n".join(
        f"{t:.3f},{T:.4f},{e:.7e}" for t, T, e in zip(time, temperature, strain, strict=True)
    )
    (folder / "frame.csv").write_text("t_s,T_C,strain\n" + rows + "\n")
    manifest = {
        "session": f"iso{mpa}",
        "device": "isobaric",
        "ambient_c": 23.0,
        "geometry": {},
        "protocol": {"inputs": {"temperature": {"channel": "temperature"},
                                "stress": {"kind": "stress", "unit": "MPa", "steps": [[0, mpa]]}}},
        "sensors": {"frame": {"file": "frame.csv", "format": "csv",
                              "time": {"column": "t_s", "unit": "s"},
                              "channels": {"temperature": {"column": "T_C", "unit": "degC"},
                                           "strain": {"column": "strain", "unit": "1"}}}},
    }  # fmt: skip
    (folder / "session.yaml").write_text(yaml.safe_dump(manifest))
    return folder


def test_four_stress_levels_free_ca_and_cm_by_default(tmp_path: Path, rng) -> None:
    sessions = [write_session(tmp_path, mpa, rng) for mpa in STRESSES_MPA]
    result = fit_sessions(sessions, cleaning=CleaningChoice(enabled=False))
    defaults = result.method_info["defaults"]
    assert {"CA", "CM"} <= set(defaults["free"]) and defaults["per_session"] == ["offset.strain"]
    assert any("CA freed" in n and "4 stress levels" in n for n in defaults["notes"])
    assert result.method_info["start"]["method"] == "tangent"
    assert result.status == "converged", result.message
    for name, truth in TRUTH.items():
        p = result.parameters[name]
        assert p.vary and abs(p.value - truth) <= RECOVERY_SIGMAS * p.stderr, (name, p.value)
    for name in ("CA", "CM"):  # not left at the literature default
        assert (
            abs(result.parameters[name].value - LITERATURE_DEFAULT)
            > 10 * result.parameters[name].stderr
        )
    assert {f"offset.strain[iso{m}]" for m in STRESSES_MPA} <= set(result.parameters)


def test_one_stress_level_keeps_the_models_free_set(tmp_path: Path, rng) -> None:
    result = fit_sessions(
        [write_session(tmp_path, 100, rng)], cleaning=CleaningChoice(enabled=False)
    )
    defaults = result.method_info["defaults"]
    assert "CA" not in defaults["free"] and "CM" not in defaults["free"]
    assert any("one stress level (100 MPa)" in n for n in defaults["notes"])
