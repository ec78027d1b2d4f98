"""The sweep engine's onset rule (engine.py, evaluate_condition, step 4): the onset is the
lowest speed at which ANY branch's damping rises through DETECTION_TOL, even when another
branch is already (slightly) unstable; a path that starts unstable is reported as such.

A constructed three-mode case on the Mach 0.9 matched-point path of the default job, small
enough to solve by hand. Mass-normalised modes ``omega_1 = 2 pi 4 Hz`` (a nearly neutral
"store" mode, decoupled), ``omega_2 = 2 pi 5 Hz``, ``omega_3 = 2 pi 6 Hz``; the GAF, exact for
its rational fit (``Q(p) = A0 + A1 p``, ``p = s b / V``, tabulated at ``p = ik``):

* mode 1: ``A1 = +a``: damping ``g_1 = rho V a b / (2 omega_1)`` to first order, positive
  from the path's first point (2e-5 there, about 1e-4 through the envelope, like the store mode
  of ``S1=tank_full,S2=tank_half,S3=tank_full,S4=heavy_missile`` at Mach 0.9);
* modes 2-3: aerodynamic stiffness coupling ``A0 = [[0, c], [-c, 0]]`` and damping
  ``A1 = -d I``. The 2-3 block of ``(s^2 I + K - q A(s b / V)) x = 0`` is
  ``s^2 + beta s + lambda = 0`` per eigenvalue ``lambda`` of ``K - q A0``, ``beta = q d b / V``:
  ``lambda = lambda_r +- i sqrt(q^2 c^2 - Delta^2)``, ``lambda_r = (omega_2^2 + omega_3^2) / 2``,
  ``Delta = (omega_3^2 - omega_2^2) / 2``, and ``s = i omega`` is a root (the flutter point)
  where ``sqrt(q^2 c^2 - Delta^2) = beta sqrt(lambda_r)``, at ``omega = sqrt(lambda_r)``.

Before the per-branch rule (the onset was the first rise of the *largest* damping through the
tolerance) the engine never saw the 2-3 flutter, because mode 1 is already above the tolerance
at the first point: "not found", margin 1.30 (the path's end). Measured on commit c5a1ba2:
found False, margin 1.300 for the state-space, p-k and g methods.

The same on the default job's case itself (its reduced model stored in tests/references), the
unit rules of the branch matching (a frequency crossing is no onset; a restabilisation in the
onset's interval does not hide it), and a path unstable from its first point without a later
onset (not cleared; the first point's margin).
"""

import dataclasses
import functools
import os
from types import SimpleNamespace

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.optimize

from jaxelastic.flutter.crossing import DETECTION_TOL
from jaxelastic.flutter.result import G_REAL
from jaxelastic.rfa.model import RationalFit
from jaxelastic.sweep.atmosphere import RHO0
from jaxelastic.sweep.engine import evaluate_condition, first_rise, track_roots
from jaxelastic.sweep.envelope import condition, path

B = 1.0  # m
K = jnp.linspace(0.0, 1.0, 11)
COND = condition("matched", 0.9, n_points=12)
OMEGA = 2 * np.pi * np.array([4.0, 5.0, 6.0])
V, RHO = (np.asarray(x) for x in path("matched", COND.mach, 0.0, COND.t))
Q_DYN = 0.5 * RHO * V**2
A_NEUTRAL = 2e-5 * 2 * OMEGA[0] / (RHO[0] * V[0] * B)  # g_1 = 2e-5 at the first point
DELTA = 0.5 * (OMEGA[2] ** 2 - OMEGA[1] ** 2)
LAMBDA_R = 0.5 * (OMEGA[1] ** 2 + OMEGA[2] ** 2)
C = DELTA / Q_DYN[5]  # coalescence of modes 2-3 (without damping) at the 6th point
D = 0.05


