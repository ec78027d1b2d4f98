"""Clearance optimisation (jaxelastic.sweep.optimise) on the strip-theory sweep database:
the design model at zero change is the sweep's (also for a tank's ballast, carried by its
three fuel states, and a pitch softening on a ballasted store), per-station variables change
only the stations they name, the optimiser's forward-mode gradient of the KS-aggregated
margin equals Richardson central differences, cases without an onset give a bounded term
and no NaN, bad input names the field.

One batch of six configurations and one three-variable design serve every numerical test,
so that the engine (``evaluate_chunk``) and the optimiser's evaluation are compiled once for
the module."""

import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic.models.stores import PYLON, store_fe
from jaxelastic.sweep.engine import evaluate_chunk
from jaxelastic.sweep.optimise import (StoreBallast, _Solver, active_set_clearance,
                                       clearance_optimisation, design_model, store_ballast,
                                       store_entries, store_stiffness, with_entry)
from jaxelastic.sweep.run import grid_eas
from jaxelastic.system import InputError


ROWS = ("S1=tank_half,S2=-,S3=-,S4=heavy_missile",
        "S1=tank_half,S2=light_missile,S3=bomb,S4=heavy_missile",
        "S1=-,S2=tank_empty,S3=light_missile,S4=-",
        "S1=stub_pylon,S2=-,S3=tank_full,S4=-",
        "S1=heavy_missile,S2=-,S3=-,S4=-",
        "S1=-,S2=-,S3=-,S4=-")


@pytest.fixture(scope="module")
def case(strip_database, small_sweep):
    """The database, the small sweep model, the six configurations of ``ROWS`` (two with
    the heavy missile at S4 and a half tank at S1, the tank's other fuel states, the missile
    at S1 alone, the clean aircraft last) and the heavy missile's tail ballast."""
    db = strip_database
    model, _ = small_sweep
    names = list(db["configs"].names)
    rows = db["configs"].indices[[names.index(n) for n in ROWS]]
    store = store_fe("heavy_missile", db["fighter"].hard_points["S1"])
    return db, model, jnp.asarray(rows), StoreBallast("heavy_missile", store)


@pytest.fixture(scope="module")
def tank(strip_database):
    return store_ballast(strip_database["catalog"], "tank",
                         strip_database["fighter"].hard_points["S1"], "tail")


@pytest.fixture(scope="module")
def pitch(strip_database):
    """The heavy missile's pylon-to-body pitch stiffness (connector EI_y), softened."""
    return store_stiffness(strip_database["catalog"], "heavy_missile",
                           strip_database["fighter"].hard_points["S1"], "connector", "EI_y")


@pytest.fixture(scope="module")
def reference(case):
    """The engine's results on the six configurations of the sweep model itself."""
    _, model, rows, _ = case
    return {k: np.asarray(v) for k, v in evaluate_chunk(model, rows).items()}


@pytest.fixture(scope="module")
def solver(case, tank, pitch):
    """The optimiser's evaluation (L, KS, forward-mode dKS/dz, per-case results) of the
    three-variable design, compiled once for the six rows."""
    db, model, _, design = case
    return _Solver(model, db["store_catalog"], (design, tank, pitch), 100.0, 1.15, 100.0, 0.5)


def evaluate(solver, rows, values, mask):
    value, k, dk, aux = solver.evaluate(jnp.asarray(values) / 100.0, jnp.asarray(0.0),
                                        jnp.asarray(50.0), rows, jnp.asarray(mask))
    return float(k), np.asarray(dk) / 100.0, {k: np.asarray(v) for k, v in aux.items()}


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


def test_zero_change_is_the_sweep_model(case, tank, pitch, solver, reference):
    """Zero ballast and zero softening: the rebuilt stores (the tank's three fuel states, a
    ballast and a softening on one store) give the sweep's results, through the engine and
    through the optimiser's evaluation (the custom-JVP margins)."""
    db, model, rows, design = case
    assert tank.entries == ("tank_full", "tank_half", "tank_empty")
    changed = evaluate_chunk(design_model(model, db["store_catalog"], (design, tank, pitch),
                                          jnp.zeros(3)), rows)
    np.testing.assert_allclose(changed["margin"], reference["margin"], rtol=0, atol=1e-10)
    _, _, aux = evaluate(solver, rows, np.zeros(3), np.ones(len(rows), bool))
    np.testing.assert_allclose(aux["margin"], reference["margin"], rtol=0, atol=1e-10)
    np.testing.assert_array_equal(aux["found"], reference["found"])
    np.testing.assert_array_equal(aux["confirmed"], reference["found"] & reference["converged"])


