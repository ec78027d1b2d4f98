"""Strip theory: exact span integration, FE-consistent mode interpolation, Goland flutter.

Reference figures: ``tests/references/goland_wing.json`` (Goland 1945; Patil, Hodges and
Cesnik 2000, Tables 1-2). The polynomial checks integrate products of polynomials exactly
with numpy's ``Polynomial.integ``, independently of the Gauss rule in ``aero/strip.py``.
"""

import json
from dataclasses import replace
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg
import scipy.optimize
from numpy.polynomial import Polynomial as P

import jaxelastic  # noqa: F401
from jaxelastic import InputError, flutter
from jaxelastic.aero import strip_flap_gaf, strip_gaf, strip_modes
from jaxelastic.models import (
    goland,
    goland_system,
    nodal_bending_torsion,
    strip_system,
    theodorsen_gaf,
    with_section_properties,
)
from jaxelastic.aero.theodorsen import theodorsen
from jaxelastic.models.uniform_wing import GOLAND

REFERENCES = Path(__file__).resolve().parents[1] / "references"

# Three "modes" on a non-uniform mesh, each exactly representable by the element
# interpolation (cubic bending, linear twist): (w, alpha) polynomials in y.
Y = np.array([0.0, 0.7, 1.9, 3.0])
MODES = [(P([0, 0, 0, 1]), P([0])),          # w = y^3
         (P([0]), P([1, 1])),                # alpha = 1 + y
         (P([1, -0.5, 0.2]), P([0.3, -0.1]))]  # coupled
K = np.array([0.0, 0.05, 0.4, 1.3, 6.0])
# Goland sizes shared by the tests below, so FE, modes and GAF compile once.
N_MODES, N_E = 6, 8


def nodal(modes):
    w = np.array([[m[0](y) for m in modes] for y in Y])
    s = np.array([[m[0].deriv()(y) for m in modes] for y in Y])
    t = np.array([[m[1](y) for m in modes] for y in Y])
    return w, s, t


def section(k, b, a, c, b_ref):
    kl = k * b / b_ref
    return np.asarray(theodorsen_gaf(kl, theodorsen(kl), a, c, b))


def exact_gaf(b, a, b_ref, lo=None, hi=None, hinge=None):
    """sum over elements of int Phi_i^T S_e Phi_j (or Phi_i^T S_e[:2, 2] for a flap), exact."""
    n = len(MODES)
    out = np.zeros((K.size, n, n if hinge is None else 1), dtype=complex)
    for e in range(len(Y) - 1):
        y0, y1 = Y[e], Y[e + 1]
        if lo is not None:
            y0, y1 = max(y0, lo), min(y1, hi)
            if y1 <= y0:
                continue
        S = section(K, b[e], a[e], 1.0 if hinge is None else hinge, b_ref)
        phi = [(-m[0], m[1]) for m in MODES]  # (h, alpha), h positive down
        for i in range(n):
            for r in range(2):
                if hinge is not None:
                    integral = phi[i][r].integ()(y1) - phi[i][r].integ()(y0)
                    out[:, i, 0] += S[:, r, 2] * integral
                    continue
                for j in range(n):
                    for c in range(2):
                        prod = (phi[i][r] * phi[j][c]).integ()
                        out[:, i, j] += S[:, r, c] * (prod(y1) - prod(y0))
    return out