def _fit(A0, A1) -> RationalFit:
    n = A0.shape[0]
    z = jnp.zeros((1, n))
    return RationalFit(A0=A0, A1=A1, A2=jnp.zeros((n, n)), D=z.T, E=z, R=jnp.array([-1.0]),
                       b_ref=jnp.asarray(B), term_error=jnp.zeros((n, n)),
                       error=jnp.asarray(0.0), weighted_error=jnp.asarray(0.0),
                       iterations=jnp.asarray(0), converged=jnp.asarray(True))


def _case(neutral: bool):
    """``(omega2, Q, fit)`` of the three-mode case; with ``neutral=False`` the control, mode 1
    as slightly *stable* (``A1 = -a``: the same shapes, so one compilation serves both)."""
    A0 = np.zeros((3, 3))
    A0[1, 2], A0[2, 1] = C, -C
    A1 = np.diag([A_NEUTRAL if neutral else -A_NEUTRAL, -D, -D])
    Q = A0[None] + 1j * np.asarray(K)[:, None, None] * A1[None]
    return jnp.asarray(OMEGA**2), jnp.asarray(Q), _fit(jnp.asarray(A0), jnp.asarray(A1))


@functools.cache
def _compiled(method: str):
    model = SimpleNamespace(kind="matched", k=K, b_ref=B, f_min=1.0, g_struct=0.0)
    return jax.jit(lambda omega2, Q, fit: evaluate_condition(
        model, omega2, Q, fit, jnp.asarray(COND.t), jnp.asarray(COND.mach), jnp.asarray(0.0),
        jnp.asarray(COND.v_ref), method))


def _evaluate(method: str, neutral: bool) -> dict:
    r = _compiled(method)(*_case(neutral))
    return {q: np.asarray(v) for q, v in r.items()}


def _exact_flutter_density() -> float:
    """The density on the path where ``sqrt(q^2 c^2 - Delta^2) = beta sqrt(lambda_r)``."""
    def residual(rho):
        v, r = (float(x) for x in path("matched", COND.mach, 0.0, rho))
        q = 0.5 * r * v * v
        return np.sqrt(max(q * q * C * C - DELTA**2, 0.0)) - q * D * B / v * np.sqrt(LAMBDA_R)

    return scipy.optimize.brentq(residual, float(COND.t[5]), float(COND.t[-1]), xtol=1e-14)


@pytest.fixture(scope="module")
def exact():
    rho = _exact_flutter_density()
    v = float(path("matched", COND.mach, 0.0, rho)[0])
    return dict(density=rho, speed=v, margin=v * np.sqrt(rho / RHO0) / COND.v_ref,
                frequency_hz=np.sqrt(LAMBDA_R) / (2 * np.pi))


@pytest.mark.parametrize("method", ["state-space", "pk", "g"])
def test_onset_on_another_branch_when_the_path_starts_slightly_unstable(method, exact):
    r = _evaluate(method, neutral=True)
    G = r["g_curve"].max(axis=1)
    assert 1e-5 < G[0] < 3e-5 and np.all(G[:6] < 1e-3)  # the case: nearly neutral mode 1
    assert COND.t[0] < exact["density"] < COND.t[-1]  # the 2-3 flutter lies on the path
    assert bool(r["unstable_start"])
    assert bool(r["found"]) and bool(r["converged"])
    for q in ("density", "speed", "frequency_hz", "margin"):
        assert float(r[q]) == pytest.approx(exact[q], rel=1e-8), q
    # the control: mode 1 (decoupled) slightly stable, where the largest damping's rise is
    # the 2-3 onset: the same point
    r2 = _evaluate(method, neutral=False)
    assert r2["g_curve"].max(axis=1)[0] < 0 and not bool(r2["unstable_start"])
    assert bool(r2["found"]) and bool(r2["converged"])
    assert float(r2["density"]) == pytest.approx(float(r["density"]), rel=1e-10)


