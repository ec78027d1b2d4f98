"""p-k flutter solutions by Newton continuation of each branch over speed.

Solves, at each speed of a sweep, the p-k equation of :mod:`jaxelastic.flutter.matrix`
(``method="pk"``: Nastran's split of ``Q`` into aerodynamic stiffness and damping;
``method="pk-robust"``: the complex GAF at ``k = Im p``, Back and Ringertz 1997, seed 002 Eq. 10)
for every branch. The converged roots are those of Nastran's PK iteration (k iterated per root
until consistent with ``Im s``) -- the fixed point is the same -- but each root is found by
Newton's method on ``(s, x)`` (:mod:`jaxelastic.flutter.newton`) started from a quadratic
prediction of ``s`` and ``x`` along its own branch (:class:`Predictor`), so one small LU per
iteration replaces a full eigen-decomposition per k-iteration, and the branch keeps its identity.
Newton stops once the error left after a step is estimated below ``1e-12`` (``estimate`` of
:func:`~jaxelastic.flutter.newton.null_newton`): with the quadratic start that is two
iterations at most speeds of a 100-speed sweep (benchmarks/RESULTS.md, "Flutter solvers").

At the first speed each branch's root is found by the classical p-k iteration (full
eigen-decompositions, the root picked by correlation with its in-vacuo mode) and polished by
Newton; from there on it is continued. A branch whose root reaches the real axis is continued as
a real root (``Im s = 0`` imposed) until that fails. A step is
accepted when Newton converges, the eigenvector correlates with the previous one (MAC above
``MAC_MIN``) and the root lies near its prediction; otherwise the step is halved. All branches
take their first step together (vmapped); a branch that needs more (a halved step, a branch end)
goes on alone, so its further Newton iterations are not paid for every branch. Two branches that
land on the same root are separated by restarting one from the mirror image of the root
(``-Re s + i Im s``: for real aerodynamics the roots past a coalescence are that pair).
"""

from __future__ import annotations

from functools import lru_cache, partial
from typing import NamedTuple

import jax
import jax.numpy as jnp
from jax import Array
from jax import lax

from jaxelastic.flutter.matrix import frozen_coefficients, pk_matrix_and_derivatives
from jaxelastic.flutter.newton import null_newton
from jaxelastic.flutter.result import FlutterResult
from jaxelastic.flutter.tracking import frequency_scale, in_vacuo_modes, mac, normalise_modes
from jaxelastic.system import AeroelasticSystem, outside_table

MAC_MIN = 0.9          # eigenvector correlation required between accepted steps
JUMP = 0.1             # largest accepted |s - s_predicted| / max(|s|, 0.05 omega_ref)
MAX_HALVINGS = 8       # step halvings per speed interval before giving up
STEP_ITERATIONS = 6    # Newton iterations of a continuation step before it is halved (a good one takes 2-4)
DUPLICATE = 1e-7       # roots closer than this times omega_ref are the same root
REAL_AXIS = 1e-9       # |Im s| below this times omega_ref is a real root
PICK_TOL = 1e-4        # the k-iteration of eig_pick stops when |Im s| moves less (x omega_ref)


def only_if(pred: Array, fn, default):
    """``fn()`` where ``pred`` holds, else ``default``, computing ``fn`` only when needed.

    A ``while_loop`` of at most one pass rather than ``lax.cond``: under ``vmap`` a ``cond``
    becomes a select that evaluates both sides for every batch member, whereas the loop body
    runs only while some member still needs it.
    """
    def body(state):
        return False, fn()

    return lax.while_loop(lambda state: state[0], body, (pred, default))[1]


def _solve_root(method, system, spline, V, s0, x0, scale, real=False, max_iter=40):
    """The root near ``s0`` by Newton (:func:`null_newton`), on the real axis where ``real``."""
    def D(y):
        return pk_matrix_and_derivatives(method, system, spline, V, y[0], y[1])

    # A real root's start: x0 rotated so its largest component is real, then its real part.
    start = jnp.where(real, jnp.real(normalise_modes(x0)) + 0j, x0)
    y0 = jnp.array([jnp.real(s0), jnp.where(real, 0.0, jnp.imag(s0))])
    y, x, ok = null_newton(D, y0, start, start, jnp.array([scale, scale]), max_step=0.5,
                           with_derivatives=True, max_iter=max_iter, real=real, estimate=True)
    # The conjugate root is the same mode: keep the upper half plane. A root this close to the
    # real axis is a real root: snapping it there hands the branch to the real iteration.
    omega = jnp.where(jnp.abs(y[1]) <= REAL_AXIS * scale, 0.0, jnp.abs(y[1]))
    return y[0] + 1j * omega, jnp.where(y[1] < 0, jnp.conj(x), x), ok


