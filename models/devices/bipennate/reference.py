"""A second implementation of ``bipennate_rotary``: the rate form of eq 13 under LSODA.

State y = (T, xi) of one spring; the right-hand side is plain Python. With the current on
(heating branch) or off (cooling branch), eq 13 and eq 14 are linear in the two rates::

    dT/dt  = q + (dH/c_p) dxi/dt,     q = (I^2 rho_e(xi)/A - h pi d (T - T_inf)) / (rho A c_p)
    dxi/dt = eta_T dT/dt + eta_tau (tau_xi dxi/dt + tau_T dT/dt)

where tau(xi, T) is the mechanical closure (blocked: eq 10 at L_inst; free: eq 10 against the
constant follower force, solved here with scipy's brentq) and tau_xi, tau_T its partial
derivatives (central differences). The rate is taken only while the state sits on the
active branch and moves the way the ratchet allows. Each constant-current segment is one
solve_ivp call; the turning-point memory is re-anchored between segments after a
transforming segment, which matches the stepper's per-step re-anchoring whenever the heating
and cooling windows do not overlap (true for every parameter set of SEED_NOTES B 1.2).

This is the test oracle of the stepper (``models.devices.bipennate.stepper``) and the
LSODA baseline of ``benchmarks/bench_simulate.py`` (timed by ``tests/support/bipennate_run.py``).
"""

from __future__ import annotations

import numpy as np
from scipy.integrate import solve_ivp
from scipy.optimize import brentq

from models.base import Inputs, Simulation, check_inputs
from models.constitutive.elahinia_ahmadian import (
    branch_fraction,
    cooling_rates,
    heating_rates,
    reanchor,
)
from models.constitutive.shear_law import shear_stress
from models.devices.bipennate import stepper as st
from models.devices.bipennate.rotary import BipennateRotary, assemble
from models.devices.bipennate.setup import BipennateSetup, SpringModel, spring_model
from models.elements.spring_large import surface_shear_strain
from models.errors import ProtocolError, SimulationError
from models.parameters import ParameterSet

ON_BRANCH = 1e-6  # xi within this of the branch value counts as on it (integration drift ~rtol)
XI_STEP = 1e-6  # central-difference step in xi for tau_xi: truncation ~1e-12 relative
T_STEP = 1e-4  # K, central-difference step for tau_T (tau is linear in T off the stop)
DEFAULT_RTOL = 1e-8
# The rates vanish on both sides of a window, so a long step can jump across a whole window
# unseen: at the seed rig's ~70 K/s, 0.02 s is 1.4 K, a seventh of the 10 K heating window.
MAX_STEP_S = 0.02


class Closure:
    """tau(xi, T) of one test, solved independently of the stepper's Illinois iteration."""

    def __init__(self, test: int, model: SpringModel) -> None:
        self.test, self.c = test, model.constants

    def _eq10(self, s: float, xi: float, dT: float) -> float:
        c = self.c
        gamma = surface_shear_strain(s, c[st.D_WIRE], c[st.D0], c[st.ALPHA0], c[st.NU])
        return shear_stress(
            gamma, xi, dT, c[st.TAU_INST], c[st.GAMMA_L], c[st.GA], c[st.GM], c[st.THETA]
        )

    def solve(self, xi: float, T: float) -> tuple[float, float]:
        """(tau [Pa], s = sin alpha) at fraction ``xi`` and temperature ``T`` [degC]."""
        c = self.c
        dT = T - c[st.AMBIENT]
        if self.test == st.BLOCKED:
            return self._eq10(c[st.S_INST], xi, dT), c[st.S_INST]
        stop = c[st.S_STOP]
        if self._eq10(stop, xi, dT) >= st.load_stress(stop, c):  # on the solid stop
            return self._eq10(stop, xi, dT), stop
        s = brentq(
            lambda s: self._eq10(s, xi, dT) - st.load_stress(s, c),
            stop,
            st.SINE_MAX,
            xtol=1e-15,
            maxiter=200,
        )
        return st.load_stress(s, c), s

    def __call__(self, xi: float, T: float) -> float:
        return self.solve(xi, T)[0]