def test_unstable_start_without_a_later_onset_is_not_cleared():
    """Mode 1 unstable from the first point on and modes 2-3 uncoupled (``c = 0``), so no
    branch rises through the tolerance: not found, status unstable at start, and the margin
    that of the first point (flutter at or below it), not the path's end."""
    omega2, Q, fit = _case(neutral=True)
    Q = Q.at[:, 1, 2].set(0.0).at[:, 2, 1].set(0.0)
    fit = dataclasses.replace(fit, A0=jnp.zeros((3, 3)))
    r = {q: np.asarray(v) for q, v in _compiled("state-space")(omega2, Q, fit).items()}
    assert bool(r["unstable_start"]) and not bool(r["found"]) and bool(r["converged"])
    eas0 = V[0] * np.sqrt(RHO[0] / RHO0)
    assert float(r["margin"]) == pytest.approx(eas0 / COND.v_ref, rel=1e-12)
    assert float(r["g_envelope"]) >= DETECTION_TOL


def _branches(f, g):
    """Roots ``s = omega (g / 2 + i)`` of branches with frequencies ``f (n_pts, m)`` [Hz] and
    dampings ``g``, listed at every point by increasing frequency (no identity)."""
    s = 2 * np.pi * f * (0.5 * g + 1j)
    return jnp.asarray(np.take_along_axis(s, np.argsort(f, axis=1), axis=1))


def _damping(s):
    return 2 * jnp.real(s) / jnp.imag(s)


def test_frequency_crossing_of_an_unstable_and_a_stable_branch_is_no_onset():
    """Two near-neutral branches crossing in frequency mid-interval (A: +2e-6, B: -1e-6): the
    unstable count never changes, and matched by extrapolation the branches keep their
    damping, so there is no rise. (Matching each root to the nearest root of the previous
    point swaps the two at the crossing and reports a rise of B.)"""
    p = np.arange(12)[:, None]
    f = np.hstack([5.0 + 0.02 * p, 5.11 - 0.02 * p, 9.0 + 0 * p])
    g = np.hstack([2e-6 + 0 * p, -1e-6 + 0 * p, -0.01 + 0 * p])
    s = _branches(f, g)
    g_tr = jnp.take_along_axis(_damping(s), track_roots(s), axis=1)
    np.testing.assert_allclose(np.sort(np.asarray(g_tr), axis=1), np.sort(g, axis=1))
    np.testing.assert_allclose(np.asarray(g_tr), np.asarray(g_tr[:1]).repeat(12, 0))
    assert not bool(first_rise(g_tr, DETECTION_TOL)[2])


def test_restabilisation_and_onset_in_the_same_interval_is_an_onset():
    """A hump branch going back stable in the interval where another goes unstable: the
    unstable count is the same at both ends, the per-branch rule still finds the onset (in
    that interval, on the branch that rises)."""
    p = np.arange(12)[:, None].astype(float)
    f = np.hstack([4.0 + 0 * p, 7.0 + 0.01 * p, 12.0 - 0.02 * p])
    hump = np.where(p <= 6, 0.01, -0.01)                 # unstable at points 0-6
    rise = np.where(p >= 7, 0.02, -0.02)                 # unstable from point 7
    g = np.hstack([-0.05 + 0 * p, hump, rise])
    s = _branches(f, g)
    g_tr = jnp.take_along_axis(_damping(s), track_roots(s), axis=1)
    count = np.sum(np.asarray(g_tr) >= DETECTION_TOL, axis=1)
    assert np.all(count == 1)  # identity-free: no change in the number of unstable roots
    i, rising, found = first_rise(g_tr, DETECTION_TOL)
    assert bool(found) and int(i) == 6 and int(rising.sum()) == 1
    b = int(np.argmax(rising))
    assert float(g_tr[7, b]) == pytest.approx(0.02) and float(g_tr[6, b]) == pytest.approx(-0.02)


FIGHTER_CASE = os.path.join(os.path.dirname(__file__), os.pardir, "references",
                            "fighter_neutral_start_case.npz")