def test_per_station_variable_changes_only_its_stations(case, tank, reference):
    """A ballast at S4 only: configurations carrying the store elsewhere keep the sweep's
    margins exactly; where it hangs at S4 (alone of its kind) they equal the every-station
    ballast's. A ballast named at every station is the every-station one."""
    db, model, rows, design = case
    hp = db["fighter"].hard_points["S1"]
    cat = db["store_catalog"]
    at_s4 = store_ballast(db["catalog"], "heavy_missile", hp, "tail", stations=("S4",))
    everywhere = store_ballast(db["catalog"], "heavy_missile", hp, "tail",
                               stations=("S1", "S2", "S3", "S4"))
    assert at_s4.label == "ballast at the tail at S4" and everywhere.stations == (
        "S1", "S2", "S3", "S4")
    m4 = np.asarray(evaluate_chunk(design_model(model, cat, (at_s4, tank), jnp.array(
        [200.0, 0.0])), rows)["margin"])
    mall = np.asarray(evaluate_chunk(design_model(model, cat, (design, tank), jnp.array(
        [200.0, 0.0])), rows)["margin"])
    named = np.asarray(evaluate_chunk(design_model(model, cat, (everywhere, tank), jnp.array(
        [200.0, 0.0])), rows)["margin"])
    np.testing.assert_array_equal(named, mall)
    np.testing.assert_allclose(m4[:2], mall[:2], rtol=0, atol=1e-12)  # S4=heavy_missile
    np.testing.assert_array_equal(m4[2:], reference["margin"][2:])  # S1 missile, no missile
    assert np.max(np.abs(mall[4] - reference["margin"][4])) > 1e-3  # S1's missile ballasted
    with pytest.raises(InputError, match="stations"):
        store_ballast(db["catalog"], "heavy_missile", hp, "tail", stations=("S9",))


def test_gradient_matches_richardson_differences(case, solver):
    """Three variables (the heavy missile's tail ballast, the tank's in each fuel state, the
    missile's pitch softening) on the five configurations with stores: the optimiser's
    forward-mode dKS/dz against Richardson central differences of its own KS."""
    _, _, rows, _ = case
    mask = np.arange(len(rows)) < 5
    x0, h = np.array([40.0, 30.0, 20.0]), 1.0  # kg, kg, %
    _, grad, _ = evaluate(solver, rows, x0, mask)
    richardson = np.zeros(3)
    for i in range(3):
        e = np.eye(3)[i]
        d = lambda h: (evaluate(solver, rows, x0 + h * e, mask)[0]  # noqa: E731
                       - evaluate(solver, rows, x0 - h * e, mask)[0]) / (2 * h)
        richardson[i] = (4 * d(h / 2) - d(h)) / 3
    assert grad[0] > 0  # tail ballast raises these margins (docs/clearance-optimisation.md)
    assert grad[1] != 0 and grad[2] != 0  # the tank's ballast and the softening act too
    np.testing.assert_allclose(grad, richardson, rtol=1e-6, atol=1e-6 * np.abs(richardson).max())


def test_no_onset_gives_a_bounded_term_and_no_nan(case, solver, reference):
    """No onset on the path (the clean aircraft, no store): the engine's constant margin
    (the path's end, or its first point when a root is already unstable there, as the clean
    strip model's 23 Hz root with g ~ 2e-5 is), derivative exactly 0, no NaN."""
    _, model, rows, _ = case
    clean = np.arange(len(rows)) == len(rows) - 1
    k, grad, aux = evaluate(solver, rows, np.array([30.0, 10.0, 5.0]), clean)
    assert not np.any(aux["found"][-1])
    eas = grid_eas(model)
    start = reference["unstable_start"][-1]
    end = np.where(start, eas[:, 0], eas[:, -1]) / np.asarray(model.v_ref)
    np.testing.assert_allclose(aux["margin"][-1], end, rtol=1e-12)
    assert np.isfinite(k) and np.all(grad == 0.0)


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
                      (dict(sign=0.5), "sign"), (dict(stations=("S1", "S1")), "stations")):
        args = dict(section="connector", key="EI_y", sign=-1.0) | kw
        with pytest.raises(InputError, match=field):
            store_stiffness(db["catalog"], "heavy_missile", (0.0, 0.0, 0.0), **args)
    with pytest.raises(InputError, match="connector"):
        store_fe("heavy_missile", connector={"EI": 1.0})
    for hold in ([0], [1], [0, 0]):  # every variable held, out of range, repeated
        with pytest.raises(InputError, match="hold"):
            clearance_optimisation(model, db["store_catalog"], design, rows, hold=hold)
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
