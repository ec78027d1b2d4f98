"""Flutter-point derivatives by the implicit rule against Richardson-extrapolated differences."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic import flutter, models
from jaxelastic.flutter.result import COALESCENCE

SPEEDS = jnp.linspace(0.5, 3.0, 26)
HP = dict(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)


def hp():
    return {k: jnp.asarray(v) for k, v in HP.items()}


def richardson(f, x, h):
    """Central difference extrapolated from steps h and h/2 (error O(h^4))."""
    d1 = (f(x + h) - f(x - h)) / (2 * h)
    d2 = (f(x + h / 2) - f(x - h / 2)) / h
    return (4 * d2 - d1) / 3


def along(fn, p, name):
    def f(v):
        q = dict(p)
        q[name] = jnp.asarray(v)
        return float(fn(q))

    return f


@pytest.mark.parametrize("name", ["mu", "x_theta", "sigma"])
def test_typical_section_gradients(hp_point, hp_grad, name):
    p = hp()
    g = hp_grad(p, SPEEDS)[name]
    fd = richardson(along(lambda q: hp_point(q, SPEEDS).speed, p, name), HP[name], 1e-3 * HP[name])
    assert float(g) == pytest.approx(fd, rel=1e-6)


def test_frequency_forward_mode(hp_point):
    p = hp()
    build = lambda q: models.typical_section(**q)  # noqa: E731
    jac = jax.jit(jax.jacfwd(lambda q: flutter.flutter_point(build, q, SPEEDS).frequency))(p)
    fd = richardson(along(lambda q: hp_point(q, SPEEDS).frequency, p, "mu"), 20.0, 0.02)
    assert float(jac["mu"]) == pytest.approx(fd, rel=1e-6)


def test_multimode_gradients():
    """A 6-mode chain with parameters scaling the stiffness of one section and the mass of
    another (congruence scaling keeps M and K symmetric and definite)."""
    base = models.section_chain(6, seed=3)
    n = base.n_modes

    def build(p):
        sk = jnp.sqrt(jnp.ones(n).at[0:2].set(p["stiffness"]))
        sm = jnp.sqrt(jnp.ones(n).at[2:4].set(p["mass"]))
        return base.replace(K=base.K * sk[:, None] * sk[None, :], M=base.M * sm[:, None] * sm[None, :])

    speeds = jnp.linspace(0.3, 4.0, 38)
    p = {"stiffness": jnp.asarray(1.0), "mass": jnp.asarray(1.0)}
    point = jax.jit(lambda q: flutter.flutter_point(build, q, speeds))
    fp = point(p)
    assert bool(fp.found) and bool(fp.converged)
    grad = jax.grad(lambda q: flutter.flutter_point(build, q, speeds).speed)(p)
    for name in p:
        fd = richardson(along(lambda q: point(q).speed, p, name), 1.0, 1e-3)
        assert float(grad[name]) == pytest.approx(fd, rel=1e-6)


def test_not_found_gives_finite_zero_gradient(hp_point, hp_grad):
    low = jnp.linspace(0.2, 1.5, 26)  # below the flutter speed; same shape, same compilation
    fp = hp_point(hp(), low)
    assert not bool(fp.found) and int(fp.branch) == -1
    assert float(fp.speed) == pytest.approx(1.5)
    g = hp_grad(hp(), low)
    assert all(float(v) == 0.0 for v in g.values())


def speed_and_point(fp):
    """``(speed, point)``: the point rides along as ``has_aux`` so that one reverse-mode
    evaluation gives the point and its gradient (one compilation less than a separate
    primal call)."""
    return fp.speed, fp


def test_coalescence_flagged_without_derivative():
    build = lambda q: models.typical_section(**q, aero="steady")  # noqa: E731
    g, fp = jax.grad(lambda q: speed_and_point(flutter.flutter_point(build, q, SPEEDS)),
                     has_aux=True)(hp())
    assert bool(fp.found) and int(fp.kind) == COALESCENCE
    assert float(fp.speed) == pytest.approx(1.8425, rel=2e-3)
    assert all(np.isfinite(float(v)) and float(v) == 0.0 for v in g.values())


@pytest.mark.parametrize("method", ["pk-robust", "g"])
def test_every_method_same_point(hp_point, method):
    build = lambda q: models.typical_section(**q)  # noqa: E731
    fp = flutter.flutter_point(build, hp(), SPEEDS, method=method)
    assert float(fp.speed) == pytest.approx(float(hp_point(hp(), SPEEDS).speed), rel=1e-10)


def test_k_method_gradient(hp_point, hp_grad):
    """The k-method locates the point differently but the same rule differentiates it."""
    build = lambda q: models.typical_section(**q)  # noqa: E731
    g, fp = jax.grad(lambda q: speed_and_point(flutter.flutter_point(build, q, SPEEDS, method="k")),
                     has_aux=True)(hp())
    assert float(fp.speed) == pytest.approx(float(hp_point(hp(), SPEEDS).speed), rel=1e-10)
    g_ref = hp_grad(hp(), SPEEDS)
    for name in HP:
        assert float(g[name]) == pytest.approx(float(g_ref[name]), rel=1e-8)