def test_default_job_case_with_a_neutral_store_mode():
    """The default job's ``S1=tank_full,S2=tank_half,S3=tank_full,S4=heavy_missile`` at Mach
    0.9 (tests/references/fighter_neutral_start_case.npz: its 16 coupled modes, the aircraft
    GAF and the sweep's physically weighted fit projected on them, the 24-point path; written
    from this repository by sweep.clearance.fighter_database and engine.project_on_modes).
    A store mode at ``g = 1.9e-5`` at the path's first point, about 1e-4 through the envelope;
    between points 18 and 19 another branch jumps to 0.022. Before the per-branch rule: not
    found, margin 1.300 (measured on commit c5a1ba2). Now the onset of the rising branch,
    confirmed, and the same point as the g-method's on the tabulated GAF (no fit; its onset is
    stored in the file, computed by engine.evaluate_condition(method="g"))."""
    d, r = _fighter_case(FIGHTER_CASE)
    G = r["g_curve"].max(axis=1)
    assert 1e-5 < G[0] < 3e-5 and np.all(G[:19] < 2e-4) and G[19] > 0.02  # the case
    assert bool(r["unstable_start"]) and bool(r["found"]) and bool(r["converged"])
    assert d["t"][18] < float(r["density"]) < d["t"][19]
    for q in ("margin", "frequency_hz", "density", "speed"):
        assert float(r[q]) == pytest.approx(float(d[f"g_method_{q}"]), rel=1e-8), q


def test_two_branches_rising_in_one_interval_the_first_zero():
    """``S1=tank_half,S2=tank_full,S3=heavy_missile,S4=-`` at Mach 0.9 of the default job
    (tests/references/fighter_two_rising_case.npz, written as the file above, with the onset
    c5a1ba2's engine gave in the whole sweep, ``old_*``): a 5.15 and a 5.25 Hz
    branch rise through the tolerance in the same grid interval, with linearly interpolated
    crossings at 0.707 and 0.705 of it; the 5.15 Hz one, curving, crosses first (margin
    1.1341, confirmed by c5a1ba2's bisection on the largest damping), the 5.25 Hz one at
    1.1528 (what 2ac2da6, choosing the branch by the interpolated crossing, confirmed). The
    bisection on all the rising branches finds the first."""
    d, r = _fighter_case(os.path.join(os.path.dirname(FIGHTER_CASE),
                                      "fighter_two_rising_case.npz"))
    assert bool(r["found"]) and bool(r["converged"]) and not bool(r["unstable_start"])
    assert float(r["margin"]) == pytest.approx(float(d["old_margin"]), rel=1e-8)
    assert float(r["frequency_hz"]) == pytest.approx(float(d["old_frequency_hz"]), rel=1e-8)
    assert float(r["margin"]) < 1.15  # flagged (the 5.25 Hz branch's 1.1528 is not)


def _fighter_case(path):
    d = np.load(path)
    fit = RationalFit(A0=jnp.asarray(d["A0"]), A1=jnp.asarray(d["A1"]),
                      A2=jnp.asarray(d["A2"]), D=jnp.asarray(d["D"]), E=jnp.asarray(d["E"]),
                      R=jnp.asarray(d["R"]), b_ref=jnp.asarray(float(d["b_ref"])),
                      term_error=jnp.zeros(()), error=jnp.asarray(0.0),
                      weighted_error=jnp.asarray(0.0), iterations=jnp.asarray(0),
                      converged=jnp.asarray(True))
    model = SimpleNamespace(kind="matched", k=jnp.asarray(d["k"]), b_ref=float(d["b_ref"]),
                            f_min=float(d["f_min"]), g_struct=0.0)
    r = jax.jit(lambda o, Q, fit, t: evaluate_condition(
        model, o, Q, fit, t, jnp.asarray(float(d["mach"])), jnp.asarray(0.0),
        jnp.asarray(float(d["v_ref"]))))(jnp.asarray(d["omega2"]), jnp.asarray(d["Q"]), fit,
                                          jnp.asarray(d["t"]))
    return d, {q: np.asarray(v) for q, v in r.items()}


