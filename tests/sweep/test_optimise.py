"""Clearance optimisation (jaxelastic.sweep.optimise) on the strip-theory sweep database:
the design model at zero ballast is the sweep's (also for a tank's ballast, carried by its
three fuel states), the gradient of the KS-aggregated margin in two ballasts equals Richardson
central differences, cases without an onset give a bounded term and no NaN, bad input names
the field."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic.models.stores import PYLON, store_fe
from jaxelastic.sweep.engine import evaluate_chunk
from jaxelastic.sweep.run import grid_eas
from jaxelastic.sweep.optimise import (StoreBallast, active_set_clearance, aggregated_margin,
                                       batch_margins, clearance_optimisation, design_model,
                                       ks_min, store_ballast, store_entries, store_stiffness,
                                       with_entry)
from jaxelastic.sweep.stores import select
from jaxelastic.system import InputError


@pytest.fixture(scope="module")
def case(strip_database, small_sweep):
    db = strip_database
    model, _ = small_sweep
    rows = select(db["configs"], {"S4": "heavy_missile"}).subset([0, 200, 447]).indices
    store = store_fe("heavy_missile", db["fighter"].hard_points["S1"])
    design = StoreBallast("heavy_missile", store)
    return db, model, jnp.asarray(rows), design


@pytest.fixture(scope="module")
def tank(strip_database):
    return store_ballast(strip_database["catalog"], "tank",
                         strip_database["fighter"].hard_points["S1"], "tail")


@pytest.fixture(scope="module")
def pitch(strip_database):
    """The heavy missile's pylon-to-body pitch stiffness (connector EI_y), softened."""
    return store_stiffness(strip_database["catalog"], "heavy_missile",
                           strip_database["fighter"].hard_points["S1"], "connector", "EI_y")


def test_stiffness_change_is_the_rebuilt_store(strip_database, pitch, case):
    """K_s + sign x/100 dK is the store rebuilt with the section changed (linear in it), and
    a ballast on the same store adds to it: the clamped modes of both ways agree."""
    design = case[3]
    hp = strip_database["fighter"].hard_points["S1"]
    rebuilt = store_fe("heavy_missile", hp, connector={"EI_y": 0.4 * PYLON["EI_y"]})
    np.testing.assert_allclose(pitch.store.K + pitch.increments(60.0)[0], rebuilt.K,
                               rtol=0, atol=1e-9 * np.abs(rebuilt.K).max())
    (_, both), = store_entries((design, pitch), [25.0, 60.0])
    direct = StoreBallast("heavy_missile", rebuilt).modes(25.0)
    np.testing.assert_allclose(both.omega2, direct.omega2, rtol=1e-10)
    stiff = np.asarray(design.modes(25.0).omega2)  # softening lowers every clamped mode
    assert np.all(np.asarray(both.omega2) <= stiff * (1 + 1e-12))
    assert np.any(np.asarray(both.omega2) < 0.99 * stiff)


def test_zero_ballast_is_the_sweep_model(case, tank, pitch):
    db, model, rows, design = case
    assert tank.entries == ("tank_full", "tank_half", "tank_empty")
    configs = db["configs"]
    with_tanks = np.r_[select(configs, {"S1": "tank_half", "S4": "heavy_missile"}).indices[:1],
                       select(configs, {"S2": "tank_empty"}).indices[:1],
                       select(configs, {"S3": "tank_full"}).indices[:1]]
    rows = jnp.concatenate([rows, jnp.asarray(with_tanks)])
    margin, found, confirmed = jax.jit(batch_margins)(
        design_model(model, db["store_catalog"], (design, tank, pitch), jnp.zeros(3)), rows)
    ref = evaluate_chunk(model, rows)
    np.testing.assert_allclose(margin, ref["margin"], rtol=0, atol=1e-10)
    np.testing.assert_array_equal(found, ref["found"])
    np.testing.assert_array_equal(confirmed, ref["found"] & ref["converged"])


