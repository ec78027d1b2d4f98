"""Clearance steps 4, 6 and 7 (jaxelastic.sweep.clearance) and the envelope and ISA atmosphere
(jaxelastic.sweep.atmosphere, envelope)."""

import json
import os

import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic.structure.coupling import couple, coupled_modes
from jaxelastic.sweep import atmosphere as isa
from jaxelastic.sweep.clearance import flag, rank, status
from jaxelastic.sweep.engine import evaluate_modal
from jaxelastic.sweep.envelope import FIGHTER_ENVELOPE, KNOT, condition, conditions
from jaxelastic.sweep.run import compute_chunk, padded_chunks
from jaxelastic.sweep.stores import EMPTY
from jaxelastic.system import InputError

REFERENCES = os.path.join(os.path.dirname(__file__), "..", "references", "isa.json")


def test_isa_against_the_standard_tables():
    ref = json.load(open(REFERENCES))
    for row in ref["rows"]:
        h = row["H_m"]
        assert float(isa.temperature(h)) == pytest.approx(row["T_K"], abs=0.005)
        assert float(isa.pressure(h)) == pytest.approx(row["p_Pa"], rel=2e-5)
        assert float(isa.density(h)) == pytest.approx(row["rho_kg_m3"], rel=5e-5)
        assert float(isa.speed_of_sound(h)) == pytest.approx(row["a_m_s"], abs=0.01)
        assert float(isa.altitude_from_density(isa.density(h))) == pytest.approx(h, abs=1e-6)


def test_isa_is_hydrostatic():
    # dp/dh = -rho g0 on both layers, by central differences
    for h in (-2000.0, 3000.0, 10990.0, 11010.0, 18000.0):
        d = 0.5
        dp = (float(isa.pressure(h + d)) - float(isa.pressure(h - d))) / (2 * d)
        assert dp == pytest.approx(-float(isa.density(h)) * isa.G0, rel=1e-6)


def test_envelope_and_conditions():
    env = FIGHTER_ENVELOPE
    assert env.dive_eas == pytest.approx(750 * KNOT)
    assert env.dive_eas_at_mach(0.8) == pytest.approx(0.8 * 340.294, rel=1e-5)  # sea level
    assert env.dive_speed(0.0) == pytest.approx(env.dive_eas)
    matched = condition("matched", 0.9, n_points=12)
    V = 0.9 * np.asarray(isa.speed_of_sound(isa.altitude_from_density(matched.t)))
    eas = V * np.sqrt(matched.t / isa.RHO0)
    assert eas[-1] == pytest.approx(1.3 * matched.v_ref, rel=1e-12)
    assert np.any(np.isclose(eas, matched.v_ref, rtol=1e-12))   # V_ref is a grid node
    assert np.all(np.diff(matched.t) > 0)
    fixed = condition("fixed", 0.8, altitude=6000.0)
    assert fixed.rho_fixed == pytest.approx(float(isa.density(6000.0)))
    assert len(conditions([0.8, 0.9], "fixed", [0.0, 6000.0])) == 4
    with pytest.raises(InputError, match="mach"):
        condition("matched", 1.2)
    with pytest.raises(InputError, match="altitude"):
        condition("fixed", 0.8, altitude=30000.0)
    with pytest.raises(InputError, match="kind"):
        condition("level", 0.8)


def test_flag_and_rank():
    # rows: cleared; low margin; damped in the envelope; unstable at the path's first point
    # with a later onset above the required margin (and its damping in the envelope below
    # the threshold given: only the status flags it)
    res = dict(margin=np.array([[1.3, 1.3], [1.1, 1.2], [1.2, 0.9], [1.3, 1.25]]),
               g_envelope=np.array([[-0.01, -0.01], [-0.01, -0.01], [-0.01, 0.02],
                                    [-0.01, 1e-5]]),
               found=np.array([[0, 0], [1, 1], [1, 1], [0, 1]]), converged=np.ones((4, 2)),
               unstable_start=np.array([[0, 0], [0, 0], [0, 0], [0, 1]]),
               speed=np.ones((4, 2)), eas=np.ones((4, 2)), frequency_hz=np.ones((4, 2)))
    flagged = flag(res, 1.15, 1e-4)
    assert flagged.tolist() == [False, True, True, True]
    assert flag(dict(res, unstable_start=0 * res["unstable_start"]), 1.15, 1e-4).tolist() == [
        False, True, True, False]
    assert status(res["found"], res["converged"], res["unstable_start"]).tolist() == [
        ["cleared", "cleared"], ["onset", "onset"], ["onset", "onset"],
        ["cleared", "unstable at start"]]
    assert status(1, 0, 0) == "unconfirmed"
    conds = conditions([0.8, 0.9], n_points=8)
    top = rank(["a", "b", "c", "d"], res, conds, np.nonzero(flagged)[0], 2)
    assert [(t["name"], t["mach"], t["status"]) for t in top] == [("c", 0.9, "onset"),
                                                                  ("b", 0.8, "onset")]
    top = rank(["a", "b", "c", "d"], res, conds, np.array([3]), 1)
    assert top[0]["status"] == "unstable at start" and top[0]["unstable_start"]