def eig_pick(method, system, spline, V, s0, x0, avoid, scale, iterations=12):
    """A root by the classical p-k iteration with full eigen-decompositions, polished by Newton.

    At each iteration the frozen-k problem (:func:`frozen_coefficients`) at
    ``k = |Im s| b_ref / V`` is solved and the eigenvalue whose eigenvector correlates best
    with the current estimate (``x0`` at first) is taken, skipping the lower half plane and any
    root in ``avoid`` (other branches' roots); ``k`` is then updated (Hassig 1971), until
    ``|Im s|`` moves less than ``PICK_TOL`` of ``scale`` (at most ``iterations`` times: Newton
    polishes the root). Matching by MAC rather than by frequency order keeps the identity of
    the branch ``x0`` belongs to.
    """
    n = system.n_modes
    Minv = jnp.linalg.inv(system.M)

    def body(carry):
        it, s, x, _ = carry
        C1, C0, _ = frozen_coefficients(method, system, spline, V, jnp.abs(jnp.imag(s)) * system.b_ref / V)
        lam, vec = jnp.linalg.eig(jnp.block([[jnp.zeros((n, n)), jnp.eye(n)], [-Minv @ C0, -Minv @ C1]]))
        X = vec[:n].T
        taken = jnp.any(jnp.abs(lam[:, None] - avoid[None, :]) <= 1e3 * DUPLICATE * scale, axis=1)
        score = mac(X, x[None, :]) - jnp.where(jnp.imag(lam) < 0, 2.0, 0.0) - jnp.where(taken, 4.0, 0.0)
        best = jnp.argmax(score)
        settled = jnp.abs(jnp.abs(jnp.imag(lam[best])) - jnp.abs(jnp.imag(s))) <= PICK_TOL * scale
        return it + 1, lam[best], X[best] / jnp.linalg.norm(X[best]), settled

    _, s, x, _ = lax.while_loop(lambda c: (c[0] < iterations) & ~c[3], body, (0, s0 + 0j, x0, False))
    return _solve_root(method, system, spline, V, s, x, scale)


def initial_roots(method, system, spline, V, omega0, phi):
    """Roots at the first speed, one per in-vacuo mode, by :func:`eig_pick` from that mode."""
    scale = frequency_scale(system, omega0, V)
    x_start = normalise_modes(phi.T.astype(complex))
    none = jnp.full(1, jnp.inf + 0j)
    s, x, ok = jax.vmap(lambda w0, x0: eig_pick(method, system, spline, V, 1j * w0, x0, none, scale))(
        jnp.maximum(omega0, 1e-3 * scale), x_start)
    return s, x / jnp.linalg.norm(x, axis=1, keepdims=True), ok


class Predictor(NamedTuple):
    """Newton-form interpolation of a branch through its last three accepted points.

    With nodes ``V_c`` (current), ``V_p = V_c - dV_p`` and the one before, ``s(V) ~ s_c +
    m_s (V - V_c) + c_s (V - V_c)(V - V_p)``, ``m_s = s[V_c, V_p]`` and ``c_s = s[V_c, V_p, V_pp]``
    the divided differences; the same for the eigenvector ``x``. ``order`` (0, 1, 2) is how many
    of the two terms the history supports: a restarted branch has none. Quadratic rather than
    secant prediction: the error of the start is ``O(dV^3)`` rather than ``O(dV^2)`` for ``s``,
    and ``O(dV^3)`` rather than ``O(dV)`` for ``x`` (the previous eigenvector), which saves one
    or two Newton iterations per step (benchmarks/RESULTS.md, "Flutter solvers").
    """

    m_s: Array     # complex scalar
    c_s: Array     # complex scalar
    m_x: Array     # (n,) complex
    c_x: Array     # (n,) complex
    dV_p: Array    # V_c - V_p [m/s]
    order: Array   # int

    @staticmethod
    def empty(n: int) -> "Predictor":
        zero = jnp.zeros((), complex)
        return Predictor(zero, zero, jnp.zeros(n, complex), jnp.zeros(n, complex),
                         jnp.zeros(()), jnp.zeros((), int))

    def at(self, V_c: Array, s_c: Array, x_c: Array, V: Array) -> tuple[Array, Array]:
        """``(s, x)`` predicted at ``V``."""
        t = V - V_c
        w1 = jnp.where(self.order >= 1, t, 0.0)
        w2 = jnp.where(self.order >= 2, t * (t + self.dV_p), 0.0)
        return s_c + w1 * self.m_s + w2 * self.c_s, x_c + w1 * self.m_x + w2 * self.c_x

    def extend(self, V_c: Array, s_c: Array, x_c: Array, V: Array, s: Array, x: Array) -> "Predictor":
        """The history after accepting ``(s, x)`` at ``V > V_c``."""
        dV = V - V_c
        m_s, m_x = (s - s_c) / dV, (x - x_c) / dV
        second = self.order >= 1
        return Predictor(m_s, jnp.where(second, (m_s - self.m_s) / (dV + self.dV_p), 0.0),
                         m_x, jnp.where(second, (m_x - self.m_x) / (dV + self.dV_p), 0.0),
                         dV, jnp.minimum(self.order + 1, 2))

    def reset(self, where: Array) -> "Predictor":
        """No history where ``where`` (the branch was restarted)."""
        return self._replace(order=jnp.where(where, 0, self.order))


