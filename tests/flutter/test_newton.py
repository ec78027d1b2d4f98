"""The complex bordered Newton step of jaxelastic.flutter.newton against the real (2n + 2)
Jacobian of the same equations, built independently by forward-mode differentiation of the
real residual and solved densely by NumPy: away from a root and at one, where the flutter
matrix itself is singular (the case the bordering exists for)."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic import models
from jaxelastic.flutter.matrix import pk_matrix_and_derivatives
from jaxelastic.flutter.newton import newton_step, null_newton
from jaxelastic.flutter.tracking import in_vacuo_modes

N = 10
V = 1.0


@pytest.fixture(scope="module")
def problem():
    system = models.section_chain(N, seed=0)
    spline = system.spline()

    def matrix(y):
        return pk_matrix_and_derivatives("pk", system, spline, V, y[0], y[1])

    # A p-k root near in-vacuo mode 3 (Newton from it; checked below to make D singular).
    omega, phi = in_vacuo_modes(system.M, system.K)
    x0 = phi[:, 3].astype(complex)
    y, x, ok = jax.jit(lambda y0, x0: null_newton(matrix, y0, x0, x0, jnp.ones(2), with_derivatives=True))(
        jnp.array([0.0, omega[3]]), x0)
    assert bool(ok) and float(y[1]) > 0
    return jax.jit(matrix), y, x


def reference_step(matrix, y, x, c, real=False):
    """The Newton step from the real Jacobian of ``(Re, Im)(D(y) x, c^H x - 1)`` in
    ``(Re x, Im x, y)``; with ``real`` the rows of ``Im(x + dx) = 0``, ``y_2 + dy_2 = 0``
    replace the imaginary ones and the ``y_2`` column is dropped from the real rows."""
    n = x.shape[0]

    def residual(u):
        xx = u[:n] + 1j * u[n:2 * n]
        F = matrix(u[2 * n:])[0] @ xx
        cx = jnp.vdot(c, xx)
        return jnp.concatenate([jnp.real(F), jnp.imag(F), jnp.array([jnp.real(cx) - 1.0, jnp.imag(cx)])])

    u = jnp.concatenate([jnp.real(x), jnp.imag(x), y])
    J, r = np.array(jax.jit(jax.jacfwd(residual))(u)), np.array(residual(u))
    if real:
        fixed = np.r_[np.zeros(n, bool), np.ones(n, bool), False, True]
        J[:, -1] = 0.0
        J[fixed] = np.eye(2 * n + 2)[fixed]
        r[fixed] = np.r_[np.imag(x), y[1]]
    d = np.linalg.solve(J, -r)
    return d[2 * n:], d[:n] + 1j * d[n:2 * n]


def step(matrix, y, x, c, real=False):
    D, dD = matrix(y)
    return _step(D, dD, c, x, y, real)


@jax.jit
def _step(D, dD, c, x, y, real):
    return newton_step(D, jnp.einsum("kij,j->ik", dD, x), c, x, y, real)


def test_step_equals_real_bordered_solve_away_from_root(problem):
    matrix, y_root, x_root = problem
    rng = np.random.default_rng(1)
    y = y_root + jnp.array([0.02, -0.03])
    x = x_root + 0.1 * (rng.standard_normal(N) + 1j * rng.standard_normal(N))
    c = x / jnp.linalg.norm(x)
    dy, dx = step(matrix, y, x, c)
    dy_ref, dx_ref = reference_step(matrix, y, x, c)
    np.testing.assert_allclose(dy, dy_ref, rtol=1e-10, atol=1e-13 * np.abs(dy_ref).max())
    assert np.abs(dx - dx_ref).max() <= 1e-10 * np.abs(dx_ref).max()


@pytest.mark.parametrize("offset", [0.0, 1e-9, 1e-6])
def test_step_accurate_at_the_root(problem, offset):
    """At the root ``D`` is singular to rounding (its condition number is checked to exceed
    1e12): the bordered step still equals the real reference to rounding, and from within
    ``offset`` of the root it lands on the root."""
    matrix, y_root, x_root = problem
    D = np.asarray(matrix(y_root)[0])
    assert np.linalg.cond(D) > 1e12
    c = x_root / jnp.linalg.norm(x_root)
    x_root = x_root / jnp.vdot(c, x_root)
    y = y_root + offset * jnp.array([1.0, -1.0])
    x = x_root * (1.0 + offset)
    dy, dx = step(matrix, y, x, c)
    dy_ref, dx_ref = reference_step(matrix, y, x, c)
    size = max(offset, 1e-16)
    assert np.abs(dy - dy_ref).max() <= 1e-8 * size + 1e-14
    assert np.abs(dx - dx_ref).max() <= 1e-8 * size + 1e-14
    assert np.abs(y + dy - y_root).max() <= 10.0 * size**2 + 1e-11
    assert np.abs(x + dx - x_root).max() <= 10.0 * size**2 + 1e-11


def test_real_variant_equals_real_reference(problem):
    """On the real axis (``real=True``): the reduced real system, from an iterate with an
    imaginary part, removes that part and ``y_2`` in the one step."""
    matrix, y_root, x_root = problem
    rng = np.random.default_rng(2)
    y = jnp.array([-0.3, 0.01])
    x = jnp.real(x_root) + 0.05 * (rng.standard_normal(N) + 1j * rng.standard_normal(N))
    c = jnp.real(x) / jnp.linalg.norm(jnp.real(x)) + 0j
    dy, dx = step(matrix, y, x, c, real=True)
    dy_ref, dx_ref = reference_step(matrix, y, x, c, real=True)
    np.testing.assert_allclose(dy, dy_ref, rtol=1e-10, atol=1e-14)
    assert np.abs(dx - dx_ref).max() <= 1e-10 * np.abs(dx_ref).max()
    assert float(y[1] + dy[1]) == 0.0
    np.testing.assert_allclose(np.imag(x + dx), 0.0, atol=1e-15)
