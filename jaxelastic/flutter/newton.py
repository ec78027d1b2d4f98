"""Newton's method for a null point of a matrix that depends on two real unknowns.

Every flutter root and every flutter point is a solution of

    D(y) x = 0,    c^H x = 1,

for two real unknowns ``y`` (``(Re s, Im s)`` at fixed speed for the p-k family, ``(V, omega)``
for a flutter point) and a complex null vector ``x`` (n,), normalised against a fixed vector
``c`` (Back and Ringertz 1997: the normalisation makes the bordered system nonsingular at a
simple root). Because ``D`` depends on ``y`` through ``|Im s|`` it is not complex-analytic, so
the unknowns are ``x`` complex and ``y`` real (``2n + 2`` real unknowns); the Jacobian columns
for ``y`` are forward-mode derivatives of ``D(y) x``. Each iteration factors one complex
``(n + 1) x (n + 1)`` bordered matrix (Keller's bordering, nonsingular at a simple root where
``D`` itself is singular) and solves it for two right-hand sides (:func:`newton_step`):
about half the flops of the equivalent real ``(2n + 2)`` LU (a complex multiply-add is four
real ones). Quadratic convergence at a simple root.
"""

from __future__ import annotations

from typing import Callable

import jax
import jax.numpy as jnp
from jax import Array
from jax import lax


def newton_step(D: Array, dD_x: Array, c: Array, x: Array, y: Array,
                real: Array | bool = False) -> tuple[Array, Array]:
    """Newton step ``(dy (2,), dx (n,))`` for ``D(y) x = 0``, ``c^H x = 1``, ``y`` real.

    The linearised equations are, with ``F = D x``, ``a_i = (dD/dy_i) x`` (complex ``(n,)``),

        D dx + a_1 dy_1 + a_2 dy_2 = -F,    c^H dx = 1 - c^H x,    dy_1, dy_2 real.

    Treating ``dy_1`` as complex, they are the complex bordered system (Keller 1977)

        A = [[D, a_1], [c^H, 0]]  ((n+1) x (n+1) complex),
        A [p; t_p] = [-F; 1 - c^H x],    A [q; t_q] = [-a_2; 0],

    whose solutions give every ``(dx, dy_1)`` for a given ``dy_2`` as ``dx = p + dy_2 q``,
    ``dy_1 = t_p + dy_2 t_q``; the reality of ``dy_1`` then fixes
    ``dy_2 = -Im t_p / Im t_q`` and ``dy_1 = Re t_p + dy_2 Re t_q``. One LU of ``A`` serves
    both right-hand sides. ``A`` is nonsingular at a simple root, where ``D`` is singular
    (its null vector ``x`` has ``c^H x = 1 != 0``, and ``a_1`` is not in the range of ``D``
    when the left null vector ``psi`` has ``psi^H a_1 != 0``), so the solve stays accurate
    there, unlike an elimination through ``D^-1``; ``Im t_q = 0`` is exactly the singularity
    of the real ``(2n+2)`` Jacobian (``-Im t_q = Re(psi^H a_2 / psi^H a_1)`` at the root, which
    is 1 for an analytic ``D``, where ``a_2 = i a_1``).

    With ``real`` (a root on the real axis, :func:`null_newton`) the imaginary parts are fixed:
    ``Im(x + dx) = 0``, ``y_2 + dy_2 = 0``, and the real parts solve
    ``[[Re D, Re a_1], [Re c^T, 0]] [Re dx; dy_1] = [-Re F - Im D Im x; 1 - Re c^H x + Im c . Im x]``
    (the real rows of the same equations).

    Args:
        D: ``(n, n)`` complex matrix at the current ``y``.
        dD_x: ``(n, 2)`` complex, ``d(D(y) x)/dy``.
        c: ``(n,)`` complex normalisation vector; x: ``(n,)`` current iterate; y: ``(2,)``.
        real: the real-axis variant (a traced flag is fine).

    Returns:
        ``(dy, dx)``; not finite where the step is undefined (a singular ``A`` or ``Im t_q = 0``).
    """
    n = x.shape[0]
    D, dD_x = D.astype(complex), dD_x.astype(complex)
    F = D @ x
    cx = jnp.vdot(c, x)
    a1, a2 = dD_x[:, 0], dD_x[:, 1]
    zero = jnp.zeros((1, 1), dtype=D.dtype)
    A_c = jnp.block([[D, a1[:, None]], [jnp.conj(c)[None, :], zero]])
    A_r = jnp.block([[jnp.real(D), jnp.real(a1)[:, None]], [jnp.real(c)[None, :], zero]]).astype(D.dtype)
    b_c = jnp.stack([jnp.concatenate([-F, (1.0 - cx)[None]]),
                     jnp.concatenate([-a2, jnp.zeros(1, D.dtype)])], axis=1)
    b_r = jnp.stack([jnp.concatenate([-jnp.real(F) - jnp.imag(D) @ jnp.imag(x),
                                      (1.0 - jnp.real(cx) + jnp.imag(c) @ jnp.imag(x))[None]]),
                     jnp.concatenate([jnp.zeros(n, D.dtype), jnp.ones(1, D.dtype)])], axis=1)
    sol = jnp.linalg.solve(jnp.where(real, A_r, A_c), jnp.where(real, b_r, b_c).astype(D.dtype))
    p, t_p, q, t_q = sol[:n, 0], sol[n, 0], sol[:n, 1], sol[n, 1]
    dy2 = -jnp.imag(t_p) / jnp.imag(t_q)
    dy_c = jnp.stack([jnp.real(t_p) + dy2 * jnp.real(t_q), dy2])
    dy_r = jnp.stack([jnp.real(t_p), -y[1]])
    dx = jnp.where(real, jnp.real(p) - 1j * jnp.imag(x), p + dy2 * q)
    return jnp.where(real, dy_r, dy_c), dx