def _advance(method, system, spline, scale, carry, V_target, passes):
    """Continue one branch towards ``V_target``: at most ``passes`` passes of one loop of
    Newton solves, from and to a carry of :func:`_start` (finished when ``carry[6] == 3``).

    Phase 0 steps along the branch from a quadratic prediction of ``(s, x)``
    (:class:`Predictor`; a step is accepted when Newton converged, the root is near the
    prediction and the eigenvector MAC against the last accepted one is above ``MAC_MIN``),
    doubling the step on success and halving it on failure; almost always the first step
    reaches ``V_target``. After ``MAX_HALVINGS``
    failures the branch is stuck (for example at a coalescence, where the root is not a smooth
    function of V). Phase 1 takes the root Newton finds at the target from the last accepted
    one nudged off the imaginary axis: without the nudge a root of real aerodynamics past a
    coalescence is out of reach, as the iteration commutes with ``s -> -conj(s)``,
    ``x -> conj(x)``. Phase 2, if that fails: no oscillatory root is left near the branch (the
    p-k equation is not an analytic eigenproblem, and a branch can end where its root would
    reach the real axis; Nastran's PK then reports a real root), so the branch continues as the
    real root Newton finds from there. One loop rather than nested ones: each loop XLA enters
    copies the loop's operands, the GAF table among them.
    """
    def body(carry):
        V_c, s_c, x_c, pred, h, tries, phase, _, count = carry
        stepping = phase == 0
        V_n = jnp.where(stepping, jnp.minimum(V_c + h, V_target), V_target)
        nudge = 0.05 * jnp.maximum(jnp.abs(s_c), 0.05 * scale)
        s_p, x_p = pred.at(V_c, s_c, x_c, V_n)
        s0 = jnp.where(stepping, s_p, jnp.where(phase == 1, s_c + nudge, s_c))
        real = jnp.where(stepping, jnp.imag(s_c) == 0, phase == 2)
        s, x, ok = _solve_root(method, system, spline, V_n, s0, jnp.where(stepping, x_p, x_c),
                               scale, real, jnp.where(stepping, STEP_ITERATIONS, 40))
        x = x / jnp.linalg.norm(x)
        x = x * jnp.exp(-1j * jnp.angle(jnp.vdot(x_c, x)))   # phase of x_c, for the predictor
        near = jnp.abs(s - s0) <= JUMP * jnp.maximum(jnp.abs(s_c), 0.05 * scale)
        accept = jnp.where(stepping, ok & near & (mac(x, x_c) >= MAC_MIN), ok | (phase == 2))
        tries = tries + jnp.where(accept, 0, 1)
        done = accept & (V_n >= V_target)
        extended = pred.extend(V_c, s_c, x_c, jnp.where(V_n > V_c, V_n, V_c + 1.0), s, x)
        pred = jax.tree_util.tree_map(
            lambda e, p: jnp.where(accept & stepping, e, p), extended, pred.reset(~stepping))
        phase = jnp.where(stepping & ~accept & (tries >= MAX_HALVINGS), 1,
                          jnp.where((phase == 1) & ~accept, 2, phase))
        return (jnp.where(accept, V_n, V_c), jnp.where(accept, s, s_c), jnp.where(accept, x, x_c),
                pred, jnp.where(accept, 2.0 * h, 0.5 * h), tries, jnp.where(done, 3, phase),
                jnp.where(done, ok, False), count + 1)

    return lax.while_loop(lambda c: (c[6] < 3) & (c[8] < passes), body, carry)