def _rhs(closure: Closure, model: SpringModel, current: float, *, memory: float):
    """f(t, [T, xi]) on the branch picked by the current (on: heating, off: cooling)."""
    c = model.constants
    ambient, r_a, r_m, h_perimeter = model.thermal
    heat_capacity = h_perimeter * model.tau_th  # rho A c_p = h pi d tau_th
    heating = current != 0.0
    rates = heating_rates if heating else cooling_rates
    window = (c[st.AS], c[st.AF]) if heating else (c[st.MS], c[st.MF])
    coefficient = c[st.CA_T] if heating else c[st.CM_T]

    def rhs(t: float, y: np.ndarray) -> list[float]:
        T, xi = float(y[0]), float(y[1])
        r = r_m * xi + r_a * (1.0 - xi)
        q = (current * current * r - h_perimeter * (T - ambient)) / heat_capacity  # eq 14
        tau = closure(xi, T)
        eq = branch_fraction(
            heating, T, tau, memory, c[st.AS], c[st.AF], c[st.MS], c[st.MF], c[st.CA_T], c[st.CM_T]
        )
        on_branch = (
            eq <= xi + ON_BRANCH if heating else eq >= xi - ON_BRANCH
        )  # not held by the ratchet
        eta_T, eta_tau = rates(T, tau, memory, window[0], window[1], coefficient)
        xi_rate = 0.0
        if on_branch and (eta_T != 0.0 or eta_tau != 0.0):
            tau_xi = (closure(xi + XI_STEP, T) - closure(xi - XI_STEP, T)) / (2 * XI_STEP)
            tau_T = (closure(xi, T + T_STEP) - closure(xi, T - T_STEP)) / (2 * T_STEP)
            drive = eta_T + eta_tau * tau_T  # eq 13 with dtau = tau_xi dxi + tau_T dT
            rate = drive * q / (1.0 - eta_tau * tau_xi - drive * model.latent)
            if (rate < 0.0) if heating else (rate > 0.0):  # the ratchet's direction
                xi_rate = rate
        return [q + model.latent * xi_rate, xi_rate]

    return rhs


def _segments(protocol_time: np.ndarray, start: float, end: float) -> np.ndarray:
    """Segment ends: the start, the break points inside (start, end), and the end."""
    inner = protocol_time[(protocol_time > start) & (protocol_time < end)]
    return np.concatenate(([start], inner, [end]))


def integrate_test(
    test: int, model: SpringModel, protocol, *, time: np.ndarray, rtol: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(T, xi, tau or sin alpha) at ``time`` for one test, segment by segment under LSODA."""
    closure = Closure(test, model)
    c = model.constants
    windows = (c[st.AS], c[st.AF], c[st.MS], c[st.MF], c[st.CA_T], c[st.CM_T])
    start = min(0.0, float(time[0]))
    ends = _segments(protocol.time, start, float(time[-1]))
    y = np.array([c[st.AMBIENT], 1.0])
    memory = {True: 1.0, False: 1.0}  # xi_0 of the heating (True) and cooling branches
    T_out, xi_out = np.empty(time.size), np.empty(time.size)
    for t0, t1 in zip(ends[:-1], ends[1:], strict=True):
        current = float(protocol.value_at(0.5 * (t0 + t1)))
        heating = current != 0.0
        inside = (time >= t0) & (time <= t1)
        sample = np.union1d(time[inside], [t1])  # the segment end is always sampled
        kept = np.isin(sample, time[inside])
        sol = solve_ivp(
            _rhs(closure, model, current, memory=memory[heating]),
            (t0, t1),
            y,
            method="LSODA",
            t_eval=sample,
            rtol=rtol,
            atol=[rtol * 1e-2, rtol * 1e-3],
            max_step=MAX_STEP_S,
        )
        if not sol.success:
            raise SimulationError(
                f"bipennate reference: LSODA failed at t = {t0!r} s: {sol.message}"
            )
        T_out[inside], xi_out[inside] = sol.y[0][kept], sol.y[1][kept]
        xi_start, y = y[1], sol.y[:, -1]
        if y[1] != xi_start:  # a transforming segment re-anchors the other branch
            tau = closure(y[1], y[0])
            memory[not heating] = reanchor(heating, y[1], y[0], tau, *windows)
    index = 0 if test == st.BLOCKED else 1  # tau for the blocked test, sin alpha for the free
    third = np.array([closure.solve(x, T)[index] for T, x in zip(T_out, xi_out, strict=True)])
    return T_out, xi_out, third


def simulate_reference(
    params: ParameterSet,
    inputs: Inputs,
    time: np.ndarray,
    *,
    setup: BipennateSetup,
    rtol: float = DEFAULT_RTOL,
) -> Simulation:
    """The outputs of ``BipennateRotary.simulate`` from the LSODA rate form (same channels).

    Only piecewise-constant (``hold``) current protocols: a sampled trace has no segments.
    """
    device = BipennateRotary()
    check_inputs(device.name, device.inputs, inputs)
    protocol = inputs["current"]
    if protocol.interpolation != "hold":
        raise ProtocolError(
            "bipennate reference: input 'current' must be piecewise constant (hold)"
        )
    time = np.asarray(time, dtype=float)
    model = spring_model(params, setup)
    codes = {"blocked": (st.BLOCKED,), "free": (st.FREE,)}.get(setup.test, (st.BLOCKED, st.FREE))
    states = {code: integrate_test(code, model, protocol, time=time, rtol=rtol) for code in codes}
    return assemble(
        device.name,
        setup,
        model,
        time=time,
        blocked=states.get(st.BLOCKED),
        free=states.get(st.FREE),
        info={"method": "LSODA", "rtol": rtol},
    )
