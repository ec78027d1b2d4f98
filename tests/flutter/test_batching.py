"""vmap over systems equals the per-system results; jit does not recompile on a second call.

The batch sizes are small on purpose: vmap-equals-loop and one compilation are properties of
the batched program, not of the batch size. A batch of 256 sections took 48.6 s at load 6
(25.7 s compiling, most of the rest the loop of 256 single-section calls); at 16 the loop takes
a few seconds and the compilations are the same."""

import jax
import jax.numpy as jnp
import numpy as np

from jaxelastic import flutter, models

SPEEDS = jnp.linspace(0.5, 3.0, 26)


def params(n, seed=0):
    rng = np.random.default_rng(seed)
    return {
        "a": jnp.asarray(rng.uniform(-0.35, -0.05, n)),
        "x_theta": jnp.asarray(rng.uniform(0.05, 0.2, n)),
        "mu": jnp.asarray(rng.uniform(10.0, 40.0, n)),
        "r2": jnp.asarray(rng.uniform(0.2, 0.3, n)),
        "sigma": jnp.asarray(rng.uniform(0.2, 0.6, n)),
    }


def build(p):
    return models.typical_section(**p)


N_SECTIONS = 16


def test_vmap_of_sections_equals_loop(hp_point):
    P = params(N_SECTIONS)
    batched = jax.jit(jax.vmap(lambda p: flutter.flutter_point(build, p, SPEEDS)))(P)
    found = np.asarray(batched.found)
    # most of the family flutters inside the sweep, and not all of it: both outcomes are batched
    assert N_SECTIONS // 2 < found.sum() < N_SECTIONS
    for i in range(N_SECTIONS):
        one = hp_point(jax.tree_util.tree_map(lambda a: a[i], P), SPEEDS)
        assert bool(one.found) == bool(found[i])
        np.testing.assert_allclose(float(batched.speed[i]), float(one.speed), rtol=1e-12)
        np.testing.assert_allclose(float(batched.frequency[i]), float(one.frequency), rtol=1e-12)


def test_solve_vmap_equals_loop_and_no_recompile():
    P = params(4, seed=1)
    systems = [build(jax.tree_util.tree_map(lambda a, i=i: a[i], P)) for i in range(4)]
    batch = jax.tree_util.tree_map(lambda *a: jnp.stack(a), *systems)
    res = jax.vmap(lambda s: flutter.solve(s, SPEEDS))(batch)
    for i, s in enumerate(systems):
        one = flutter.solve(s, SPEEDS)
        np.testing.assert_allclose(np.asarray(res.s[i]), np.asarray(one.s), rtol=1e-12, atol=1e-14)
    from jaxelastic.flutter.pk import continuation

    before = continuation._cache_size()
    flutter.solve(systems[0].replace(rho=systems[0].rho * 1.01), SPEEDS)
    assert continuation._cache_size() == before
