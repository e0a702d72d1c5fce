"""The bipennate rotary actuator's setup (manifest ``geometry``) and the stepper's constants.

``geometry`` keys, all optional (defaults: the seed 001 rig, SEED_NOTES B 1.2)::

    test: blocked | free | paper       n_springs: 16   springs_in_series: 4   groups_parallel: 4
    pennation_deg: 8.0                  preload_n: 5.0  wahl: false
    cam: {a_m: 0.07717, b_m: 0.04414, r_m: 0.00937}

The spring geometry (wire and coil diameter, pitch, coils) and the material are parameters;
the installed state follows from them: gamma_inst = gamma_L, xi_inst = 1, T_inst = ambient.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any

import numpy as np

from models.constitutive.liang_rogers import check_temperatures
from models.constitutive.shear_law import von_mises_shear
from models.devices.bipennate import stepper as st
from models.elements.spring_large import (
    coil_diameter,
    cos_pennation,
    sine_at_strain,
    spring_length_from_sine,
    stress_factor,
)
from models.errors import ParameterError, SetupError
from models.parameter_sets.seed001 import SEED001_GEOMETRY
from models.parameters import ParameterSet
from models.setup_keys import GeometryUnits, keys_of
from models.thermal import convective_conductance, cross_section, time_constant

TESTS = ("blocked", "free", "paper")
_KEYS = {"test", "n_springs", "springs_in_series", "groups_parallel", "pennation_deg",
         "preload_n", "wahl", "cam"}  # fmt: skip
GEOMETRY_UNITS: GeometryUnits = {
    "pennation_deg": "deg",
    "preload_n": "N",
    "cam.a_m": "m",
    "cam.b_m": "m",
    "cam.r_m": "m",
}
_CAM_KEYS = set(keys_of(GEOMETRY_UNITS, "cam"))


@dataclass(frozen=True)
class CamGeometry:
    """Cam semi-axes a > b [m] and roller radius r [m] (eqs 16-21)."""

    a: float
    b: float
    r: float


@dataclass(frozen=True, kw_only=True)
class BipennateSetup:
    """Validated test, wiring, installation and cam of one bipennate rig."""

    test: str
    n_springs: int
    springs_in_series: int
    groups_parallel: int
    pennation: float  # rad, alpha_p,inst
    preload: float  # N on the follower, F_pre
    wahl: bool
    cam: CamGeometry
    ambient_c: float


def _number(mapping: Mapping[str, Any], key: str, where: str, *, positive: bool = True) -> float:
    value = mapping[key]
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise SetupError(f"{where}.{key}: expected a finite number, found {value!r}")
    if positive and not value > 0:
        raise SetupError(f"{where}.{key}: expected a positive number, found {value!r}")
    return float(value)


def _count(mapping: Mapping[str, Any], key: str) -> int:
    value = mapping[key]
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise SetupError(f"geometry.{key}: expected a positive whole number, found {value!r}")
    return value


def _only_keys(mapping: Any, allowed: set[str], where: str) -> None:
    if not isinstance(mapping, Mapping):
        raise SetupError(f"{where}: expected a mapping, found {mapping!r}")
    unknown = sorted(set(mapping) - allowed)
    if unknown:
        raise SetupError(
            f"{where}.{unknown[0]}: unknown key; expected one of: {', '.join(sorted(allowed))}"
        )


def _cam(cam: Any) -> CamGeometry:
    _only_keys(cam, _CAM_KEYS, "geometry.cam")
    full = {**SEED001_GEOMETRY["cam"], **cam}  # type: ignore[dict-item]
    a, b, r = (_number(full, k, "geometry.cam") for k in ("a_m", "b_m", "r_m"))
    if not a > b:
        raise SetupError(f"geometry.cam.b_m: must be below a_m = {a!r} m, found {b!r}")
    return CamGeometry(a, b, r)


def parse_setup(geometry: Mapping[str, Any], ambient_c: float) -> BipennateSetup:
    """BipennateSetup from the manifest's ``geometry``; SetupError names the offending key."""
    _only_keys(geometry, _KEYS, "geometry")
    full = {**SEED001_GEOMETRY, **geometry}
    if full["test"] not in TESTS:
        raise SetupError(
            f"geometry.test: expected one of {', '.join(TESTS)}, found {full['test']!r}"
        )
    if not isinstance(full["wahl"], bool):
        raise SetupError(f"geometry.wahl: expected true or false, found {full['wahl']!r}")
    n, series, parallel = (
        _count(full, k) for k in ("n_springs", "springs_in_series", "groups_parallel")
    )
    if series * parallel != n:
        raise SetupError(
            f"geometry.n_springs: expected springs_in_series x groups_parallel = "
            f"{series * parallel}, found {n}"
        )
    pennation = _number(full, "pennation_deg", "geometry")
    if not pennation < 90.0:
        raise SetupError(f"geometry.pennation_deg: expected below 90, found {pennation!r}")
    if isinstance(ambient_c, bool) or not math.isfinite(ambient_c):
        raise SetupError(f"ambient_c: expected a finite temperature in degC, found {ambient_c!r}")
    return BipennateSetup(
        test=full["test"],
        n_springs=n,
        springs_in_series=series,
        groups_parallel=parallel,
        pennation=math.radians(pennation),
        preload=_number(full, "preload_n", "geometry"),
        wahl=full["wahl"],
        cam=_cam(full["cam"]),
        ambient_c=float(ambient_c),
    )


