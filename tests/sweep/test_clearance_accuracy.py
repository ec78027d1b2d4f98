"""Issue 6 accuracy item: the coupled clearance path against the direct path (full FE of
aircraft plus stores), benchmarks/clearance_accuracy.py in its small mode (the heavy mixed
loading, 10 modes, DLM at Mach 0.8, sea level, p-k to 1.2 V_D), with the issue's tolerances:
damping of every paired branch within 0.005 below 1.2 V_D, steep onsets within 1 % in speed
and frequency. Full-mode figures: benchmarks/RESULTS.md."""

import importlib.util
import os
import sys

import numpy as np
import pytest

from jaxelastic.system import InputError

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def _module():
    path = os.path.join(ROOT, "benchmarks", "clearance_accuracy.py")
    spec = importlib.util.spec_from_file_location("clearance_accuracy", path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod  # its dataclass looks its module up
    spec.loader.exec_module(mod)
    return mod


@pytest.fixture(scope="module")
def bench():
    return _module()


@pytest.fixture(scope="module")
def small(bench):
    return bench.run(bench.SMALL_CONFIGURATIONS, **bench.SMALL)


def test_damping_curves_agree_below_1_2_vd(bench, small):
    (case,) = small["cases"]
    compared = [b for b in case["branches"] if b["compared"]]
    assert len(compared) >= 7  # every elastic branch (3 rigid-body ones may be real roots)
    assert min(b["mac"] for b in case["branches"]) > 0.9  # the pairing is unambiguous
    for b in compared:
        assert b["max_dg"] <= bench.G_TOL, b
        assert b["kind_mismatch"] == 0, b


def test_steep_onsets_agree_within_one_percent(bench, small):
    (case,) = small["cases"]
    steep = [x for x in case["crossings"] if x["kind"] == "steep"]
    assert steep, case["crossings"]  # the heavy mixed loading flutters below 1.2 V_D
    for x in steep:
        assert x["coupled_converged"] and x["direct_converged"], x
        assert abs(x["speed_diff"]) <= bench.STEEP_TOL, x
        assert abs(x["freq_diff"]) <= bench.STEEP_TOL, x
        assert x["sigma"] >= bench.STEEP_SIGMA
    assert bench.failures(small) == []


def test_mode_count_convergence_table(bench, small):
    (case,) = small["cases"]
    conv = case["convergence"]
    (row,) = conv["rows"]  # the small run's one count, its n_modes
    assert row["n"] == small["n_modes"] and row["rigid"]["branches"] >= 1
    assert row["band"]["branches"] == small["n_modes"] - 3  # every elastic branch is in the band
    # on the coarse grid too the coupled path follows the direct one at equal mode count
    assert row["band"]["coupled_direct"] <= bench.G_TOL
    # the truncation error of the 10-mode model against the 16-mode one is what marks branches
    t = [b["truncation"] for b in case["branches"] if b["truncation"] is not None]
    assert len(t) >= 7 and max(t) == pytest.approx(max(row["band"]["direct_ref"], row["rigid"]["direct_ref"]))
    for b in case["branches"]:
        assert b["converged"] == (b["truncation"] is not None and b["truncation"] <= bench.G_TOL)


def test_tolerance_is_held_on_converged_branches_only(bench):
    def result(converged):
        branch = dict(branch=0, frequency_hz=0.05, max_dg=0.0064, truncation=0.09 if not converged else 0.001,
                      converged=converged, kind_mismatch=0)
        return dict(cases=[dict(label="tanks", branches=[branch], crossings=[])])

    assert bench.failures(result(True)) == ["tanks: branch 0 max |dg| 0.0064"]
    assert bench.failures(result(False)) == []
    assert bench.unconverged(result(False)) == [
        "tanks: branch 0 (0.05 Hz) max |dg| 6.40e-03, truncation 9.00e-02"]
    assert bench.unconverged(result(True)) == []


def test_classical_pk_matches_the_library_root(bench):
    import jax.numpy as jnp
    from jaxelastic import flutter, models

    section = models.typical_section(a=-0.2, x_theta=0.1, mu=20.0, r2=0.24, sigma=0.4)
    speeds = jnp.linspace(0.2, 2.0, 4)
    r = flutter.solve(section, speeds)
    for b in range(2):
        s_lib = complex(r.s[b, -1])
        s, ok = bench.classical_pk(section, float(speeds[-1]), s_lib * (1 + 1e-3))
        assert ok and abs(s - s_lib) <= 1e-10 * abs(s_lib), (b, s, s_lib)


def test_classification_of_crossings(bench):
    V = np.linspace(100.0, 500.0, 401)
    steep = 2e-3 * (V - 300.0)                       # V_f dg/dV = 0.6
    shallow = 1e-4 * (V - 300.0)                     # 0.03
    hump = 0.004 - 4e-7 * (V - 350.0) ** 2           # up through zero at 250 m/s, down by 450
    assert bench.classify(V, steep, 300.0)[0] == "steep"
    assert bench.classify(V, shallow, 300.0)[0] == "shallow"
    kind, slope = bench.classify(V, hump, 250.0)
    assert kind == "hump" and slope == pytest.approx(8e-5, rel=1e-2)


def test_configuration_names_are_checked_against_the_catalog(bench):
    from jaxelastic.sweep.stores import load_catalog

    stations = ("S1", "S2", "S3", "S4")
    cat = load_catalog()
    assert bench.placement(cat, stations, bench.CONFIGURATIONS["all tanks full"]) == {
        "S1": "tank_full", "S2": "tank_full", "S3": "tank_full"}
    for name in bench.CONFIGURATIONS.values():  # all five are admitted by the shipped catalog
        bench.placement(cat, stations, name)
    with pytest.raises(InputError, match="configuration"):
        bench.placement(cat, stations, "S1=-,S2=-,S3=-,S4=tank_full")  # S4 takes no tank


def test_store_mode_count_option(bench):
    # a second comparison with other bases is its own RESULTS.md section, the default keeps B's
    assert bench.section_title(bench.TITLE, bench.N_MODES, bench.N_AIRCRAFT, bench.N_STORE_MODES) == bench.TITLE
    other = bench.section_title(bench.TITLE, 32, 96, 12)
    assert other != bench.TITLE and "32 modes" in other and "12 store modes" in other
    with pytest.raises(InputError, match="n_store_modes"):
        bench.Setup.build(n_store_modes=0)
    with pytest.raises(InputError, match="n_store_modes"):
        bench.main(["--only", "clean", "--n-store-modes", "0"])


def test_merge_joins_runs_of_one_configuration_each(bench):
    def run(label, elapsed, **over):
        r = {key: 1 for key in bench.MERGE_KEYS}
        r.update(over, cases=[dict(label=label)], elapsed_s=elapsed)
        return r

    merged = bench.merge_results([run("missiles only", 2.0), run("clean", 3.0)])
    assert [c["label"] for c in merged["cases"]] == ["clean", "missiles only"]  # CONFIGURATIONS order
    assert merged["elapsed_s"] == 5.0 and merged["n_modes"] == 1
    with pytest.raises(InputError, match="n_store_modes"):
        bench.merge_results([run("clean", 1.0), run("heavy mixed", 1.0, n_store_modes=6)])
    with pytest.raises(InputError, match="twice"):
        bench.merge_results([run("clean", 1.0), run("clean", 1.0)])