def _with_mode_1(omega_1: float, fit_sign: float, table_sign: float, k_top: float = 1.0):
    """The three-mode case with mode 1 at ``omega_1`` [rad/s], its aerodynamic damping term
    ``A1 = sign a`` chosen separately for the rational fit and for the tabulated GAF (``a``
    scaled so that ``|g_1| = 2e-5`` at the first point whatever ``omega_1``), and the table's
    reduced frequencies ``linspace(0, k_top, 11)`` (same shapes: one compilation)."""
    omega2, Q, fit = _case(neutral=True)
    a = A_NEUTRAL * omega_1 / OMEGA[0]
    omega2 = omega2.at[0].set(omega_1**2)
    k = jnp.linspace(0.0, k_top, 11)
    Q = Q.at[:, 0, 0].set(1j * k * table_sign * a)
    fit = dataclasses.replace(fit, A1=fit.A1.at[0, 0].set(fit_sign * a))
    return k, omega2, Q, fit


def _evaluate_with_table(k, omega2, Q, fit) -> dict:
    r = _compiled_k()(k, omega2, Q, fit)
    return {q: np.asarray(v) for q, v in r.items()}


@functools.cache
def _compiled_k():
    def run(k, omega2, Q, fit):
        model = SimpleNamespace(kind="matched", k=k, b_ref=B, f_min=1.0, g_struct=0.0)
        return evaluate_condition(model, omega2, Q, fit, jnp.asarray(COND.t),
                                  jnp.asarray(COND.mach), jnp.asarray(0.0),
                                  jnp.asarray(COND.v_ref), "state-space")
    return jax.jit(run)


def test_roots_beyond_the_table_are_not_judged(exact):
    """Mode 1 at 60 Hz, unstable from the first point (fit and table agree), but above the
    table's frequency range (``k <= 1``, ``b = 1 m``: 42-48 Hz on this path): not judged,
    so the path is not unstable at start and the 2-3 onset is the one reported. With the
    table extended to ``k = 2`` (84-96 Hz) the same root is judged: unstable at start."""
    omega_1 = 2 * np.pi * 60.0
    V_max = float(np.max(V))
    assert omega_1 > 1.0 * V_max / B and omega_1 < 2.0 * float(np.min(V)) / B
    r = _evaluate_with_table(*_with_mode_1(omega_1, +1.0, +1.0))
    assert not bool(r["unstable_start"]) and float(r["g_envelope"]) < 0
    assert bool(r["found"]) and bool(r["converged"])
    assert float(r["density"]) == pytest.approx(exact["density"], rel=1e-8)
    assert np.all(r["g_curve"][:, -1] == -G_REAL)  # the 60 Hz root: shown as not judged
    r2 = _evaluate_with_table(*_with_mode_1(omega_1, +1.0, +1.0, k_top=2.0))
    assert bool(r2["unstable_start"]) and float(r2["g_envelope"]) > 1e-5


def test_start_and_envelope_damping_are_those_of_the_table():
    """A fit wrong in the sign of mode 1's small damping: the fit says ``g_1 = +2e-5`` at the
    first point (unstable at start), the tabulated GAF ``-2e-5``. The damping check on the
    table (engine.tabulated_damping) clears the path's start; the fit's own roots, in
    ``g_curve``, still show the positive damping. The other way round (fit stable, table
    unstable) the start is unstable: the check reads the table, not the fit, both ways."""
    omega_1 = float(OMEGA[0])
    r = _evaluate_with_table(*_with_mode_1(omega_1, +1.0, -1.0))
    assert r["g_curve"].max(axis=1)[0] == pytest.approx(2e-5, rel=0.05)
    assert not bool(r["unstable_start"])
    assert -2.5e-5 < float(r["g_envelope"]) < 0
    r2 = _evaluate_with_table(*_with_mode_1(omega_1, -1.0, +1.0))
    assert r2["g_curve"].max(axis=1)[0] < 0
    assert bool(r2["unstable_start"]) and float(r2["g_envelope"]) > 1e-5