@dataclass(frozen=True, kw_only=True)
class SpringModel:
    """What the stepper needs: constants array, thermal constants, installed lengths."""

    constants: np.ndarray
    thermal: tuple[float, float, float, float]  # T_inf, rho_eA/A, rho_eM/A, h pi d
    tau_th: float  # s
    latent: float  # K per unit of xi, dH / c_p
    length_inst: float  # m, L_inst
    length_memorised: float  # m, L_0


def spring_model(params: ParameterSet, setup: BipennateSetup) -> SpringModel:
    """Constants of one spring in ``setup`` with ``params`` (installed at gamma_L, xi = 1)."""
    p = params
    check_temperatures(p["As"], p["Af"], p["Ms"], p["Mf"])
    d, D0, alpha0, n, nu = (
        p["wire_diameter"],
        p["coil_diameter"],
        p["pitch_angle"],
        p["n_coils"],
        p["nu"],
    )
    if not D0 > d:
        raise ParameterError(
            f"parameter 'coil_diameter': must exceed wire_diameter = {d!r} m, found {D0!r}"
        )
    s_inst = sine_at_strain(p["gamma_L"], d, D0, alpha0, nu)
    s_stop = math.sin(alpha0)
    L_inst = spring_length_from_sine(s_inst, n, D0, alpha0, d)
    L_0 = spring_length_from_sine(s_stop, n, D0, alpha0, d)
    w = L_inst * math.sin(setup.pennation)
    if not w < L_0:  # the contracting springs would pass the perpendicular (SEED_NOTES B 1.5)
        limit = math.degrees(math.asin(L_0 / L_inst))
        raise SetupError(
            f"geometry.pennation_deg: expected below arcsin(L_0/L_inst) = {limit:.3f} for these "
            f"spring parameters, found {math.degrees(setup.pennation):.6g}"
        )
    per_spring = setup.preload / (setup.n_springs * cos_pennation(L_inst, w))
    D_inst = coil_diameter(math.asin(s_inst), D0, alpha0)
    c = np.empty(st.N_CONSTANTS)
    c[[st.AS, st.AF, st.MS, st.MF]] = p["As"], p["Af"], p["Ms"], p["Mf"]
    c[st.CA_T], c[st.CM_T] = von_mises_shear(p["CA"]), von_mises_shear(p["CM"])
    c[[st.GA, st.GM, st.GAMMA_L, st.THETA]] = p["Ga"], p["Gm"], p["gamma_L"], p["Theta"]
    c[st.TAU_INST] = stress_factor(D_inst, d, setup.wahl) * per_spring  # eq 6 at the preload
    c[st.AMBIENT] = setup.ambient_c
    c[[st.D_WIRE, st.D0, st.ALPHA0, st.N_COILS, st.NU]] = d, D0, alpha0, n, nu
    c[[st.S_INST, st.S_STOP, st.N_SPRINGS, st.F_PRE]] = (
        s_inst,
        s_stop,
        setup.n_springs,
        setup.preload,
    )
    c[[st.L_INST, st.ALPHA_P_INST, st.W_OFFSET]] = L_inst, setup.pennation, w
    c[st.WAHL] = 1.0 if setup.wahl else 0.0
    # eq 14 per unit length of wire: resistances rho_e / A [ohm/m], h pi d [W/(m K)]
    area = cross_section(d)
    h_perimeter = convective_conductance(p["h"], d, 1.0)
    thermal = (setup.ambient_c, p["rho_eA"] / area, p["rho_eM"] / area, h_perimeter)
    return SpringModel(
        constants=c,
        thermal=thermal,
        tau_th=time_constant(p["rho"], p["c_p"], d, p["h"]),
        latent=p["dH"] / p["c_p"],
        length_inst=L_inst,
        length_memorised=L_0,
    )


def follower_force(tau: np.ndarray, model: SpringModel, setup: BipennateSetup) -> np.ndarray:
    """Blocked test: N_s F cos alpha_p,inst [N] with F from eq 6 at the installed coil."""
    c = model.constants
    D_inst = coil_diameter(math.asin(c[st.S_INST]), c[st.D0], c[st.ALPHA0])
    k = stress_factor(D_inst, c[st.D_WIRE], setup.wahl)
    return setup.n_springs * math.cos(setup.pennation) * np.asarray(tau) / k