def test_gradient_matches_richardson_differences(case, tank):
    """Two ballasts (the heavy missile's, the tank's in each fuel state) on configurations
    carrying both: jax.grad of KS against Richardson central differences per ballast."""
    db, model, _, design = case
    rows = jnp.asarray(select(db["configs"], {"S1": "tank_half", "S4": "heavy_missile"})
                       .subset([0, 40]).indices)
    fun = jax.jit(lambda m: aggregated_margin(model, db["store_catalog"], (design, tank),
                                              rows, m)[0])
    m0, h = jnp.array([40.0, 30.0]), 1.0  # kg
    grad = np.asarray(jax.jit(jax.grad(fun))(m0))
    richardson = np.zeros(2)
    for i in range(2):
        e = jnp.zeros(2).at[i].set(1.0)
        d = lambda h: (fun(m0 + h * e) - fun(m0 - h * e)) / (2 * h)  # noqa: E731
        richardson[i] = float((4 * d(h / 2) - d(h)) / 3)
    assert grad[0] > 0  # tail ballast raises these margins (docs/clearance-optimisation.md)
    assert grad[1] != 0  # the tank's ballast acts on them too
    np.testing.assert_allclose(grad, richardson, rtol=1e-6, atol=1e-6 * np.abs(richardson).max())


def test_no_onset_gives_a_bounded_term_and_no_nan(case):
    """No onset on the path: the engine's constant margin (the path's end, or its first
    point when a root is already unstable there, as the clean strip model's 23 Hz root with
    g ~ 2e-5 is), derivative exactly 0, no NaN."""
    db, model, _, design = case
    clean = jnp.zeros((1, 4), int)  # no store: no onset on the strip model's path
    fun = lambda m: batch_margins(design_model(model, db["store_catalog"], design, m),  # noqa: E731
                                  clean)
    margin, found, _ = jax.jit(fun)(30.0)
    assert not np.any(found)
    start = np.asarray(evaluate_chunk(model, clean)["unstable_start"])[0]
    eas = grid_eas(model)
    end = np.where(start, eas[:, 0], eas[:, -1]) / np.asarray(model.v_ref)
    np.testing.assert_allclose(margin[0], end, rtol=1e-12)
    g = jax.jit(jax.grad(lambda m: ks_min(fun(m)[0], 100.0)))(30.0)
    assert float(g) == 0.0


def test_bad_input_names_the_field(case):
    db, model, rows, design = case
    with pytest.raises(InputError, match="position"):
        StoreBallast("heavy_missile", design.store, "wingtip")
    with pytest.raises(InputError, match="indices"):
        clearance_optimisation(model, db["store_catalog"], design, np.zeros((2, 3), int))
    with pytest.raises(InputError, match="penalty"):
        clearance_optimisation(model, db["store_catalog"], design, rows, penalty=0.0)
    with pytest.raises(InputError, match="stores"):
        with_entry(db["store_catalog"], "wing_tank", design.modes(0.0))
    with pytest.raises(InputError, match="store"):
        store_ballast(db["catalog"], "wing_tank", (0.0, 0.0, 0.0))
    with pytest.raises(InputError, match="design"):
        design_model(model, db["store_catalog"], (design, design), jnp.zeros(2))
    for kw, field in ((dict(section="wing"), "section"), (dict(key="EI"), "key"),
                      (dict(sign=0.5), "sign")):
        args = dict(section="connector", key="EI_y", sign=-1.0) | kw
        with pytest.raises(InputError, match=field):
            store_stiffness(db["catalog"], "heavy_missile", (0.0, 0.0, 0.0), **args)
    with pytest.raises(InputError, match="connector"):
        store_fe("heavy_missile", connector={"EI": 1.0})
    with pytest.raises(InputError, match="mass0"):
        clearance_optimisation(model, db["store_catalog"], (design,), rows, mass0=[1.0, 2.0])
    verify = lambda m: np.zeros((len(rows), 2))  # noqa: E731  (never reached)
    with pytest.raises(InputError, match="initial"):
        active_set_clearance(model, db["store_catalog"], design, rows, verify, [0, 0])
    with pytest.raises(InputError, match="capacity"):
        active_set_clearance(model, db["store_catalog"], design, rows, verify, [0, 1, 2],
                             capacity=2)
    with pytest.raises(InputError, match="target"):
        active_set_clearance(model, db["store_catalog"], design, rows, verify, [0], target=1.1)