def test_polynomial_modes_integrated_exactly_tapered():
    """Consistent interpolation + 4-point Gauss is exact for the element polynomials,
    per-element semichord and elastic axis, local k = k b / b_ref."""
    b, a = np.array([0.9, 0.7, 0.5]), np.array([-0.3, -0.2, -0.1])
    Q = np.asarray(strip_gaf(K, *nodal(MODES), Y, b, a, 0.8))
    ref = exact_gaf(b, a, 0.8)
    np.testing.assert_allclose(Q, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    # uniform section, scalar properties: rigid plunge of the third mode's constant part
    Qu = np.asarray(strip_gaf(K, *nodal(MODES), Y, np.full(3, 0.6), np.full(3, -0.25), 0.6))
    np.testing.assert_allclose(Qu, exact_gaf(np.full(3, 0.6), np.full(3, -0.25), 0.6),
                               rtol=0, atol=1e-13 * np.abs(Qu).max())


def test_flap_column_over_partial_elements():
    b, a = np.array([0.9, 0.7, 0.5]), np.array([-0.3, -0.2, -0.1])
    for lo, hi in ((0.4, 2.5), (1.0, 1.5), (0.0, 3.0)):
        Qc = np.asarray(strip_flap_gaf(K, *nodal(MODES), Y, b, a, 0.6, lo, hi, 0.8))
        ref = exact_gaf(b, a, 0.8, lo, hi, hinge=0.6)
        np.testing.assert_allclose(Qc, ref, rtol=0, atol=1e-13 * np.abs(ref).max())
    # a flap over the whole span on a rigid unit plunge/pitch equals the section column x span
    rigid = [(P([1]), P([0])), (P([0]), P([1]))]
    w = np.array([[m[0](y) for m in rigid] for y in Y])
    t = np.array([[m[1](y) for m in rigid] for y in Y])
    Qc = np.asarray(strip_flap_gaf(K, w, 0 * w, t, Y, 0.5, -0.2, 0.6, 0.0, 3.0, 0.5))
    S = section(K, 0.5, -0.2, 0.6, 0.5)[:, :2, 2]
    np.testing.assert_allclose(Qc[:, :, 0], 3.0 * S * np.array([-1.0, 1.0]), rtol=1e-13,
                               atol=1e-15)


def test_interpolated_modes_reproduce_fe_mass_matrix():
    """int m (h + d alpha)_i (h + d alpha)_j + J_cg alpha_i alpha_j dy over the strips (with
    h = -u_z, alpha = +theta_y) equals phi^T M phi of the bending-torsion part of the FE
    modes: the strip interpolation is the FE one and the twist sign is Theodorsen's."""
    wing = goland(n_elements=N_E, n_modes=N_MODES)
    phi = wing.modes.phi
    w, s, t = nodal_bending_torsion(wing, phi)
    Phi, weight = strip_modes(w, s, t, wing.nodes[:, 1])
    d = (GOLAND["cg"] - GOLAND["elastic_axis"]) * GOLAND["chord"]
    m, j_cg = GOLAND["m"], GOLAND["I_alpha"] - GOLAND["m"] * d**2
    cg = Phi[:, :, 0] + d * Phi[:, :, 1]
    strip_mass = (np.einsum("eg,egi,egj->ij", weight, cg, cg) * m
                  + j_cg * np.einsum("eg,egi,egj->ij", weight, Phi[:, :, 1], Phi[:, :, 1]))
    oop = np.zeros(wing.K.shape[0], dtype=bool)
    oop[[wing.fe.retained.index(6 * n + c) for n in range(1, N_E + 1) for c in (2, 3, 4)]] = True
    Pm = np.where(oop[:, None], np.asarray(phi), 0.0)
    fe_mass = Pm.T @ np.asarray(wing.M) @ Pm
    np.testing.assert_allclose(strip_mass, fe_mass, rtol=0, atol=1e-12)
    # not vacuous: 5 of the 6 mass-normalised modes are pure bending-torsion (all their mass in
    # these DOFs), one is in-plane (none); a ">= 5" on the trace failed on rounding (5 - 2e-15)
    np.testing.assert_allclose(np.sort(np.diag(fe_mass)), [0, 1, 1, 1, 1, 1], rtol=0, atol=1e-10)


def test_section_properties_rebuild_equals_builder():
    base = goland(n_elements=N_E, n_modes=N_MODES)
    new = with_section_properties(base, EI=1.1e7, GJ=1.5e6, m=30.0, I_alpha=9.0)
    ref = goland(n_elements=N_E, n_modes=N_MODES, EI=1.1e7, GJ=1.5e6, m=30.0, I_alpha=9.0)
    # chordwise/axial filler stiffnesses scale with EI in the builder and are kept here;
    # they only move the decoupled in-plane modes, so compare bending-torsion DOFs
    oop = [ref.fe.retained.index(6 * n + c) for n in range(1, N_E + 1) for c in (2, 3, 4)]
    np.testing.assert_allclose(new.K[np.ix_(oop, oop)], ref.K[np.ix_(oop, oop)], rtol=1e-13)
    np.testing.assert_allclose(new.M, ref.M, rtol=1e-13, atol=1e-12)


def test_flap_lift_does_positive_work_on_upward_bending():
    """Steady (k = 0) trailing-edge-down flap lifts the wing: the generalized force on the
    first bending mode has the sign of the mode's upward deflection over the flap."""
    s = goland_system(N_MODES, N_E, flaps=[(3.048, 6.096, 0.8)])
    assert s.Q_hc.shape == (s.k.size, N_MODES, 1) and np.all(np.asarray(s.M_hc) == 0)
    assert float(s.k[0]) == 0.0
    wing = goland(n_elements=N_E, n_modes=N_MODES)
    w, _, _ = nodal_bending_torsion(wing, wing.modes.phi)
    outboard = np.asarray(w)[N_E // 2:, 0].sum()
    assert float(s.Q_hc[0, 0, 0].real) * outboard > 0
    assert float(s.Q_hc[0, 0, 0].imag) == 0.0


# ---------------------------------------------------------------- Goland flutter, gradient

SPEEDS = jnp.linspace(100.0, 180.0, 33)


def _as_is(system):
    return system


def _speed(GJ, n_elements):
    p = flutter.flutter_point(_as_is, goland_system(N_MODES, n_elements, GJ=GJ), SPEEDS)
    return p.speed, (p.frequency, p.found, p.converged)


@pytest.fixture(scope="module")
def speed_and_grad():
    """One compiled flutter point (shapes depend on n_modes only) for every size and step."""
    return jax.value_and_grad(_speed, has_aux=True)


@pytest.fixture(scope="module")
def reference():
    data = json.loads((REFERENCES / "goland_wing.json").read_text())
    return next(r for r in data["results"] if r["method"] == "exact solution, strip theory")


def test_reference_inputs_are_the_preset():
    data = json.loads((REFERENCES / "goland_wing.json").read_text())["inputs_SI"]
    assert (data["semi_span_m"], data["chord_m"], data["EI_N_m2"], data["GJ_N_m2"]) == (
        GOLAND["span"], GOLAND["chord"], GOLAND["EI"], GOLAND["GJ"])
    assert (data["mass_per_length_kg_m"], data["I_alpha_about_EA_kg_m"]) == (
        GOLAND["m"], GOLAND["I_alpha"])


@pytest.fixture(scope="module")
def goland_points(speed_and_grad):
    """Flutter (V [m/s], omega [rad/s]) of the 6-mode strip system with 8 and 16 elements."""
    out = {}
    for n_e in (8, 16):
        (V, (w, found, converged)), _ = speed_and_grad(GOLAND["GJ"], n_e)
        assert bool(found) and bool(converged)
        out[n_e] = np.array([float(V), float(w)])
    return out


def test_goland_flutter_matches_published_and_converges(goland_points, reference):
    """6 modes, 8 and 16 elements: within 1 % / 1.5 % of 137.2 m/s, 70.7 rad/s, and the
    16-element values converged: with the second-order convergence in element size of
    docs/strip-theory.md's table, their error estimate |V_16 - V_8| / 3 is below 0.1 %."""
    for V, w in goland_points.values():
        assert V == pytest.approx(reference["flutter_speed_m_s"], rel=0.01)
        assert w == pytest.approx(reference["flutter_frequency_rad_s"], rel=0.015)
    err = np.abs(goland_points[16] - goland_points[8]) / 3
    assert np.all(err < 1e-3 * goland_points[16])


def exact_goland_flutter():
    """Goland's exact solution of the continuous beam with strip theory (no FE, no modes).

    Per unit span, h down, alpha nose up, harmonic at omega, q = rho V^2 / 2 and the
    sectional GAF S(k) of theodorsen_gaf (k = omega b / V), primes d/dy:
    EI h'''' = omega^2 (m h + S_a alpha) + q (S_hh h + S_ha alpha),
    GJ alpha'' = -omega^2 (S_a h + I_alpha alpha) - q (S_ah h + S_aa alpha), S_a = m d;
    clamped root, free tip (h'' = h''' = alpha' = 0): the determinant of the tip block of
    the transfer matrix expm(A span) vanishes; fsolve on its real and imaginary parts."""
    g = GOLAND
    b, a = g["chord"] / 2, 2 * g["elastic_axis"] - 1
    m, d = g["m"], (g["cg"] - g["elastic_axis"]) * g["chord"]

    def det(x):
        V, w = x
        k = np.array([w * b / V])
        Sq = section(k, b, a, 1.0, b)[0] * 0.5 * g["rho"] * V**2
        A = np.zeros((6, 6), complex)
        A[0, 1] = A[1, 2] = A[2, 3] = A[4, 5] = 1.0
        A[3, 0], A[3, 4] = (w * w * m + Sq[0, 0]) / g["EI"], (w * w * m * d + Sq[0, 1]) / g["EI"]
        A[5, 0] = -(w * w * m * d + Sq[1, 0]) / g["GJ"]
        A[5, 4] = -(w * w * g["I_alpha"] + Sq[1, 1]) / g["GJ"]
        D = np.linalg.det(scipy.linalg.expm(A * g["span"])[np.ix_([2, 3, 5], [2, 3, 5])])
        return [D.real, D.imag]

    x, _, ier, msg = scipy.optimize.fsolve(det, [137.0, 70.0], xtol=1e-12, full_output=True)
    assert ier == 1, msg
    return x


def test_fe_strip_converges_to_exact_continuous_solution(goland_points):
    """The FE + modal strip system, Richardson-extrapolated from 8 and 16 elements (second
    order), equals Goland's exact continuous solution of the same equations to 1e-4; that
    exact solution is 136.95 m/s, 70.02 rad/s: 0.18 % and 0.96 % below the published
    137.2 m/s and 70.7 rad/s (docs/strip-theory.md discusses the difference)."""
    exact = exact_goland_flutter()
    np.testing.assert_allclose(exact, [136.950, 70.018], rtol=1e-5)
    extrapolated = goland_points[16] + (goland_points[16] - goland_points[8]) / 3
    np.testing.assert_allclose(extrapolated, exact, rtol=1e-4)


def test_flutter_speed_gradient_wrt_GJ_matches_richardson(speed_and_grad):
    """jax.grad through FE modes (eigh JVP rule), strip GAFs and the implicit flutter-point
    rule equals a Richardson-extrapolated central difference to 1e-6 relative."""
    GJ0 = GOLAND["GJ"]
    (_, _), g = speed_and_grad(GJ0, 8)

    def f(x):
        return float(speed_and_grad(x, 8)[0][0])

    h = 1e-3 * GJ0
    d1 = (f(GJ0 + h) - f(GJ0 - h)) / (2 * h)
    d2 = (f(GJ0 + h / 2) - f(GJ0 - h / 2)) / h
    fd = (4 * d2 - d1) / 3
    assert float(g) == pytest.approx(fd, rel=1e-6)
    assert float(g) > 0  # a stiffer torsion spring raises the flutter speed


def wing():
    return goland(n_elements=N_E, n_modes=N_MODES)


BENT = np.array([[0.6, y, 0.02 * y * y] for y in np.linspace(0.0, 6.096, N_E + 1)])


@pytest.mark.parametrize("call, field", [
    (lambda: strip_system(wing(), n_modes=0), "n_modes"),
    (lambda: strip_system(wing(), k=[0.0, 0.5, 0.2]), "k"),
    (lambda: strip_system(wing(), rho=-1.0), "rho"),
    (lambda: goland_system(N_MODES, N_E, flaps=[(5.0, 7.0, 0.8)]), "flaps"),
    (lambda: goland_system(N_MODES, N_E, flaps=[(1.0, 2.0, 0.2)]), "flaps"),
    (lambda: goland_system(N_MODES, N_E, flaps=[(1.0, 2.0)]), "flaps"),
    (lambda: goland_system(N_MODES, N_E, wingspan=3.0), "wingspan"),
    (lambda: with_section_properties(wing(), GJ=-1.0), "GJ"),
    (lambda: with_section_properties(wing(), I_alpha=0.5), "I_alpha"),
    (lambda: jax.grad(lambda s: goland_system(N_MODES, N_E, span=s).Q.real.sum())(6.0), "span"),
    (lambda: strip_system(replace(wing(), nodes=BENT)), "wing"),
])
def test_bad_input_names_the_field(call, field):
    with pytest.raises(InputError, match=f"^{field}"):
        call()