def _start(state, V_target):
    """The loop carry of :func:`_advance` for a branch state ``(V, s, x, predictor)``."""
    V_0, s_0, x_0, pred_0 = state
    return (V_0, s_0, x_0, pred_0, V_target - V_0, 0, jnp.where(V_0 >= V_target, 3, 0), True, 0)


def _advance_all(method, system, spline, scale, state, V_target):
    """Every branch to ``V_target``: ``(state at V_target, converged)``.

    One pass of :func:`_advance` for all branches together (vmapped), which takes almost every
    branch to the target; the few that need more (a halved step, a branch end) then go on one
    at a time. Vectorised, every further pass would cost the Newton iterations of all branches
    for the one that is still moving.
    """
    carry = jax.vmap(lambda st: _advance(method, system, spline, scale, _start(st, V_target),
                                         V_target, 1))(state)

    def rest(c):
        j = jnp.argmax(c[6] < 3)
        c_j = _advance(method, system, spline, scale, jax.tree_util.tree_map(lambda a: a[j], c),
                       V_target, 2**30)
        return jax.tree_util.tree_map(lambda a, b: a.at[j].set(b), c, c_j)

    V_c, s_c, x_c, pred, _, _, _, converged, _ = lax.while_loop(lambda c: jnp.any(c[6] < 3), rest,
                                                                carry)
    return (jnp.full_like(V_c, V_target), s_c, x_c, pred), converged


def _duplicates(s: Array, scale: Array, x: Array | None = None) -> Array:
    """Branches whose root equals that of an earlier branch (to ``DUPLICATE`` of ``scale``)
    and, given the eigenvectors ``x (n_b, n)``, whose eigenvector correlates with that
    branch's (MAC at least ``MAC_MIN``).

    Two branches on one simple root have one null vector (MAC 1): a duplicate. Two branches
    on a semisimple multiple root with independent null vectors are two roots: the zero roots
    of a free aircraft's rigid-body modes (surge and altitude, no aerodynamic stiffness:
    ``D(0)`` has a null space of dimension two), a few 1e-5 1/s apart by rounding, whose
    eigenvectors have a MAC of about 1e-3. Taken for duplicates, one of them was re-seeded on
    an elastic root and that branch carried twice (benchmarks/clearance_accuracy.py, clean
    fighter, 24 modes).
    """
    n_b = s.shape[0]
    lower = jnp.tril(jnp.ones((n_b, n_b), dtype=bool), -1)
    same = (jnp.abs(s[:, None] - s[None, :]) <= DUPLICATE * scale) & lower
    if x is not None:
        same = same & (mac(x[:, None, :], x[None, :, :]) >= MAC_MIN)
    return jnp.any(same, axis=1)


def separate_duplicates(method, system, spline, scale, V, s, x, x_prev, converged):
    """Restart the later of two branches that converged to the same root: from the mirror
    image of the root, and failing that by :func:`eig_pick` from the branch's previous
    eigenvector, avoiding the other branches' roots (a jump at a narrow veering), unless that
    lands on another branch's root (same root and eigenvector, :func:`_duplicates`). One branch
    per speed is re-seeded (a further duplicate at the same speed stays flagged): the
    eigen-decompositions are the expensive part. All of it sits behind one :func:`only_if`,
    so a speed without duplicates costs the comparison and no more."""
    n_b = s.shape[0]

    def separate():
        dup = _duplicates(s, scale, x)
        # Mirror image (-conj s, conj x): exact for the pair of roots of real aerodynamics.
        s_m, x_m, ok_m = jax.vmap(lambda s0, x0: _solve_root(method, system, spline, V, s0, x0, scale))(
            -jnp.conj(s), jnp.conj(x))
        s_1 = jnp.where(dup, s_m, s)
        x_1 = jnp.where(dup[:, None], x_m / jnp.linalg.norm(x_m, axis=1, keepdims=True), x)
        ok = jnp.where(dup, ok_m, True)
        still = _duplicates(s_1, scale, x_1)
        others = jnp.where(jnp.eye(n_b, dtype=bool), jnp.inf + 0j, s_1[None, :])  # row j: all but j
        j = jnp.argmax(still)
        s_j, x_j, ok_j = only_if(jnp.any(still), lambda: eig_pick(
            method, system, spline, V, s_1[j], x_prev[j], others[j], scale), (s_1[j], x_1[j], ok[j]))
        # A re-seed that lands on another branch's root is refused (the branch stays flagged):
        # taken, the other branch, which owns the root, would be the one restarted next.
        x_jn = x_j / jnp.linalg.norm(x_j)
        clash = jnp.any((jnp.abs(s_j - others[j]) <= DUPLICATE * scale)
                        & (mac(x_jn[None, :], x_1) >= MAC_MIN))
        pick = still & (jnp.arange(n_b) == j) & ~clash
        s_2 = jnp.where(pick, s_j, s_1)
        x_2 = jnp.where(pick[:, None], x_jn[None, :], x_1)
        return s_2, x_2, jnp.where(pick, ok_j, ok) & ~_duplicates(s_2, scale, x_2)

    s, x, ok = only_if(jnp.any(_duplicates(s, scale, x)), separate, (s, x, jnp.ones(n_b, dtype=bool)))
    return s, x, converged & ok


