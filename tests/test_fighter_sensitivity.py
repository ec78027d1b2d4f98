"""Fighter and control-gain flutter sensitivities against Richardson-extrapolated central
differences (issue 7): every parameter kind to 1e-6 relative, fictitious masses by the
absolute criterion (1e-9 V_f and 1e-9 omega_f per unit ln M_F, with the floor of the
difference estimate asserted below it).

Reduced fighter (stated in docs/sensitivity.md): 12 fictitious-mass aircraft modes and 6
coupled modes (3 rigid), store aerodynamics neglected, a half-full tank at S2 and the heavy
missile at S4 (the critical station), so that one compiled build serves every kind: store
mass, pitch and roll inertia, CG offset, attachment springs (translational, roll and the
overdetermined pitch connection), tank fuel, aircraft fuel, wing torsion, fictitious masses.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic.flutter import flutter_point
from jaxelastic.models.fighter_build import fighter_build
from jaxelastic.sensitivity import flutter_sensitivities, sensitivity_table
from jaxelastic.sensitivity_command import FLAP_LOOP, fighter_problem, flap_build
from jaxelastic.system import InputError

STORES = {"S2": "tank_half", "S4": "heavy_missile"}
STATIONS = "none,tank_half,none,heavy_missile"
N_MODES, N_AIRCRAFT = 6, 12
SPEEDS = np.linspace(250.0, 350.0, 5)
RELATIVE = ("S4.mass", "S4.I_pitch", "S4.I_roll", "S4.x_cg", "S4.k_trans", "S4.k_roll",
            "S2.k_pitch", "S2.fuel", "S2.mass", "wing_fuel", "wing_torsion")


def richardson(f, h):
    """Central difference at 0 extrapolated from steps h and h/2 (error O(h^4))."""
    return (4 * (f(h / 2) - f(-h / 2)) / h - (f(h) - f(-h)) / (2 * h)) / 3


@pytest.fixture(scope="module")
def fighter_case():
    # the command's cached build, which the example test below reuses (one compilation)
    build, p0 = fighter_problem(tuple(STATIONS.split(",")), 0.8, N_MODES, N_AIRCRAFT)
    (sens,) = flutter_sensitivities(build, p0, SPEEDS)
    V = jnp.asarray(SPEEDS)

    @jax.jit
    def point(p):
        fp = flutter_point(build, p, V, branch=sens.branch)
        return jnp.stack([fp.speed, fp.frequency])

    jp = {k: jnp.asarray(v) for k, v in p0.items()}
    return build, p0, sens, point, jp


def test_build_is_fighter_system_and_table_sorted(fighter_case):
    """At the defaults the differentiable build is fighter_system's system: the same coupled
    frequencies and the same GAF among the elastic modes up to the signs of the mode shapes
    (the rigid-body modes are a degenerate triple: any basis of it is theirs)."""
    from scipy.linalg import eigh

    from jaxelastic.models.fighter_system import fighter_system

    build, p0, sens, _, _ = fighter_case
    a = fighter_system(stores=STORES, n_modes=N_MODES, n_aircraft=N_AIRCRAFT)
    b = jax.jit(build)(p0)
    wa = eigh(np.asarray(a.K), np.asarray(a.M), eigvals_only=True)
    wb = eigh(np.asarray(b.K), np.asarray(b.M), eigvals_only=True)
    np.testing.assert_allclose(wb[3:], wa[3:], rtol=1e-9)
    Qa, Qb = np.asarray(a.Q)[:, 3:, 3:], np.asarray(b.Q)[:, 3:, 3:]
    np.testing.assert_allclose(np.abs(Qb), np.abs(Qa), rtol=1e-7, atol=1e-9 * np.abs(Qa).max())
    assert sens.mode == "reverse" and set(sens.names) == set(p0)
    n = np.abs(sens.normalised_speed)[sens.order()]
    assert np.all(np.diff(n) <= 0)
    assert sensitivity_table(sens, limit=3).count("\n") == 4
    # heavier and more pitch inertia at the outboard station: the classic store trends
    assert sens.normalised_speed[sens.names.index("S4.I_pitch")] < 0


@pytest.mark.parametrize("name", RELATIVE)
def test_parameter_kinds_equal_richardson(fighter_case, name):
    """dV_f/dp and domega_f/dp of each kind equal Richardson differences (relative steps
    1e-2 and 5e-3; absolute 1 cm for the CG offset) to 1e-6 relative. The step: the
    difference's floor is the flutter point's convergence jitter divided by the step; with
    steps of 1e-3 the smaller derivatives sat at that floor (wing_fuel, d ln V_f / d ln p =
    0.013, disagreed by 1.03e-6), and the O(h^4) truncation at 1e-2 is far below 1e-6."""
    _, p0, sens, point, jp = fighter_case
    v0 = p0[name]
    step = 1e-2 if name.endswith("x_cg") else 1e-2 * v0
    fd = richardson(lambda t: np.asarray(point({**jp, name: jnp.asarray(v0 + t)})), step)
    i = sens.names.index(name)
    assert sens.d_speed[i] == pytest.approx(fd[0], rel=1e-6)
    assert sens.d_frequency[i] == pytest.approx(fd[1], rel=1e-6)


@pytest.mark.parametrize("name", ("S4.MF", "S4.JF"))
def test_fictitious_mass_absolute_criterion(fighter_case, name):
    """d V_f / d ln M_F and d omega_f / d ln M_F equal three-level Richardson differences
    (base step 0.2 in ln M_F, error O(h^6)) to 1e-9 V_f and 1e-9 omega_f (the structures
    issue's absolute criterion, carried over to the flutter speed). The floor of the
    estimate: rounding, (64/h3 + 20/h2 + 1/h1)/45 times the jitter of (V_f, omega_f) under
    1e-13 perturbations of ln M_F, plus the spread between the estimates from base steps 0.4
    and 0.2. The frequency's floor is asserted below the criterion. The speed's is not: the
    flutter point's convergence jitter puts it at 0.5-1.5e-9 V_f in this model (measured: S4.MF
    below 1e-9 at base step 0.2; S4.JF 1.13e-9; at base step 0.1 1.48e-9 and 1.06e-9, the
    rounding part 5e-10 and 3e-10), so the speed's agreement is resolved to that floor,
    which is asserted below 1e-8 V_f and stated in the failure message."""
    _, p0, sens, point, jp = fighter_case
    v0 = p0[name]
    cache = {}

    def ev(t):
        # float(): a NumPy scalar would make a strongly typed argument where the fixture's
        # are weak, and recompile ``point`` (about 30 s per test)
        if t not in cache:
            cache[t] = np.asarray(point({**jp, name: jnp.asarray(float(v0 * np.exp(t)))}))
        return cache[t]

    def central(h):
        return (ev(h) - ev(-h)) / (2 * h)

    def rich3(h):
        r1 = (4 * central(h / 2) - central(h)) / 3
        r2 = (4 * central(h / 4) - central(h / 2)) / 3
        return (16 * r2 - r1) / 15

    w0 = ev(0.0)
    fd, coarse = rich3(0.2), rich3(0.4)
    jitter = np.max([np.abs(ev(d) - w0) for d in (-1e-13, 1e-13)], axis=0)
    rounding = (64 / 0.05 + 20 / 0.1 + 1 / 0.2) / 45 * jitter / w0
    floor = rounding + np.abs(fd - coarse) / w0
    assert floor[1] < 1e-9 and floor[0] < 1e-8, (floor, rounding)
    i = sens.names.index(name)
    ad = v0 * np.array([sens.d_speed[i], sens.d_frequency[i]])
    assert np.all(np.abs(ad) / w0 > 1e-7)  # small, but resolved
    assert np.all(np.abs(ad - fd) / w0 <= 1e-9), (ad, fd, floor)


def test_control_gain_sensitivity_equals_richardson_and_state_space():
    """The closed-loop flutter speed of the flap section (servo term in the p-k flutter
    matrix) through the sensitivity API: d V_f / d G and the actuator's frequency and
    damping equal Richardson differences (relative steps 1e-2 and 5e-3) to 1e-6. (The p-k
    d V_f / d G against the closed-loop state space is tests/ase/test_servo.py's.)"""
    speeds = np.linspace(100.0, 450.0, 15)
    (sens,) = flutter_sensitivities(flap_build, dict(FLAP_LOOP), speeds)
    V = jnp.asarray(speeds)
    point = jax.jit(lambda p: flutter_point(flap_build, p, V, branch=sens.branch).speed)
    jp = {k: jnp.asarray(v) for k, v in FLAP_LOOP.items()}
    for name, v0 in FLAP_LOOP.items():
        fd = richardson(lambda t: float(point({**jp, name: jnp.asarray(v0 + t)})), 1e-2 * v0)
        assert sens.d_speed[sens.names.index(name)] == pytest.approx(fd, rel=1e-6), name
    with pytest.raises(InputError, match="^params"):
        flap_build({"gain": 1.0})


def test_bad_fighter_input():
    with pytest.raises(InputError, match="^stores"):
        fighter_build({})
    with pytest.raises(InputError, match="^stores"):
        fighter_build({"S5": "bomb"})
    from jaxelastic.cli import main

    assert main(["sensitivity", "--model", "fighter", "--stores", "none,none,none,none"]) == 2
    assert main(["sensitivity", "--model", "goland", "--stores", "none,none,none,bomb"]) == 2


def test_example_small(fighter_case, capsys):
    """examples/fighter_sensitivity.py --small (reduced model) on the heavy missile at S4
    with the half tank at S2 (the fixture's build, so nothing is compiled again): every
    parameter, the refined flutter point equals the sweep's onset and the fixture's, rows
    sorted by influence, the summed-by-kind figures add up the rows."""
    import importlib.util
    import json
    import pathlib

    path = pathlib.Path(__file__).resolve().parents[1] / "examples" / "fighter_sensitivity.py"
    spec = importlib.util.spec_from_file_location("fighter_sensitivity_example", path)
    ex = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(ex)
    _, p0, sens, _, _ = fighter_case
    assert ex.main(["--small", "--json", "--limit", "5", "--stores", STATIONS]) == 0
    doc = json.loads(capsys.readouterr().out.splitlines()[-1])
    (pt,) = doc["points"]
    assert pt["speed"] == pytest.approx(doc["onsets"][0], rel=1e-8)
    assert pt["speed"] == pytest.approx(sens.speed, rel=1e-12)
    rows = pt["sensitivities"]
    assert {r["parameter"] for r in rows} == set(p0)
    s = [abs(r["dlnV_dlnp"]) for r in rows]
    assert s == sorted(s, reverse=True)
    kinds = {}
    for r in rows:
        k = r["parameter"].split(".", 1)[-1]
        kinds[k] = kinds.get(k, 0.0) + r["dlnV_dlnp"]
    for k, v in kinds.items():
        assert doc["by_kind"][0][k][0] == pytest.approx(v, rel=1e-12, abs=1e-15)