def test_repeat_with_its_own_fit_finds_the_same_flutter_point(strip_database, small_sweep):
    """Step 6 path (placement coupling, a fit of the configuration's own GAF) against the
    sweep (padded catalog coupling, the projected fit of the aircraft GAF): with zero store
    increments both refine to the same onset of the tabulated harmonic equation."""
    model, configs = small_sweep
    db = strip_database
    _, rows = next(padded_chunks(configs.indices, 8, [0]))  # the chunk test_run compiles
    chunk = compute_chunk(model, rows)
    ok = np.nonzero(chunk["found"][:, 0] & chunk["converged"][:, 0])[0]
    assert ok.size
    i = int(ok[0])
    name = configs.names[i]
    sweep = {k: v[i] for k, v in chunk.items()}
    loads = dict(p.split("=") for p in name.split(","))
    sms = db["store_modes"]
    cs = couple(db["aircraft"], {s: sms[x] for s, x in loads.items() if x != EMPTY})
    cm = coupled_modes(cs, model.n_modes)
    n, n_A = cs.M.shape[0], cs.n_aircraft
    Q = jnp.zeros((db["k"].size, n, n), complex).at[:, :n_A, :n_A].set(db["Q"][0.8])
    own = evaluate_modal(model, 0, cm.omega2, cm.vectors, Q, 4)
    assert bool(sweep["found"][0]) and bool(own["found"])
    assert bool(sweep["converged"][0]) and bool(own["converged"])
    assert float(own["speed"]) == pytest.approx(float(sweep["speed"][0]), rel=1e-8)
    assert float(own["frequency_hz"]) == pytest.approx(float(sweep["frequency_hz"][0]), rel=1e-8)


def test_onset_equals_the_pk_method(strip_database, small_sweep):
    """The engine's lowest onset at fixed density (sea level, Mach 0.8 table) against the
    p-k continuation of jaxelastic.flutter on the same reduced system and tabulated GAF, with
    the onset found by the state-space fit and by the engine's p-k sweep (roots from
    flutter.solve on the path's speeds, the branch the g-method shares)."""
    from dataclasses import replace

    import jax

    from jaxelastic import flutter
    from jaxelastic.structure.coupling import couple_table
    from jaxelastic.sweep.engine import evaluate_condition
    from jaxelastic.system import AeroelasticSystem

    model, _ = small_sweep
    db = strip_database
    cond = condition("fixed", 0.8, altitude=0.0, n_points=8)
    fixed = replace(model, kind="fixed", t=jnp.asarray(cond.t)[None],
                    rho_fixed=jnp.array([cond.rho_fixed]), v_ref=jnp.array([cond.v_ref]))
    i = db["configs"].names.index("S1=-,S2=tank_full,S3=-,S4=heavy_missile")
    cs = couple_table(fixed.table, jnp.asarray(db["configs"].indices[i]))
    cm = coupled_modes(cs, fixed.n_modes)
    XA = cm.vectors[:cs.n_aircraft]
    fit = jax.tree.map(lambda a: a[0], fixed.fit)
    pr = lambda A: XA.T @ A @ XA  # noqa: E731
    fit_r = replace(fit, A0=pr(fit.A0), A1=pr(fit.A1), A2=pr(fit.A2), D=XA.T @ fit.D, E=fit.E @ XA)
    Qr = jnp.einsum("ai,kab,bj->kij", XA, fixed.Q[0], XA)
    n = fixed.n_modes
    system = AeroelasticSystem.create(np.eye(n), np.diag(np.maximum(np.asarray(cm.omega2), 0)),
                                      np.asarray(fixed.k), np.asarray(Qr), float(fixed.b_ref),
                                      cond.rho_fixed)
    res = flutter.solve(system, jnp.linspace(60.0, float(cond.t[-1]), 60), "pk")
    onsets = [p for p in flutter.flutter_points(system, res)[0]
              if p.kind == "onset" and p.frequency_hz > 1.0]
    assert onsets
    for method, f in (("state-space", fit_r), ("pk", None)):
        out = jax.jit(evaluate_condition, static_argnames="method")(
            fixed, cm.omega2, Qr, f, fixed.t[0], fixed.mach[0], fixed.rho_fixed[0],
            fixed.v_ref[0], method)
        assert bool(out["found"]) and bool(out["converged"]), method
        assert float(out["speed"]) == pytest.approx(onsets[0].speed, rel=1e-8), method
        assert float(out["frequency_hz"]) == pytest.approx(onsets[0].frequency_hz, rel=1e-8)
