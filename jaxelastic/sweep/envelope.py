"""Flight envelope and the flight conditions of a clearance sweep.

An :class:`Envelope` is the dive boundary: dive equivalent airspeed ``V_D`` (EAS) and dive
Mach number ``M_D`` against altitude; the dive true airspeed at altitude ``h`` is
``V_D(h) = min(V_D,EAS sqrt(rho0 / rho(h)), M_D a(h))``. Along a constant-Mach line the
largest equivalent airspeed inside the envelope is ``min(V_D,EAS, M a0)`` (at the lowest
altitude allowed, where either the EAS limit or sea level is reached).

The built-in fighter's envelope (:data:`FIGHTER_ENVELOPE`): ``V_D = 750 KEAS`` (385.8 m/s EAS),
``M_D = 1.6``, ceiling 15 km. It is the class of a twin-engine combat aircraft with stores
(placards on stores lower it; a clearance then uses the store's placard as ``V_D``).

A :class:`Condition` is one flutter sweep path, parametrised by ``t``, along which the dynamic
pressure increases with ``t``:

* ``"matched"`` (constant Mach ``M``, altitude varying, the matched-point analysis): ``t`` is the
  density ``rho``; speed ``V = M a(T(rho))`` from the ISA density law inverted
  (:func:`~jaxelastic.sweep.atmosphere.temperature_from_density`), so speed, density and Mach
  are consistent at every point. The reference speed is ``V_ref = min(V_D,EAS, M a0)`` (EAS);
  the sweep continues past sea level to ``top`` times it (extrapolated density).
* ``"fixed"`` (constant density and Mach, the classic V-g at one condition): ``t`` is the true
  airspeed, ``rho = rho(h)``; ``V_ref = V_D(h)`` (as EAS), speeds up to ``top`` times it.

The flutter margin of a configuration is ``V_f,EAS / V_ref``; both kinds give the ratio in
equivalent airspeed (at fixed density EAS and TAS ratios are equal). Seed 000 analyses "several
points in the flight envelope"; MIL-A-8870C asks for 15 % margin on EAS (default ``1.15``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Sequence

import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxelastic.sweep import atmosphere as isa
from jaxelastic.system import InputError

KNOT = 1852.0 / 3600.0  # m/s
KINDS = ("matched", "fixed")


@dataclass(frozen=True)
class Envelope:
    """Dive boundary of the flight envelope.

    Attributes:
        dive_eas: dive equivalent airspeed ``V_D`` [m/s EAS].
        dive_mach: dive Mach number ``M_D``.
        ceiling: highest altitude [m] (geopotential).
    """

    dive_eas: float
    dive_mach: float
    ceiling: float

    def dive_speed(self, h: float) -> float:
        """Dive true airspeed ``V_D(h)`` [m/s] at geopotential altitude ``h`` [m]."""
        isa.check_altitude(h)
        rho = float(isa.density(h))
        return min(self.dive_eas * np.sqrt(isa.RHO0 / rho),
                   self.dive_mach * float(isa.speed_of_sound(h)))

    def dive_eas_at_mach(self, mach: float) -> float:
        """Largest equivalent airspeed [m/s] on the constant-Mach line inside the envelope."""
        if mach > self.dive_mach:
            raise InputError(f"mach: {mach} is beyond the dive Mach number {self.dive_mach}")
        return min(self.dive_eas, mach * float(isa.speed_of_sound(0.0)))


FIGHTER_ENVELOPE = Envelope(dive_eas=750.0 * KNOT, dive_mach=1.6, ceiling=15000.0)


@dataclass(frozen=True)
class Condition:
    """One sweep path (see module doc), concrete.

    Attributes:
        kind: ``"matched"`` or ``"fixed"``. mach: Mach number of its GAF database.
        altitude: fixed-density altitude [m] (``"fixed"``; ``nan`` for ``"matched"``).
        t: ``(n_points,)`` increasing path parameter (density or true airspeed).
        v_ref: reference equivalent airspeed of the margin [m/s].
        rho_fixed: the fixed density [kg/m^3] (``"fixed"``), else 0.
    """

    kind: str
    mach: float
    altitude: float
    t: np.ndarray
    v_ref: float
    rho_fixed: float

    @property
    def label(self) -> str:
        if self.kind == "matched":
            return f"M{self.mach:g} matched"
        return f"M{self.mach:g} h={self.altitude:g}m"


def speed_grid(v_ref: float, top: float, n_points: int) -> np.ndarray:
    """The speeds of a path's grid, ``(n_points,)``: from 0.3 V_ref to ``top`` V_ref with
    ``V_ref`` itself a node, so the damping inside the envelope is read at its boundary
    (equivalent airspeeds on a matched-point path, true airspeeds at fixed density: either way
    ``speed_grid(1, top, n_points)`` are the grid points' margins ``V_EAS / V_ref``)."""
    n_in = max(2, int(round(n_points * 0.7 / (top - 0.3))))
    inside = np.linspace(0.3, 1.0, n_in)
    beyond = np.linspace(1.0, top, max(2, n_points - n_in + 1))[1:]
    return v_ref * np.concatenate([inside, beyond])


def condition(kind: str, mach: float, envelope: Envelope = FIGHTER_ENVELOPE,
              altitude: float | None = None, top: float = 1.3, n_points: int = 24) -> Condition:
    """Build and validate a :class:`Condition`.

    Args:
        kind: ``"matched"`` or ``"fixed"``.
        mach: Mach number (of the GAF database used on this path).
        envelope: the dive boundary.
        altitude: for ``"fixed"``, the altitude [m] of the density (default sea level).
        top: the sweep ends at ``top * V_ref`` (must exceed the margin asked for).
        n_points: speeds of the sweep grid (static size of every chunk).
    """
    if kind not in KINDS:
        raise InputError(f"kind: expected one of {', '.join(KINDS)}, got {kind!r}")
    if not (np.isfinite(mach) and 0.0 <= mach < 1.0):
        raise InputError(f"mach: expected a subsonic Mach number in [0, 1), got {mach!r}")
    if not (np.isfinite(top) and top > 1.0):
        raise InputError(f"top: expected a factor above 1 on the reference speed, got {top!r}")
    if int(n_points) != n_points or n_points < 6:
        raise InputError(f"n_points: expected an integer >= 6, got {n_points!r}")
    if kind == "matched":
        if altitude is not None:
            raise InputError("altitude: a matched-point condition sweeps altitude; omit it")
        v_ref = envelope.dive_eas_at_mach(mach)
        eas = speed_grid(v_ref, top, n_points)
        rho = _density_at_eas(mach, eas)
        return Condition(kind, float(mach), float("nan"), rho, v_ref, 0.0)
    h = 0.0 if altitude is None else float(isa.check_altitude(altitude))
    if h > envelope.ceiling:
        raise InputError(f"altitude: {h:g} m is above the ceiling {envelope.ceiling:g} m")
    rho = float(isa.density(h))
    v_ref_tas = envelope.dive_speed(h)
    V = speed_grid(v_ref_tas, top, n_points)
    return Condition(kind, float(mach), h, V, v_ref_tas * np.sqrt(rho / isa.RHO0), rho)


def _density_at_eas(mach: float, eas: np.ndarray) -> np.ndarray:
    """Densities at which the constant-Mach line reaches the equivalent airspeeds ``eas``
    (bisection on all of them at once, to rounding: EAS is monotonic in density)."""
    def f(rho):
        a = np.asarray(isa.speed_of_sound(isa.altitude_from_density(rho)))
        return mach * a * np.sqrt(rho / isa.RHO0) - eas
    eas = np.asarray(eas, dtype=float)
    lo = np.full(eas.shape, float(isa.density(isa.H_MAX)))
    hi = np.full(eas.shape, float(isa.density(isa.H_MIN)))
    if np.any(f(lo) > 0) or np.any(f(hi) < 0):
        raise InputError(f"mach: the constant-Mach line M = {mach:g} does not reach "
                         f"{eas.max():.1f} m/s EAS between {isa.H_MIN:g} and {isa.H_MAX:g} m")
    for _ in range(60):  # 2^-60 of the bracket: below rounding
        mid = 0.5 * (lo + hi)
        below = f(mid) < 0
        lo, hi = np.where(below, mid, lo), np.where(below, hi, mid)
    return 0.5 * (lo + hi)


def path(kind: str, mach: Array, rho_fixed: Array, t: Array) -> tuple[Array, Array]:
    """``(V, rho)`` [m/s, kg/m^3] at path parameter ``t`` (traced; ``kind`` static)."""
    if kind == "matched":
        return mach * jnp.sqrt(isa.GAMMA * isa.R_AIR * isa.temperature_from_density(t)), t
    return t, rho_fixed


def conditions(machs: Sequence[float], kind: str = "matched",
               altitudes: Sequence[float] | None = None, envelope: Envelope = FIGHTER_ENVELOPE,
               top: float = 1.3, n_points: int = 24) -> list[Condition]:
    """Conditions for every Mach (x every altitude for ``"fixed"``)."""
    if kind == "fixed":
        return [condition("fixed", m, envelope, h, top, n_points)
                for m in machs for h in (altitudes or [0.0])]
    if altitudes:
        raise InputError("altitudes: matched-point conditions sweep altitude; omit them")
    return [condition("matched", m, envelope, None, top, n_points) for m in machs]
