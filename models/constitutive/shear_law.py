"""Secant shear constitutive law of an SMA spring wire (seed 001 eq 10).

Seed 001 eq 10, in the secant form of SEED_NOTES B 1.1::

    tau - tau_inst = G(xi) (gamma - gamma_inst) + Omega(xi) (xi - xi_inst)
                     + (Theta / sqrt(3)) (T - T_inst)
    G(xi) = xi G_M + (1 - xi) G_A,    Omega(xi) = -gamma_L G(xi)

with the installed state xi_inst = 1, gamma_inst = gamma_L and tau_inst set by the preload, so
tau - tau_inst = G(xi) (gamma - gamma_L xi) + Theta_tau (T - T_inst). Tensile coefficients
(Theta, CA, CM) become shear ones by the von Mises rule X_tau = X_sigma / sqrt(3).

The scalar functions are compiled with numba so the device stepper can call them from its
compiled loop; they are ordinary functions to Python callers.

References
----------
.. [1] Seed 001 (bipennate SMA-spring rotary actuator), eq 10; SEED_NOTES B 1.1.
"""

from __future__ import annotations

import math

from numba import njit

SQRT3 = math.sqrt(3.0)


@njit(cache=True)
def von_mises_shear(tensile: float) -> float:
    """Shear counterpart X/sqrt(3) of a tensile coefficient (C^tau = C^sigma / sqrt 3)."""
    return tensile / SQRT3


@njit(cache=True)
def shear_modulus(xi: float, Ga: float, Gm: float) -> float:
    """G(xi) = xi G_M + (1 - xi) G_A [Pa], the rule of mixtures of eq 10."""
    return xi * Gm + (1.0 - xi) * Ga


@njit(cache=True)
def shear_stress(
    gamma: float,
    xi: float,
    dT: float,
    tau_inst: float,
    gamma_L: float,
    Ga: float,
    Gm: float,
    Theta: float,
) -> float:
    """Eq 10: shear stress [Pa] at strain ``gamma`` [1], fraction ``xi``, ``dT`` = T - T_inst [K].

    ``Theta`` is the tensile thermoelastic coefficient [Pa/degC]; eq 10 uses Theta/sqrt(3).
    The reference state is xi_inst = 1, gamma_inst = gamma_L.
    """
    g = shear_modulus(xi, Ga, Gm)
    omega = -gamma_L * g  # Omega(xi) = -gamma_L G(xi)
    return tau_inst + g * (gamma - gamma_L) + omega * (xi - 1.0) + von_mises_shear(Theta) * dT


@njit(cache=True)
def shear_strain(
    tau: float,
    xi: float,
    dT: float,
    tau_inst: float,
    gamma_L: float,
    Ga: float,
    Gm: float,
    Theta: float,
) -> float:
    """Eq 10 solved for the strain [1] at shear stress ``tau`` [Pa] (the inverse of shear_stress)."""
    g = shear_modulus(xi, Ga, Gm)
    return gamma_L * xi + (tau - tau_inst - von_mises_shear(Theta) * dT) / g
