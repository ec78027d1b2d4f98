"""The flutter evaluation of store configurations: one pure, vmappable chunk function.

Everything that does not depend on the store loading is formed once per sweep, in a
:class:`SweepModel`: the coupling table of the fictitious-mass aircraft modes with every
(station, store) pair (:func:`~jaxelastic.structure.coupling.coupling_table`), the aircraft
GAF table ``Q_AA(ik)`` per condition, and one minimum-state rational fit of it per condition
(seed 000 Eq. 17), physically weighted by default (:func:`fit_weights`: Karpel's principle
with the aircraft modes' generalized masses and stiffnesses at the path's reference point; the
uniformly weighted fit was 3-12 % off on the low coupled modes at k <= 0.2, the physically
weighted one 0.4-1.4 %, benchmarks/clearance_fit_error.py). With store aerodynamics neglected (seed 000 step 3) the GAF in the coupled
basis of Eq. (8) is ``[[Q_AA, 0], [0, 0]]``: store coordinates move no lifting surface, so
neither the GAF nor its fit depends on store masses or pylon stiffnesses.

Per configuration (an integer catalog index per station):

1. coupled matrices by gathers from the table (Eq. 12) and their ``n`` lowest coupled normal
   modes ``X`` (``X^T M X = I``, ``X^T K X = diag(omega^2)``);
2. the fit projected on them, ``A_i -> X_A^T A_i X_A``, ``D -> X_A^T D``, ``E -> E X_A`` (exact:
   the fit is linear in its matrix coefficients), ``X_A`` the aircraft rows of ``X``;
3. the eigenvalues of the state-space matrix ``A`` of seed 000 Eq. 18
   (:func:`jaxelastic.ase.state_space`, states ``(xi, xi', x_a)``) at every point of the condition's path (:mod:`jaxelastic.sweep.envelope`); the damping of
   the least stable oscillatory root, ``g_max(t) = max 2 Re s / Im s`` over roots with
   ``Im s > 2 pi f_min`` (rigid-body and aerodynamic-lag roots are non-oscillatory or slower);
4. the onset, per branch: the roots followed from grid point to grid point
   (:func:`track_roots`: one-to-one assignment to the branches' linearly extrapolated
   positions), the first grid interval where the damping of ANY branch rises through
   ``DETECTION_TOL`` (:func:`first_rise`), whatever the other branches do there: one may be
   already slightly unstable (a nearly neutral store mode, ``g ~ 1e-5`` from the path's first
   point on), one may restabilise in the same interval. That interval is bisected on the
   branches that rise in it (the first zero of any of them), then refined by Newton's method on the *tabulated* harmonic flutter equation
   ``(-omega^2 I + (1 + i g) diag(omega_j^2) - q(t) X_A^T Q_AA(omega b / V(t)) X_A) x = 0`` in
   ``(t, omega)`` (:func:`~jaxelastic.flutter.newton.null_newton`), so the flutter point is
   that of the tabulated GAF to 1e-12, the same for the p-k, g and k methods (DESIGN.md),
   with the fit used only to find it; a Newton point far from the screen's onset, below the
   path's first point (the trivial root of zero dynamic pressure) or not finite is not
   confirmed: the screen's onset is reported, ``converged`` false;
5. the least damping inside the envelope: the largest ``g_max`` at grid points up to the
   reference speed; and ``unstable_start``: ``g_max >= DETECTION_TOL`` at the path's first
   point (the path never is stable: the status "unstable at start",
   :func:`jaxelastic.sweep.clearance.status`; without a later onset its margin is that of
   the first point, not of the path's end). With the state-space method ``g_max`` at each
   grid point is confirmed on the *tabulated* GAF (:func:`tabulated_damping`: the least
   stable root refined by Newton on the g-method's equation), as the onset is in step 4.

Roots judged (:func:`judged_damping`): oscillatory, above ``f_min``, and inside the GAF
table's frequency range at the point's airspeed, ``Im s <= k_max V / b_ref``. Read from the
fit at 32 coupled modes (96 + 12), the roots beyond it (coupled modes up to 250 Hz against
46-62 Hz covered on the default paths) made 177 of the 1,792 configurations of the default
job "unstable at start" (the clean aircraft among them, 254 Hz at ``g = +4.6e-5``) and 724
damped above zero in the envelope; judged and confirmed on the table, 1 (a store mode that
moves no lifting surface, at ``g ~ 1e-5``) and 31 above ``DETECTION_TOL`` (docs/clearance.md,
"Mode count").

Until the per-branch rule the onset was the first rise of ``g_max`` itself through the
tolerance, which a root already above it at the first point hides for the whole path: on
``S1=tank_full,S2=tank_half,S3=tank_full,S4=heavy_missile`` at Mach 0.9 (default job) a store
mode at ``g = 1.9e-5`` there, ``1e-4`` through the envelope, hid a 4.19 Hz onset at 1.098
``V_ref`` ("not found, margin 1.30" before). The number of roots with ``g >= tol`` is
identity-free, but it misses an onset in an interval where another branch restabilises; the
one-to-one matching sees every increase of that count as a branch's rise, and the
extrapolation keeps two branches that cross in frequency apart.

Method of step 3 (:data:`METHODS`, ``SweepModel.method``): the roots on the path grid come from

* ``"state-space"``: the eigenvalues of ``A(t)`` above (one fit per condition), the onset
  interval bisected :data:`BISECTIONS` times on the fit's roots;
* ``"pk"`` or ``"g"``: the tabulated GAF itself, no fit. At fixed density (``"fixed"``
  paths) the roots are those of :func:`jaxelastic.flutter.solve` of the coupled system over the
  path's speeds (p-k continuation, g-method sweep). On matched-point paths density changes
  from point to point and the speed stays constant in the isothermal layer above 11 km, so
  no fixed-density speed sweep covers the path: the roots are computed point by point from
  the method's flutter matrix (:mod:`jaxelastic.flutter.matrix`) at that point's
  ``(V, rho)``: for ``"pk"`` the classical p-k iteration from every in-vacuo mode
  (:func:`jaxelastic.flutter.pk.initial_roots`, k iterated to consistency, polished by
  Newton), two modes that picked the same root separated (:func:`pk_roots_at`), for ``"g"`` the g-method's reduced-frequency sweep
  (:func:`jaxelastic.flutter.g.roots_at_speed`). The onset interval is not bisected (each
  bisection would be a full solve): Newton starts from the zero of a rising branch's damping
  interpolated linearly between the two grid points (of several, the first), at that branch's
  frequency and eigenvector at the upper point.

Steps 4-5 (refinement on the tabulated harmonic equation, acceptance window, outputs) are the
same code for all three, so a confirmed onset is the same flutter point whichever method found
it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace
from functools import partial
from typing import Any, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array
from jax import lax

from jaxelastic.ase import state_space
from jaxelastic.flutter.crossing import DETECTION_TOL
from jaxelastic.flutter.g import roots_at_speed
from jaxelastic.flutter.matrix import harmonic_matrix, method_matrix
from jaxelastic.flutter.newton import null_newton
from jaxelastic.flutter.pk import separate_duplicates, initial_roots
from jaxelastic.flutter.result import G_REAL
from jaxelastic.flutter.solve import STATE_SPACE, solve
from jaxelastic.flutter.tracking import frequency_scale, in_vacuo_modes, normalise_modes
from jaxelastic.rfa import RationalFit, minimum_state
from jaxelastic.rfa.weights import physical_weight_array
from jaxelastic.structure.coupling import (AircraftModes, CouplingTable, StoreCatalog,
                                           couple_table, coupled_modes, coupling_table)
from jaxelastic.sweep.atmosphere import RHO0
from jaxelastic.sweep.envelope import Condition, path
from jaxelastic.system import AeroelasticSystem, InputError
from jaxelastic.tabulated import CubicSpline, cubic_spline

# Halvings of the onset interval before Newton: 2^-10 of a grid step. Each is one eigenvalue
# decomposition of the state matrix per configuration and condition, and Newton on the
# tabulated equation refines the point to 1e-12 whatever the start's last digits: 30 took
# 1.5 times the chunk's CPU of 10 at 32 modes, for the same confirmed onsets.
BISECTIONS = 10
NEWTON_WINDOW = 4  # grid intervals a refined onset may lie from the fit's
QUANTITIES = ("found", "converged", "speed", "eas", "density", "frequency_hz", "k",
              "margin", "g_envelope", "unstable_start")
METHODS = (STATE_SPACE, "g", "pk")  # the flutter method of the sweep and of the repeat
DEFAULT_METHOD = STATE_SPACE
FIT_WEIGHTS = ("physical", "uniform")  # least-squares weights of the minimum-state fits
DEFAULT_FIT_WEIGHTS = "physical"


def check_method(method: str, field: str = "method") -> str:
    """``method`` if it is one of :data:`METHODS`, else :class:`InputError` naming ``field``."""
    if method not in METHODS:
        raise InputError(f"{field}: expected one of {', '.join(METHODS)}, got {method!r}")
    return method


def check_structural_damping(g: float, field: str = "g_struct") -> float:
    """``g`` if it is a hysteretic damping coefficient ``0 <= g < 1``, else
    :class:`InputError` naming ``field``."""
    if not 0 <= g < 1:   # NaN fails it too
        raise InputError(f"{field}: expected a structural damping 0 <= g < 1, got {g!r}")
    return g


def check_fit_weights(weights: str, field: str = "fit_weights") -> str:
    """``weights`` if it is one of :data:`FIT_WEIGHTS`, else :class:`InputError` naming
    ``field``."""
    if weights not in FIT_WEIGHTS:
        raise InputError(f"{field}: expected one of {', '.join(FIT_WEIGHTS)}, got {weights!r}")
    return weights


def reference_point(kind: str, t: np.ndarray, mach: float, rho_fixed: float,
                    v_ref: float) -> tuple[float, float]:
    """``(V, q)`` [m/s, Pa]: true airspeed and dynamic pressure at the node of the path grid
    ``t`` whose equivalent airspeed is the reference ``v_ref`` (the envelope's boundary, a node
    of every path, :mod:`jaxelastic.sweep.envelope`), the nominal condition of the physical
    fit weights (:func:`fit_weights`)."""
    V, rho = path(kind, jnp.asarray(mach), jnp.asarray(rho_fixed), jnp.asarray(t))
    V, rho = np.asarray(V), np.asarray(rho)
    j = int(np.argmin(np.abs(V * np.sqrt(rho / RHO0) - v_ref)))
    return float(V[j]), float(0.5 * rho[j] * V[j] ** 2)


def fit_weights(k: np.ndarray, mass: Array, stiffness: Array, V: float, q: float,
                b_ref: float, weights: str = DEFAULT_FIT_WEIGHTS):
    """The ``weights=`` of a sweep's minimum-state fit of a GAF table in modes of generalized
    mass ``mass`` and stiffness ``stiffness`` (``(n,)`` diagonals, or ``(n, n)`` matrices whose
    diagonals are used).

    ``"physical"``: Karpel's principle as :func:`jaxelastic.rfa.physical_weights` implements
    it, ``W_ijl = q / sqrt(S_i(omega_l) S_j(omega_l))``, ``S_i = max(K_ii, omega_l^2 M_ii)``,
    ``omega_l = k_l V / b_ref``, at the nominal ``(V, q)`` of :func:`reference_point`: each
    term's error judged against the modal stiffness and inertia forces it competes with. For
    the sweep's fit of the aircraft table the modes are the fictitious-mass aircraft modes
    (``M_iiA`` with the fictitious masses, the stand-in for the store masses the coupled modes
    carry; ``K_ii = Omega_A M_iiA``, seed 000 Eqs. 2-3), so the low aircraft modes, from which
    the low coupled modes that carry store flutter are formed, dominate the fit instead of the
    largest terms (rigid-body and high modes' ``k^2`` terms) as with ``"uniform"`` (``W = 1``).
    For the repeat's fit of a case's own table they are the coupled modes (``M = I``,
    ``K = diag(omega^2)``). ``q`` is a common factor and does not change the fit.
    """
    if check_fit_weights(weights) == "uniform":
        return "uniform"
    m = jnp.asarray(mass)
    s = jnp.asarray(stiffness)
    m, s = (jnp.diagonal(m) if m.ndim == 2 else m), (jnp.diagonal(s) if s.ndim == 2 else s)
    return np.asarray(physical_weight_array(np.asarray(k, dtype=float), m, s, q, V, b_ref))


@partial(jax.tree_util.register_dataclass,
         data_fields=["table", "k", "Q", "Q_second", "fit", "t", "mach", "rho_fixed", "v_ref", "b_ref",
                      "f_min", "g_struct"],
         meta_fields=["kind", "n_modes", "method", "fit_weights"])
@dataclass(frozen=True)
class SweepModel:
    """Everything a chunk of configurations needs, shared by all (a pytree).

    Attributes:
        table: :class:`~jaxelastic.structure.coupling.CouplingTable`.
        k: ``(n_k,)`` reduced frequencies of the GAF tables.
        Q: ``(n_c, n_k, n_A, n_A)`` aircraft GAF per condition.
        Q_second: ``(n_c, n_k, n_A, n_A)`` the second ``k``-derivatives of the not-a-knot
            spline of each ``Q`` at its knots (:func:`~jaxelastic.tabulated.cubic_spline`,
            linear in the table, so ``X_A^T Q'' X_A`` are those of the projected table: a
            configuration's spline is a projection, not a solve, :func:`project_on_modes`).
        fit: the minimum-state :class:`~jaxelastic.rfa.RationalFit` of each condition's
            table, stacked along a leading axis ``n_c`` (``None`` unless ``method`` is
            ``"state-space"``: the other methods use the table itself).
        t: ``(n_c, n_points)`` path grid; mach, rho_fixed, v_ref: ``(n_c,)`` (see
            :class:`~jaxelastic.sweep.envelope.Condition`).
        b_ref: reference semichord [m]. f_min: lowest frequency of a flutter root [Hz].
        g_struct: modal structural damping of the coupled modes (hysteretic, 0 for none).
        kind: ``"matched"`` or ``"fixed"`` for every condition (static).
        n_modes: coupled normal modes retained (static).
        method: flutter method of the sweep, one of :data:`METHODS` (static).
        fit_weights: least-squares weights of the minimum-state fits, one of
            :data:`FIT_WEIGHTS` (static; :func:`fit_weights`).
    """

    table: CouplingTable
    k: Array
    Q: Array
    Q_second: Array
    fit: RationalFit | None
    t: Array
    mach: Array
    rho_fixed: Array
    v_ref: Array
    b_ref: Array
    f_min: Array
    g_struct: Array
    kind: str
    n_modes: int
    method: str = DEFAULT_METHOD
    fit_weights: str = DEFAULT_FIT_WEIGHTS

    @property
    def n_conditions(self) -> int:
        return self.t.shape[0]

    @property
    def n_points(self) -> int:
        return self.t.shape[1]


def sweep_model(aircraft: AircraftModes, catalog: StoreCatalog, k: np.ndarray,
                Q: Sequence[np.ndarray], b_ref: float, conditions: Sequence[Condition],
                n_modes: int = 16, n_states: int = 8, f_min: float = 1.0,
                g_struct: float = 0.0, rfa_iterations: int = 1000,
                method: str = DEFAULT_METHOD,
                weights: str = DEFAULT_FIT_WEIGHTS) -> SweepModel:
    """Validate the databases and form the :class:`SweepModel` (GAF fits once, here).

    Args:
        aircraft: fictitious-mass aircraft modes (seed 000 step 1).
        catalog: padded store catalog (step 2).
        k: ``(n_k,)`` reduced frequencies ``omega b_ref / V``.
        Q: per condition, the ``(n_k, n_A, n_A)`` GAF of the aircraft modes at its Mach.
        b_ref: reference semichord [m].
        conditions: the sweep paths, all of one kind.
        n_modes: coupled normal modes in the flutter solution (static).
        n_states: aerodynamic states of each minimum-state fit.
        f_min: roots below this frequency [Hz] are not flutter (rigid-body motion).
        g_struct: modal structural damping of every coupled mode (``K (1 + i g)``).
        rfa_iterations: cap on the alternating iterations of each fit.
        method: flutter method of the sweep (:data:`METHODS`, module doc); the fits are
            formed only for ``"state-space"``.
        weights: least-squares weights of the fits (:func:`fit_weights`; default
            ``"physical"``: the aircraft modes' generalized masses and stiffnesses at each
            condition's reference point, :func:`reference_point`).

    Raises:
        InputError: mismatched shapes, mixed condition kinds, ``n_modes`` out of range, an
            unknown ``method`` or ``weights``, or a GAF fit that did not converge to a finite
            result.
    """
    check_method(method)
    check_fit_weights(weights, "weights")
    if not conditions:
        raise InputError("conditions: expected at least one flight condition")
    kinds = {c.kind for c in conditions}
    if len(kinds) != 1:
        raise InputError(f"conditions: expected one kind per sweep, got {sorted(kinds)}")
    if len(Q) != len(conditions):
        raise InputError(f"Q: expected one GAF table per condition ({len(conditions)}), "
                         f"got {len(Q)}")
    n_A = aircraft.n_modes
    k = np.asarray(k, dtype=float)
    for j, q in enumerate(Q):
        if np.shape(q) != (k.size, n_A, n_A) or not np.all(np.isfinite(q)):
            raise InputError(f"Q[{j}]: expected a finite ({k.size}, {n_A}, {n_A}) table")
    if not 1 <= n_modes <= n_A:
        raise InputError(f"n_modes: expected 1..{n_A}, got {n_modes}")
    if not f_min >= 0:
        raise InputError(f"f_min: expected a frequency >= 0 Hz, got {f_min!r}")
    check_structural_damping(g_struct)
    table = coupling_table(aircraft, catalog)
    fits = []
    for j, q in enumerate(Q if method == STATE_SPACE else []):
        c = conditions[j]
        V, q_dyn = reference_point(c.kind, c.t, c.mach, c.rho_fixed, c.v_ref)
        W = fit_weights(k, aircraft.modes.mass, aircraft.modes.stiffness, V, q_dyn, b_ref,
                        weights)
        fit = minimum_state(k, np.asarray(q), n_states, b_ref, weights=W,
                            max_iter=rfa_iterations)
        if not bool(fit.converged) and not np.isfinite(float(fit.error)):
            raise InputError(f"Q[{j}]: the minimum-state fit failed (error {float(fit.error)})")
        fits.append(fit)
    Q = jnp.asarray(np.stack([np.asarray(q) for q in Q]), complex)
    return SweepModel(
        table, jnp.asarray(k), Q, jnp.stack([cubic_spline(k, q).second for q in Q]),
        jax.tree.map(lambda *a: jnp.stack(a), *fits) if fits else None,
        jnp.asarray(np.stack([c.t for c in conditions])),
        jnp.asarray([c.mach for c in conditions]), jnp.asarray([c.rho_fixed for c in conditions]),
        jnp.asarray([c.v_ref for c in conditions]), jnp.asarray(float(b_ref)),
        jnp.asarray(float(f_min)), jnp.asarray(float(g_struct)), kinds.pop(), int(n_modes),
        method, weights)


def judged_damping(s: Array, f_min: Array, omega_max: Array) -> Array:
    """``g = 2 Re s / Im s`` of the roots ``s`` (any shape) the clearance judges, ``-G_REAL``
    for the others: oscillatory roots with ``2 pi f_min < Im s <= omega_max``.

    ``omega_max = k_max V / b_ref`` is the highest frequency the GAF table covers at the
    airspeed ``V`` of the roots (``k_max`` its last reduced frequency). Beyond it a root's
    damping is the rational fit's extrapolation (or, for the p-k and g methods, the spline's):
    with the fighter's table (``k <= 2``, 46-62 Hz on the default paths) the 32-mode basis has
    coupled modes up to 250 Hz (``k`` up to 11), and the projected fit gave them damping up to
    ``+1e-2`` at the path's first point, the clean aircraft among them
    (docs/clearance.md, "Mode count"). They are not judged: their aerodynamics are not known.
    """
    w = jnp.imag(s)
    judged = (w > 2 * jnp.pi * f_min) & (w <= omega_max)
    return jnp.where(judged, 2 * jnp.real(s) / jnp.where(judged, w, 1.0), -G_REAL)


def track_roots(s: Array) -> Array:
    """``(n_points, m)`` int: the permutation of each grid point's roots ``s (n_points, m)``
    (complex, in any order) that follows the branches along the path, so that
    ``take_along_axis(s, perm, axis=1)[:, b]`` is one branch.

    At point ``p`` the roots are assigned to the branches' predicted positions, the linear
    extrapolation ``2 s_b(p-1) - s_b(p-2)`` (``s_b(0)`` at ``p = 1``), greedily by distance
    in the complex plane: the closest (prediction, root) pair first, then the closest among
    the rest, ``m`` times (``O(m^3)`` per point, no Python loop: ``lax.scan`` over the points,
    ``lax.fori_loop`` over the pairs). The extrapolation follows two branches that cross in
    frequency between grid points (nearest-root matching without it swaps them when their
    dampings are close, making a branch that was already unstable look newly unstable); the
    assignment is one-to-one, so an increase in the number of roots with ``g >= tol``
    always shows as a branch rising through ``tol``. The roots' order at the first point is
    kept.
    """
    m = s.shape[1]

    def assign(pred, cand):
        D = jnp.abs(pred[:, None] - cand[None, :])

        def pick(_, c):
            D, perm = c
            r, q = jnp.unravel_index(jnp.argmin(D), D.shape)
            return D.at[r, :].set(jnp.inf).at[:, q].set(jnp.inf), perm.at[r].set(q)

        return lax.fori_loop(0, m, pick, (D, jnp.zeros(m, dtype=int)))[1]

    def step(carry, cand):
        prev, prev2, first = carry
        pred = jnp.where(first, prev, 2 * prev - prev2)
        perm = assign(pred, cand)
        cur = cand[perm]
        return (cur, prev, jnp.array(False)), perm

    _, perms = lax.scan(step, (s[0], s[0], jnp.array(True)), s[1:])
    return jnp.concatenate([jnp.arange(m)[None, :], perms])


def first_rise(g: Array, tol: float, entered: Array | None = None) -> tuple[Array, Array, Array]:
    """``(i, rising, found)``: the first grid interval ``[i, i + 1]`` in which the damping of
    a branch, ``g (n_points, m)`` (columns followed by :func:`track_roots`), rises through
    ``tol`` (``g[i, b] < tol <= g[i + 1, b]``), the ``(m,)`` mask of the branches that do
    there, and whether there is one (else ``i = 0``). Identity of a branch matters only
    inside the interval: any other branch may already be unstable, or restabilise in the same
    interval. Which rising branch is the onset is left to the caller (the state-space method
    bisects on all of them).

    ``entered`` ``(n_points - 1, m)``: where True the branch only comes into judgement at
    ``i + 1`` (beyond the GAF table at ``i``, :func:`judged_damping`); that is no rise: on a
    matched-point path the table's top frequency ``k_max V / b_ref`` grows with the
    temperature, and a 55 Hz root of the 32-mode fit, slightly positive where first judged,
    was taken for an onset ahead of a 4.6 Hz one (unconfirmed, margin 0.71 against 1.138)."""
    rise = (g[:-1] < tol) & (g[1:] >= tol)
    if entered is not None:
        rise = rise & ~entered
    any_rise = jnp.any(rise, axis=1)
    i = jnp.argmax(any_rise)
    return i, rise[i], jnp.any(any_rise)


def project_on_modes(XA: Array, Q: Array, fit: RationalFit | None) -> tuple[Array, RationalFit | None]:
    """The aircraft GAF ``Q (n_k, n_A, n_A)`` and its fit projected on coupled modes whose
    aircraft rows are ``XA (n_A, n)``: ``X_A^T Q X_A``, ``A_i -> X_A^T A_i X_A``,
    ``D -> X_A^T D``, ``E -> E X_A`` (step 2 of the module docstring; ``fit`` may be None)."""
    proj = lambda A: XA.T @ A @ XA  # noqa: E731
    fit_r = None if fit is None else replace(
        fit, A0=proj(fit.A0), A1=proj(fit.A1), A2=proj(fit.A2), D=XA.T @ fit.D, E=fit.E @ XA)
    return project_table(XA, Q), fit_r


def project_table(XA: Array, T: Array) -> Array:
    """``X_A^T T_k X_A`` of every ``T_k`` of a table ``T (n_k, n_A, n_A)``."""
    return jnp.einsum("ai,kab,bj->kij", XA, T, XA)


def evaluate_configuration(model: SweepModel, indices: Array) -> dict[str, Array]:
    """Flutter results of one configuration at every condition (module doc).

    Args:
        model: :class:`SweepModel`.
        indices: ``(n_stations,)`` int, catalog index per station.

    Returns:
        dict of ``(n_c,)`` arrays: ``found`` (a branch's damping rises through
        ``DETECTION_TOL`` below the path's end, module doc step 4), ``converged``
        (the Newton refinement met 1e-12), ``speed`` [m/s TAS], ``eas`` [m/s],
        ``density`` [kg/m^3], ``frequency_hz``, ``k``, ``margin`` (``eas / v_ref``; the path's
        end over ``v_ref`` when not found), ``g_envelope`` (least damping inside the
        envelope), ``unstable_start`` (a root with ``g >= DETECTION_TOL`` at the path's first
        point; then, when not found, ``margin`` is the first point's ``eas / v_ref``); and
        ``(n_c, n_points, n)`` ``g_curve``, ``f_curve`` [Hz]: the ``n`` highest-frequency
        oscillatory roots at every grid point, by frequency.
    """
    cs = couple_table(model.table, indices)
    cm = coupled_modes(cs, model.n_modes)
    XA = cm.vectors[:cs.n_aircraft]

    def one(Q, Q_second, fit, t_grid, mach, rho_f, v_ref):
        Qr, fit_r = project_on_modes(XA, Q, fit)
        # The spline projected, not refitted: no LAPACK call beside the onset search
        # (the spline's solve, independent of it, deadlocked jaxlib 0.10.2: serial).
        spline = CubicSpline(model.k, Qr, project_table(XA, Q_second))
        return evaluate_condition(model, cm.omega2, Qr, fit_r, t_grid, mach, rho_f, v_ref,
                                  model.method, spline)

    fit = model.fit if model.method == STATE_SPACE else None
    return jax.vmap(one)(model.Q, model.Q_second, fit, model.t, model.mach, model.rho_fixed,
                         model.v_ref)


def evaluate_condition(model: SweepModel, omega2: Array, Qr: Array, fit_r: RationalFit | None,
                       t_grid: Array, mach: Array, rho_f: Array, v_ref: Array,
                       method: str = STATE_SPACE,
                       spline: CubicSpline | None = None) -> dict[str, Array]:
    """Steps 3-5 of the module doc for mass-normalised modes on one condition's path.

    Args:
        model: the sweep's settings (kind, ``b_ref``, ``k``, ``f_min``, ``g_struct``).
        omega2: ``(n,)`` modal stiffnesses (``M = I``). Qr: ``(n_k, n, n)`` their GAF table.
        fit_r: the rational fit of ``Qr`` (``"state-space"`` only; ignored otherwise).
        t_grid: ``(n_points,)`` path grid.
        mach, rho_f, v_ref: the condition's Mach number, fixed density, reference EAS.
        method: one of :data:`METHODS` (static; module doc).
        spline: the not-a-knot spline of ``Qr`` in ``k`` (default: fitted here).

    Returns:
        the per-condition entries of :func:`evaluate_configuration` (scalars and curves).
    """
    n = omega2.shape[0]
    system = AeroelasticSystem(M=jnp.eye(n), K=jnp.diag(omega2), B=jnp.zeros((n, n)),
                               k=model.k, Q=Qr, b_ref=model.b_ref, rho=rho_f,
                               g_struct=jnp.full(n, model.g_struct))
    spline = cubic_spline(model.k, Qr) if spline is None else spline
    if method == STATE_SPACE:
        def roots(t, vectors=False):
            V, rho = path(model.kind, mach, rho_f, t)
            A = state_space(system.replace(rho=rho), fit_r, V).A
            if vectors:
                return jnp.linalg.eig(A)
            return jnp.linalg.eigvals(A)

        s_grid = jax.vmap(roots)(t_grid)                       # (n_pts, 2 n + n_a)
    else:
        s_grid, x_grid = _path_roots(model, system, spline, method, t_grid, mach, rho_f)
    V_grid, rho_grid = jax.vmap(lambda t: path(model.kind, mach, rho_f, t))(t_grid)
    top_omega = lambda V: model.k[-1] * V / model.b_ref  # noqa: E731  (the table's end)
    g_all = judged_damping(s_grid, model.f_min, top_omega(V_grid)[:, None])
    order = jnp.argsort(-jnp.imag(s_grid), axis=1)[:, :n]
    s_top = jnp.take_along_axis(s_grid, order, axis=1)[:, ::-1]
    g_curve = jnp.take_along_axis(g_all, order, axis=1)[:, ::-1]
    f_curve = jnp.imag(s_top) / (2 * jnp.pi)
    eas_grid = V_grid * jnp.sqrt(rho_grid / RHO0)
    inside = eas_grid <= v_ref * (1 + 1e-12)

    # Step 4, per branch: the roots matched from point to point (track_roots), the onset the
    # first interval where any branch's damping rises through DETECTION_TOL, whatever the
    # others do (one already slightly positive, one restabilising in the same interval).
    # Only the upper half plane is followed: its roots are at most n + ceil(n_a / 2) (n modes,
    # n_a aerodynamic lags, whose roots may pair up), and the matching is O(m^3) per point.
    m = min(s_grid.shape[1], n + (max(s_grid.shape[1] - 2 * n, 0) + 1) // 2)
    upper = jnp.argsort(-jnp.imag(s_grid), axis=1)[:, :m]
    perm = jnp.take_along_axis(upper, track_roots(jnp.take_along_axis(s_grid, upper, axis=1)),
                               axis=1)
    s_tr = jnp.take_along_axis(s_grid, perm, axis=1)
    g_tr = jnp.take_along_axis(g_all, perm, axis=1)
    beyond = jnp.imag(s_tr) > top_omega(V_grid)[:, None]
    i, rising, found = first_rise(g_tr, DETECTION_TOL, beyond[:-1] & ~beyond[1:])
    g_lo, g_hi = g_tr[i], g_tr[i + 1]
    if method == STATE_SPACE:
        # Bisection on the branches that rise in the interval (each followed to the root
        # nearest its interpolated position): the first zero of any of them. Which one
        # rises first is not told by linear interpolation of two grid values: two 5.15 and
        # 5.25 Hz branches of S1=tank_half,S2=tank_full,S3=heavy_missile,S4=- (Mach 0.9)
        # rise in one interval with interpolated crossings 0.705 and 0.707 of it, and the
        # 5.15 Hz one, curving, crosses at 0.13.
        def bisect(_, ends):
            lo, hi, s_lo, s_hi = ends
            mid = 0.5 * (lo + hi)
            w = roots(mid)
            omega_max = top_omega(path(model.kind, mach, rho_f, mid)[0])
            near = jnp.argmin(jnp.abs(w[None, :] - 0.5 * (s_lo + s_hi)[:, None]), axis=1)
            s_mid = w[near]                                  # each branch at mid
            up = jnp.any(rising & (judged_damping(s_mid, model.f_min, omega_max) >= 0.0))
            return (jnp.where(up, lo, mid), jnp.where(up, mid, hi),
                    jnp.where(up, s_lo, s_mid), jnp.where(up, s_mid, s_hi))

        _, t0, _, s_end = lax.fori_loop(0, BISECTIONS, bisect,
                                        (t_grid[i], t_grid[i + 1], s_tr[i], s_tr[i + 1]))
        V0 = path(model.kind, mach, rho_f, t0)[0]
        g_end = judged_damping(s_end, model.f_min, top_omega(V0))
        b = jnp.argmax(jnp.where(rising, g_end, -jnp.inf))
        w, vec = roots(t0, vectors=True)
        j = jnp.argmin(jnp.abs(w - s_end[b]))
        x0, omega0 = vec[:n, j], jnp.imag(w[j])
    else:
        # No bisection (each point a full solve): the rising branch whose damping's zero,
        # interpolated linearly, comes first.
        frac = jnp.clip(-g_lo / jnp.where(g_hi > g_lo, g_hi - g_lo, 1.0), 0.0, 1.0)
        b = jnp.argmin(jnp.where(rising, frac, jnp.inf))
        x0, omega0 = x_grid[i + 1, perm[i + 1, b]], jnp.imag(s_tr[i + 1, b])
        t0 = t_grid[i] + frac[b] * (t_grid[i + 1] - t_grid[i])

    def harmonic(y):
        V, rho = path(model.kind, mach, rho_f, y[0])
        return harmonic_matrix(system.replace(rho=rho), spline, V, y[1])

    c = x0 / jnp.linalg.norm(x0)
    y, _, ok = null_newton(harmonic, jnp.array([t0, omega0]), c, c,
                           jnp.array([t0, omega0]), max_step=0.25)
    # The onset search finds the onset to its accuracy (the fit's: a few per cent in the
    # projected GAF of the low coupled modes); a Newton point further than NEWTON_WINDOW grid
    # intervals or 25 % in frequency from it is another root of the harmonic equation. So is
    # one below the path's first point: at zero dynamic pressure (t = 0 on either kind of
    # path) the equation is ``(-omega^2 I + (1 + i g) diag(omega_j^2)) x = 0``, solved by
    # every in-vacuo mode when g = 0, and a nearly neutral mode whose onset the screen puts in
    # the first interval (a store mode with g_max ~ 1e-6) drew Newton there: a "confirmed"
    # onset at density 0 (margin 0, or NaN from sqrt of a density of -2e-38), that the
    # screen, with g_max < DETECTION_TOL at the first point, contradicts. Such a point is
    # not confirmed (the fit's onset is reported, flagged), nor is a non-finite one.
    span = t_grid[i + 1] - t_grid[i]
    near = ((jnp.abs(y[0] - t0) <= NEWTON_WINDOW * span) & (y[0] >= t_grid[0])
            & (jnp.abs(y[1] - omega0) <= 0.25 * omega0) & (y[1] > 0)
            & jnp.all(jnp.isfinite(y)))
    ok = ok & near & found
    # Step 5: the least stable judged root at each grid point, the fit's value confirmed on
    # the tabulated GAF (tabulated_damping) as step 4 confirms the onset; after the onset
    # search (serial), not beside it.
    if method == STATE_SPACE:
        y, s_grid, g_all = serial(y, s_grid, g_all)
        G = jax.vmap(lambda t, V, s, g: tabulated_damping(
            model, system, spline, path(model.kind, mach, rho_f, t)[1], V, s, g))(
                t_grid, V_grid, s_grid, g_all)
    else:
        G = jnp.max(g_all, axis=1)
    g_env = jnp.max(jnp.where(inside, G, -G_REAL))
    unstable_start = G[0] >= DETECTION_TOL
    t_f = jnp.where(ok, y[0], t0)
    omega_f = jnp.where(ok, y[1], omega0)
    V_f, rho_ff = path(model.kind, mach, rho_f, t_f)
    eas_f = V_f * jnp.sqrt(rho_ff / RHO0)
    # No onset: the path's end, unless the path starts unstable: then flutter lies at or
    # below its first point, and that point's margin is the one known (status "unstable at
    # start", not cleared).
    end = jnp.where(unstable_start, eas_grid[0], eas_grid[-1]) / v_ref
    return dict(found=found, converged=ok | ~found,
                speed=jnp.where(found, V_f, 0.0), eas=jnp.where(found, eas_f, 0.0),
                density=jnp.where(found, rho_ff, 0.0),
                frequency_hz=jnp.where(found, omega_f / (2 * jnp.pi), 0.0),
                k=jnp.where(found, omega_f * model.b_ref / V_f, 0.0),
                margin=jnp.where(found, eas_f / v_ref, end), g_envelope=g_env,
                unstable_start=unstable_start, g_curve=g_curve, f_curve=f_curve)


def serial(first: Any, *then: Any) -> tuple:
    """``(first, *then)`` unchanged in value, ``then`` made to depend on ``first``, so that the
    computations using ``then`` start after ``first`` is computed.

    Why: jaxlib 0.10.2's CPU LAPACK kernels split a batched call (Cholesky ``potrf``,
    triangular solve ``trsm``, LU ``getrf``, ...) into tasks on XLA's intra-op thread pool
    and block their pool thread until the tasks are done (``ParallelBatchMap``); XLA runs
    independent operations concurrently on the same pool, so as many independent batched
    LAPACK calls as the pool has threads (two on a 2-core machine) wait for tasks no free
    thread can run: a deadlock (gdb stacks, docs/clearance-optimisation.md, "The hang").
    Sequenced, one batched LAPACK call is in flight at a time.

    The dependence is a data dependence: each array leaf of ``then`` gets ``0 * f`` added,
    ``f`` an element of ``first`` (0 where not finite) behind an optimization barrier (so it
    is not folded away).
    An optimization barrier alone orders XLA's passes, not its CPU runtime, which starts an
    operation as soon as the buffers it reads are written: with a barrier only, the
    chunk function's tabulated damping check (:func:`tabulated_damping`) still ran beside the
    onset search, and the 32-mode default job froze with ``ztrsm`` and ``dgetrf`` calls
    waiting on each other (gdb)."""
    f = jnp.real(lax.optimization_barrier(jnp.ravel(jax.tree.leaves(first)[0])[0]))
    token = jnp.where(jnp.isfinite(f), f, 0) * 0  # 0 even for a non-finite f
    then = jax.tree.map(
        lambda x: x + token.astype(x.dtype) if jnp.issubdtype(x.dtype, jnp.inexact) else x,
        then)
    return (first,) + tuple(then)


def tabulated_damping(model: SweepModel, system: AeroelasticSystem, spline, rho: Array,
                      V: Array, s: Array, g: Array) -> Array:
    """The largest judged damping at one path point, its fit value confirmed on the table.

    ``s`` ``(N,)`` are the state-space roots at airspeed ``V`` and density ``rho``, ``g`` their
    :func:`judged_damping`. The root of largest ``g`` starts Newton's method
    (:func:`~jaxelastic.flutter.newton.null_newton`, start vector by two steps of inverse
    iteration) on the g-method's flutter equation of the *tabulated* GAF,
    ``(s^2 I + (1 + i g_s) diag(omega_j^2) - q (Q(ik) + Re(p) dQ/d(ik))) x = 0``,
    ``p = s b_ref / V`` (Chen 2000; :func:`jaxelastic.flutter.matrix.method_matrix`): the
    first-order continuation of the table off the imaginary axis, to which the fit's roots
    are consistent to first order in ``Re p``, and which is exact where the damping changes
    sign. Its root, when Newton converges to a judged root within 25 % of the fit's in
    frequency, replaces the fit's value; otherwise the fit's is kept (the check can clear a
    fit's artifact, never hide a root it cannot confirm). The result is the larger of that
    and the next root's fit damping: an artifact of the fit is removed only from the root
    it was on.

    Returns ``-G_REAL`` when no root is judged.
    """
    top = jnp.argmax(g)
    second = jnp.max(g.at[top].set(-G_REAL))
    sys_p = system.replace(rho=rho)

    def matrix(y):
        return method_matrix("g", sys_p, spline, V, y[0], y[1])[0]

    y0 = jnp.array([jnp.real(s[top]), jnp.imag(s[top])])
    # Inverse iteration at a point just off the fit's root: D(y0) itself is singular when
    # the fit is exact for the table.
    D0 = matrix(y0 * (1 + 1e-9))
    x = jnp.ones(system.n_modes, complex)
    for _ in range(2):
        x = jnp.linalg.solve(D0, x)
        x = x / jnp.linalg.norm(x)
    x = jnp.where(jnp.all(jnp.isfinite(x)), x, jnp.ones_like(x))
    scale = jnp.abs(s[top])
    y, _, ok = null_newton(matrix, y0, x, x, jnp.array([scale, scale]), max_step=0.25)
    g_tab = judged_damping(y[0] + 1j * y[1], model.f_min, model.k[-1] * V / model.b_ref)
    ok = (ok & jnp.all(jnp.isfinite(y)) & (jnp.abs(y[1] - y0[1]) <= 0.25 * y0[1])
          & (g_tab > -G_REAL) & (g[top] > -G_REAL))
    return jnp.maximum(jnp.where(ok, g_tab, g[top]), second)


def _path_roots(model: SweepModel, system: AeroelasticSystem, spline, method: str,
                t_grid: Array, mach: Array, rho_f: Array) -> tuple[Array, Array]:
    """``(s, x)``: the ``n`` upper-half-plane roots ``(n_points, n)`` and eigenvectors
    ``(n_points, n, n)`` of the tabulated flutter equation of ``method`` (``"pk"`` or
    ``"g"``) at every point of the path (module doc): one :func:`~jaxelastic.flutter.solve`
    sweep at fixed density, point by point (``lax.map``, one point's work arrays at a time)
    on a matched-point path."""
    if model.kind == "fixed":
        res = solve(system, t_grid, method)
        return res.s.T, jnp.swapaxes(res.x, 0, 1)
    omega0, phi = in_vacuo_modes(system.M, system.K)

    def at(t):
        V, rho = path(model.kind, mach, rho_f, t)
        sys_t = system.replace(rho=rho)
        if method == "pk":
            s, x = pk_roots_at(sys_t, spline, V, omega0, phi)
        else:
            s, x, _, _ = roots_at_speed(sys_t, spline, V, jnp.max(omega0))
        return s, x

    return lax.map(at, t_grid)


def pk_roots_at(system: AeroelasticSystem, spline, V: Array, omega0: Array,
                phi: Array) -> tuple[Array, Array]:
    """The ``n`` p-k roots ``s (n,)`` and unit eigenvectors ``x (n, n)`` of ``system`` at
    airspeed ``V`` with no continuation: the classical p-k iteration from every in-vacuo mode
    (``omega0 (n,)`` [rad/s], ``phi (n, n)``; :func:`jaxelastic.flutter.pk.initial_roots`),
    then two modes that picked the same root separated as the p-k continuation does at every
    speed (``flutter.pk.separate_duplicates``: the later one restarted from the root's mirror
    image, else by the p-k iteration avoiding the other roots), up to once per branch (one
    re-seed per pass, stopping at the first pass that changes nothing). Without that step a root can go missing: on the
    fighter with full tanks on S1-S2 and the heavy missile on S4 at Mach 0.9 two modes near
    5.2 Hz picked the same root and hid the unstable root of a 4.8 Hz coalescence, so p-k
    reported the onset at 1.30 V_ref instead of 1.11 (docs/clearance.md)."""
    s, x, ok = initial_roots("pk", system, spline, V, omega0, phi)
    scale = frequency_scale(system, omega0, V)
    x_start = normalise_modes(phi.T.astype(complex))

    def separate(c):
        m, s, x, ok, _ = c
        s_n, x_n, ok_n = separate_duplicates("pk", system, spline, scale, V, s, x, x_start, ok)
        return m + 1, s_n, x_n, ok_n, jnp.any(s_n != s)

    # Up to n passes; a pass that changes nothing is a fixed point (the same inputs give the
    # same re-seeds), so the loop stops there.
    _, s, x, _, _ = lax.while_loop(lambda c: (c[0] < s.shape[0]) & c[4], separate,
                                   (0, s, x, ok, jnp.array(True)))
    return s, x


def evaluate_modal(model: SweepModel, condition: int, omega2: Array, vectors: Array, Q: Array,
                   n_states: int, method: str = STATE_SPACE) -> dict[str, Array]:
    """One configuration whose GAF is given in its coupled basis (store aerodynamics included,
    so the GAF depends on the configuration): project ``Q`` ``(n_k, n_c, n_c)`` on the coupled
    modes ``vectors`` ``(n_c, n)`` and evaluate condition ``condition`` of ``model`` as the
    sweep does with ``method`` (:data:`METHODS`; ``"state-space"`` first fits the projected
    table, minimum state with ``n_states``, weighted as the sweep's fits, ``model.fit_weights``,
    with the coupled modes' ``M = I``, ``K = diag(omega2)``; concrete inputs)."""
    check_method(method)
    Qr = np.asarray(jnp.einsum("ai,kab,bj->kij", vectors, Q, vectors))
    c = int(condition)
    fit = None
    if method == STATE_SPACE:
        V, q = reference_point(model.kind, np.asarray(model.t[c]), float(model.mach[c]),
                               float(model.rho_fixed[c]), float(model.v_ref[c]))
        W = fit_weights(model.k, jnp.ones_like(omega2), omega2, V, q, float(model.b_ref),
                        model.fit_weights)
        fit = minimum_state(np.asarray(model.k), Qr, n_states, float(model.b_ref), weights=W)
    return _condition_jit(model, omega2, jnp.asarray(Qr), fit, model.t[c], model.mach[c],
                          model.rho_fixed[c], model.v_ref[c], method)


_condition_jit = jax.jit(evaluate_condition, static_argnames=("method",))


@jax.jit
def evaluate_chunk(model: SweepModel, indices: Array) -> dict[str, Array]:
    """:func:`evaluate_configuration` vmapped over ``indices`` ``(n_cfg, n_stations)``."""
    return jax.vmap(lambda i: evaluate_configuration(model, i))(indices)