def null_newton(
    matrix_fn: Callable[[Array], Array],
    y0: Array,
    x0: Array,
    c: Array,
    y_scale: Array,
    tol: float = 1e-12,
    max_iter: int = 40,
    max_step: float = jnp.inf,
    with_derivatives: bool = False,
    real: Array | bool = False,
    estimate: bool = False,
) -> tuple[Array, Array, Array]:
    """Solve ``matrix_fn(y) x = 0``, ``c^H x = 1`` by Newton's method.

    With ``real`` (a traced flag is fine) the root is sought on the real axis: ``y_2 = 0`` and
    ``Im x = 0`` replace the imaginary rows of the equation and of the normalisation (``c`` and
    ``x0`` real). A non-oscillatory root of a p-k equation is of this kind: its matrix is real
    there, and the unconstrained iteration converges poorly onto it because the aerodynamics
    depend on ``|Im s|``, which is not smooth at 0. One loop serves both kinds, so a batch of
    branches of either kind costs one iteration loop.

    Args:
        matrix_fn: ``y (2,) -> D (n, n)`` complex, differentiable in ``y``; with
            ``with_derivatives`` it returns ``(D, dD/dy (2, n, n))`` instead.
        y0: ``(2,)`` real starting point; x0: ``(n,)`` complex starting vector.
        c: ``(n,)`` normalisation vector (``c^H x = 1`` at the solution).
        y_scale: ``(2,)`` positive scales: convergence when every ``|dy_i| <= tol y_scale_i``
            and ``|dx| <= tol |x|``.
        tol: relative step tolerance. max_iter: iteration cap (static).
        max_step: largest accepted ``|dy / y_scale|`` per iteration (a longer Newton step is
            shortened), guarding against a jump to another root.
        estimate: also stop once the error left after applying a step is estimated to be
            below ``tol`` (static). With ``d_k = max(|dy_i| / y_scale_i, |dx| / |x|)`` the
            scaled length of step ``k`` and ``theta_k = d_k / d_(k-1)`` its contraction,
            quadratic convergence (``e_(k+1) = C e_k^2``, ``e_k ~ d_k``) leaves an error
            ``e_(k+1) ~ theta_k^2 d_k`` after step ``k`` (Deuflhard, Newton Methods for
            Nonlinear Problems, 2004, Sect. 2.1); the iteration stops when that is at most
            ``tol`` and ``theta_k <= 1/2``. This saves the last iteration, whose step would
            only confirm convergence. At a double root (linear convergence, ``theta = 1/2``)
            the estimate is low by a factor of 4, so the error is below ``4 tol`` there.

    Returns:
        ``(y, x, converged)``; on a non-finite iterate the last finite one is returned with
        ``converged = False``.
    """
    x0 = x0 / jnp.vdot(c, x0)

    def step(y, x):
        if with_derivatives:
            D, dD = matrix_fn(y)
            dD_x = jnp.einsum("kij,j->ik", dD, x)
        else:
            D = matrix_fn(y)
            dD_x = jax.jacfwd(lambda yy: matrix_fn(yy) @ x)(y)
        dy, dx = newton_step(D, dD_x, c, x, y, real)
        longest = jnp.max(jnp.abs(dy) / y_scale)
        shrink = jnp.where(longest > max_step, max_step / jnp.where(longest > 0, longest, 1.0), 1.0)
        return dy * shrink, dx * shrink, shrink

    def cond(state):
        _, _, it, done, _, _ = state
        return (it < max_iter) & ~done

    def body(state):
        y, x, it, _, _, d_prev = state
        dy, dx, shrink = step(y, x)
        finite = jnp.all(jnp.isfinite(dy)) & jnp.all(jnp.isfinite(dx))
        small = (jnp.all(jnp.abs(dy) <= tol * y_scale)
                 & (jnp.linalg.norm(dx) <= tol * jnp.linalg.norm(x)) & (shrink == 1.0))
        # Scaled step length; a shortened step counts as long (no estimate from it).
        d = jnp.where(shrink == 1.0, jnp.maximum(jnp.max(jnp.abs(dy) / y_scale),
                                                 jnp.linalg.norm(dx) / jnp.linalg.norm(x)), jnp.inf)
        if estimate:
            theta = jnp.where(d_prev < jnp.inf, d / d_prev, jnp.inf)  # no estimate at first
            small = small | ((theta <= 0.5) & (theta**2 * d <= tol))
        y_new = jnp.where(finite, y + dy, y)
        x_new = jnp.where(finite, x + dx, x)
        return y_new, x_new, it + 1, small | ~finite, finite & small, d

    y, x, _, _, converged, _ = lax.while_loop(
        cond, body, (jnp.asarray(y0, dtype=float), x0.astype(complex), 0, False, False,
                          jnp.asarray(jnp.inf, dtype=float))
    )
    return y, x, converged