@partial(jax.jit, static_argnames=("method",))
def continuation(system: AeroelasticSystem, speeds: Array, method: str = "pk") -> FlutterResult:
    """p-k roots of every branch at every speed (see the module docstring).

    Under ``jax.vmap`` the batch members are solved one after another (``lax.map``, by a
    ``custom_vmap`` rule) rather than vectorised: the continuation is data-dependent control
    flow (Newton loops that run until every member converges, step halving, re-seeding), and
    vectorised its cost per system on a CPU was 4 to 5 times that of solving the systems in
    turn (benchmarks/RESULTS.md, "Flutter solvers"). The results are the same either way.

    Args:
        system: modal system with ``n`` modes (traced; vmap over systems).
        speeds: ``(n_V,)`` increasing airspeeds [m/s].
        method: ``"pk"`` or ``"pk-robust"`` (static).

    Returns:
        :class:`FlutterResult` with ``n`` branches, branch ``j`` starting from in-vacuo mode ``j``
        (modes in order of increasing natural frequency).
    """
    return _sequential_under_vmap(method)(system, speeds)


@lru_cache(maxsize=None)
def _sequential_under_vmap(method: str):
    """:func:`_continuation` for ``method``, mapped over a batch rather than vectorised."""
    @jax.custom_batching.custom_vmap
    def solve(system, speeds):
        return _continuation(system, speeds, method)

    @solve.def_vmap
    def rule(axis_size, in_batched, system, speeds):
        leaves, tree = jax.tree_util.tree_flatten((system, speeds))
        flags = jax.tree_util.tree_leaves(in_batched)
        batched = [leaf for leaf, b in zip(leaves, flags) if b]

        def one(members):
            members = iter(members)
            args = [next(members) if b else leaf for leaf, b in zip(leaves, flags)]
            return solve(*jax.tree_util.tree_unflatten(tree, args))

        out = lax.map(one, batched)
        return out, jax.tree_util.tree_map(lambda _: True, out)

    return solve


def _continuation(system: AeroelasticSystem, speeds: Array, method: str) -> FlutterResult:
    """The continuation of one system (:func:`continuation`)."""
    spline = system.spline()
    omega0, phi = in_vacuo_modes(system.M, system.K)
    scale = frequency_scale(system, omega0, speeds[0])
    s_0, x_0, ok_0 = initial_roots(method, system, spline, speeds[0], omega0, phi)
    state = (jnp.full(s_0.shape, speeds[0]), s_0, x_0,
             jax.vmap(lambda _: Predictor.empty(system.n_modes))(s_0))

    def body(state, V):
        new_state, converged = _advance_all(method, system, spline, scale, state, V)
        _, s_c, x, pred = new_state
        s, x, converged = separate_duplicates(method, system, spline, scale, V, s_c, x, state[2],
                                               converged)
        outside = outside_table(system, jnp.imag(s) * system.b_ref / V)
        return (new_state[0], s, x, pred.reset(s != s_c)), (s, x, converged, outside)

    _, (s, x, converged, outside) = lax.scan(body, state, speeds)
    converged = converged.at[0].set(converged[0] & ok_0)
    return FlutterResult(
        speeds=speeds,
        s=s.T,
        x=normalise_modes(jnp.swapaxes(x, 0, 1)),
        converged=converged.T,
        out_of_table=outside.T,
        b_ref=system.b_ref,
        rho=system.rho,
        method=method,
    )
