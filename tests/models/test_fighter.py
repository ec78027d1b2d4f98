"""Tests of the built-in fighter and its store catalog: realism, coupled vs direct frequencies
and mode shapes (seed 000 Table 1 style), and derivatives of coupled frequencies."""

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import scipy.linalg

import jaxelastic  # noqa: F401
from jaxelastic import InputError
from jaxelastic.models.fighter import fighter
from jaxelastic.models.stores import CATALOG, clamped_modes, store_fe
from jaxelastic.structure.coupling import (aircraft_modes, couple, couple_indices,
                                           coupled_modes, physical_matrices, store_catalog,
                                           store_modes, store_with_mass)
from jaxelastic.structure.modes import normal_modes

N_A = 48  # retained aircraft modes (3 rigid-body), 28 fictitious-mass DOFs on 4 stations
N_ELASTIC = 10
CONFIGS = {
    "clean": {},
    "mixed (tank, bomb overdetermined)": {"S1": "tank_full", "S2": "bomb",
                                          "S3": "heavy_missile", "S4": "light_missile"},
    "half tank (mass variant), stub": {"S1": "tank_half", "S3": "stub_pylon"},
    "outboard": {"S3": "bomb", "S4": "light_missile"},
}


def frequencies_and_shapes(K, M, n):
    w, V = scipy.linalg.eigh(np.array(K), np.array(M), subset_by_index=[0, n - 1])
    return np.sqrt(np.maximum(w, 0.0)) / (2 * np.pi), V


def mac(a, b, M):
    return (a @ M @ b) ** 2 / ((a @ M @ a) * (b @ M @ b))


@pytest.fixture(scope="module", params=["symmetric", "antisymmetric"])
def setup(request):
    f = fighter(antisymmetric=request.param == "antisymmetric")
    ac = aircraft_modes(f.K, f.M, f.stations, None, N_A, rigid=jnp.asarray(f.rigid))
    return f, ac


def test_fighter_is_realistic():
    f = fighter()
    assert 10e3 <= 2 * f.mass <= 12e3
    md = normal_modes(f.K, f.M, 6, rigid=jnp.asarray(f.rigid))
    assert md.n_rigid == 3
    # first elastic mode is the symmetric wing bending, near 7 Hz
    assert 6.5 <= float(md.frequencies_hz[3]) <= 7.5
    empty = fighter(fuselage_fuel=0.0, wing_fuel=0.0)
    np.testing.assert_allclose(f.mass - empty.mass, 1300.0 + 400.0, rtol=1e-12)
    assert fighter(antisymmetric=True).rigid.shape[1] == 3


def test_coupled_versus_direct_first_ten_elastic_modes(setup):
    """Seed 000 Table 1: coupled (Eq. 12) vs direct FE frequencies within 0.5 %, MAC >= 0.99
    of recovered (Eq. 8) vs direct mode shapes, 48 aircraft modes + 6 per store."""
    f, ac = setup
    n = 3 + N_ELASTIC
    # all configurations with the symmetric BC; the antisymmetric BC on the mixed one
    # (examples/store_coupling.py tabulates all of them for both)
    configs = CONFIGS if f.symmetry == "symmetric" else {
        k: v for k, v in CONFIGS.items() if k.startswith("mixed")}
    # one padded catalog (store matrices do not depend on the station), one compiled solve
    names = ("tank_full", "tank_half", "bomb", "heavy_missile", "light_missile", "stub_pylon")
    fe0 = {c: store_fe(c, f.hard_points["S1"]) for c in names}
    full = clamped_modes(fe0["tank_full"])
    sm0 = {c: (store_with_mass(full, fe0[c].M) if c == "tank_half"  # mass variant (Eq. 11)
               else clamped_modes(fe0[c])) for c in names}
    cat = store_catalog(sm0)
    solve = jax.jit(lambda i: coupled_modes(couple_indices(ac, cat, i), n))
    n_air, n_b = f.fe.n_dof, cat.n_internal
    for name, config in configs.items():
        idx = jnp.array([cat.index(config.get(st.name, "none")) for st in f.stations])
        cm = solve(idx)
        fes = {s: store_fe(c, f.hard_points[s]) for s, c in config.items()}
        Kp, Mp = physical_matrices(f.K, f.M, f.stations,
                                   {s: (fes[s].K, fes[s].M, sm0[c]) for s, c in config.items()})
        fd, V = frequencies_and_shapes(Kp, Mp, n)
        fc = np.array(cm.frequencies_hz)
        err = np.abs(fc[3:] - fd[3:]) / fd[3:]
        assert err.max() < 5e-3, (name, err)
        # recovered shapes: aircraft rows, then the loaded stations' store rows
        rows = np.concatenate([np.arange(n_air)] + [n_air + k * n_b + np.arange(n_b)
                              for k, st in enumerate(f.stations) if st.name in config])
        S = np.array(cm.shapes)[rows]
        Mp = np.array(Mp)
        macs = [mac(S[:, i], V[:, i], Mp) for i in range(3, n)]
        assert min(macs) >= 0.99, (name, macs)


@pytest.fixture(scope="module")
def gradient_setup():
    f = fighter()
    heavy = store_fe("heavy_missile", f.hard_points["S3"])
    # store mass parameter: the lumped body masses scale with theta (M linear in theta)
    from dataclasses import replace
    from jaxelastic.structure.fe import matrices
    fe0 = replace(heavy.fe, masses=replace(heavy.fe.masses, mass=0 * heavy.fe.masses.mass))
    M_nolumped = matrices(fe0)[1]
    dM = heavy.M - M_nolumped
    # pylon stiffness parameter: attachment springs scale with theta (K linear in theta)
    fe1 = replace(heavy.fe, springs=replace(heavy.fe.springs, stiffness=0 * heavy.fe.springs.stiffness))
    dK = heavy.K - matrices(fe1)[0]
    # an overdetermined bomb inboard; this configuration's first ten elastic modes are
    # separated by >= 1.9 % (a close pair, e.g. tank + heavy missile with 0.3 %, has
    # curvature ~ 1/gap that no central-difference step resolves above rounding noise)
    bomb = store_fe("bomb", f.hard_points["S1"])
    return f, heavy, M_nolumped, dM, dK, bomb


def fitted_slope(fun, x, h, n=41, degree=6):
    """Slope at ``x`` of the least-squares polynomial of ``degree`` through ``fun`` at ``n``
    points on ``[x - h, x + h]``. A derivative reference that averages rounding noise: the
    coupled frequencies carry about 1e-8 rad/s of it (3e-10 relative, measured on the heavy
    missile's first elastic mode: residual of this fit), which a three-point central difference
    at step h/4 amplifies to about 1e-6 of the slope; the truncation error is O(h^6)."""
    t = np.linspace(-h, h, n)
    values = np.array([fun(x + ti) for ti in t])
    return np.polynomial.polynomial.polyfit(t / h, values, degree)[1] / h


def test_gradients_store_mass_and_pylon_stiffness(gradient_setup):
    """d omega / d theta for theta = (store mass scale, pylon spring scale) of the heavy
    missile, forward mode through clamped store modes (eigh rule), rigid extrapolation,
    coupling and the coupled eigenproblem, equal a least-squares polynomial slope
    (:func:`fitted_slope`) to 1e-6."""
    f, heavy, M0, dM, dK, bomb = gradient_setup
    ac = aircraft_modes(f.K, f.M, f.stations, None, N_A, rigid=jnp.asarray(f.rigid))
    bomb_modes = clamped_modes(bomb)

    def omega(theta):
        K = heavy.K - dK + theta[1] * dK
        sm = store_with_mass(store_modes(K, heavy.M, heavy.interface, 6), M0 + theta[0] * dM)
        return jnp.sqrt(coupled_modes(couple(ac, {"S1": bomb_modes, "S3": sm}), 13).omega2[3:])

    jac = np.array(jax.jit(jax.jacfwd(omega))(jnp.ones(2)))
    jitted = jax.jit(omega)
    scale = np.array(jitted(jnp.ones(2)))
    # steps: the store mass moves the closest pair (1.9 %) faster than the pylon springs do
    for p, h in ((0, 0.01), (1, 0.05)):
        e = np.eye(2)[p]
        fd = fitted_slope(lambda t: np.array(jitted(jnp.ones(2) + (t - 1.0) * e)), 1.0, h)
        assert np.all(np.abs(jac[:, p] - fd) <= 1e-6 * np.abs(fd) + 1e-9 * scale), (p, jac, fd)
        assert np.max(np.abs(jac[:, p]) / scale) > 1e-3  # the parameter matters


LD = np.longdouble  # x86-64 80-bit extended precision (eps 1.1e-19), checked in the test


def refined_eigenpairs(A, B, X, iters=3, cluster_rtol=1e-12):
    """Iterative refinement of a full eigen-decomposition of the pencil (A, B) in extended
    precision: Ogita and Aishima, Japan J. Indust. Appl. Math. 35 (2018) 1007-1035, written
    with B-inner products (first order in E of X (I + E): (I + E)^T X^T B X (I + E) = I and
    (I + E)^T X^T A X (I + E) diagonal). R = I - X^T B X, S = X^T A X,
    lambda_i = s_ii / (1 - r_ii), E_ij = (s_ij + lambda_j r_ij) / (lambda_j - lambda_i),
    E_ii = r_ii / 2, and E_ij = r_ij / 2 inside a cluster (|lambda_i - lambda_j| <=
    cluster_rtol max |lambda|), whose subspace converges but not its individual vectors.
    Converges quadratically from a float64 solution. Returns (lambda, X, clustered pairs)."""
    eye = np.eye(X.shape[1], dtype=LD)
    for _ in range(iters):
        R = eye - X.T @ (B @ X)
        S = X.T @ (A @ X)
        lam = np.diag(S) / (1 - np.diag(R))
        gap = lam[None, :] - lam[:, None]
        close = np.abs(gap) <= cluster_rtol * np.abs(lam).max()
        E = np.where(close, R / 2, (S + lam[None, :] * R) / np.where(close, 1, gap))
        X = X + X @ E
    order = np.argsort(lam)
    return lam[order], X[:, order], (int(close.sum()) - len(lam)) // 2


def coupled_frequencies_extended(f, stores, fes, n_aircraft, n_out):
    """Coupled natural frequencies [rad/s] as a function of x = ln(M_F / M_F0), evaluated in
    extended precision by an independent route: the fictitious-mass aircraft modes (Eq. 1)
    and the coupled eigenproblem refined from float64 solutions, the coupled matrices formed
    as T^T M_phys T and T^T K_phys T (Eq. 8 basis on the assembled physical model) instead
    of the library's blockwise Eqs. (9)-(14). Store modes, R and the FE matrices are the
    float64 data, identical at every x."""
    K, M = np.asarray(f.K), np.asarray(f.M)
    n = K.shape[0]
    MF0 = np.zeros(n)
    for st in f.stations:
        MF0[np.array(st.dofs)] += np.where(np.array(st.rotational), 1e3, 1e4)
    Kp, Mp = physical_matrices(f.K, f.M, f.stations,
                               {s: (fes[s].K, fes[s].M, stores[s]) for s in stores})
    Kp, Mp = np.asarray(Kp).astype(LD), np.asarray(Mp).astype(LD)
    rigid = np.asarray(f.rigid).astype(LD)
    loaded = [(st, stores[st.name]) for st in f.stations if st.name in stores]
    n_m = sum(sm.n_modes for _, sm in loaded)

    def omega(x):
        Mt = M.astype(LD) + np.diag(np.exp(LD(x)) * MF0.astype(LD))
        _, V = scipy.linalg.eigh(K, np.asarray(Mt, float))
        _, X, clusters = refined_eigenpairs(K.astype(LD), Mt, V.astype(LD))
        assert clusters == 3  # only the three rigid-body zeros (a triple: 3 pairs)
        phi_A = np.concatenate([rigid, X[:, rigid.shape[1]:n_aircraft]], axis=1)
        T = np.zeros((Kp.shape[0], n_aircraft + n_m), dtype=LD)
        T[:n, :n_aircraft] = phi_A
        row, col = n, n_aircraft
        for st, sm in loaded:
            nb, nm = sm.n_internal, sm.n_modes
            T[row:row + nb, :n_aircraft] = np.asarray(sm.R).astype(LD) @ phi_A[
                np.array(st.dofs[:sm.n_interface])]
            T[row:row + nb, col:col + nm] = np.asarray(sm.phi).astype(LD)
            row, col = row + nb, col + nm
        Mc, Kc = T.T @ Mp @ T, T.T @ Kp @ T
        _, V = scipy.linalg.eigh(np.asarray(Kc, float), np.asarray(Mc, float))
        lam, _, clusters = refined_eigenpairs(Kc, Mc, V.astype(LD))
        assert clusters == 3
        return np.sqrt(lam[rigid.shape[1]:n_out])

    return omega


def test_gradient_fictitious_mass_is_tiny_and_correct(gradient_setup):
    """d omega / d ln M_F is 1e-7..1e-6 omega; jax (float64, forward mode) equals
    Richardson-extrapolated central differences of the extended-precision evaluation to
    1e-9 omega for every elastic mode compared (the 10 lowest). The floor of the difference
    estimate is asserted below 1e-10 omega: its rounding noise, (64 / h_3 + 20 / h_2 +
    1 / h_1) / 45 times the measured jitter of omega (the weights of the three central
    differences; the extended-precision jitter is below 1e-15 omega where float64 jitters
    by 4e-10 omega), plus its truncation, taken as the spread between the estimates from
    base steps h = 0.4 and h = 0.2 in ln M_F."""
    assert np.finfo(LD).eps < 1e-18  # really 80-bit: a 64-bit longdouble would not do
    f, heavy, _, _, _, bomb = gradient_setup
    fes = {"S1": bomb, "S3": heavy}
    stores = {s: clamped_modes(v) for s, v in fes.items()}

    def omega(log_scale):
        s = jnp.exp(log_scale)
        fm = {st.name: (1e4 * s, 1e3 * s) for st in f.stations}
        ac = aircraft_modes(f.K, f.M, f.stations, fm, N_A, rigid=jnp.asarray(f.rigid))
        return jnp.sqrt(coupled_modes(couple(ac, stores), 13).omega2[3:])

    jac = np.array(jax.jit(jax.jacfwd(omega))(0.0))
    reference = coupled_frequencies_extended(f, stores, fes, N_A, 13)
    w0 = reference(0.0)
    # the extended-precision evaluation is the library's function (float64 rounding apart)
    np.testing.assert_allclose(np.array(jax.jit(omega)(0.0)), w0.astype(float), rtol=1e-8)
    cache = {}

    def central(h):
        if h not in cache:
            cache[h] = (reference(h) - reference(-h)) / (2 * LD(h))
        return cache[h]

    def richardson(h):  # error O(h^6)
        r1 = (4 * central(h / 2) - central(h)) / 3
        r2 = (4 * central(h / 4) - central(h / 2)) / 3
        return (16 * r2 - r1) / 15

    fd, coarse = richardson(0.2), richardson(0.4)
    jitter = np.max([np.abs(reference(d) - w0) for d in (-1e-13, 1e-13)], axis=0)
    noise = (64 / 0.05 + 20 / 0.1 + 1 / 0.2) / 45 * jitter
    floor = (noise + np.abs(fd - coarse)) / w0
    assert np.all(floor < 1e-10), floor
    rel = np.abs(jac) / w0.astype(float)
    assert rel.max() < 1e-4 and rel.min() > 1e-9  # tiny, but resolved in every mode
    err = np.abs(jac - fd.astype(float)) / w0.astype(float)
    assert np.all(err <= 1e-9), (err, floor)


def test_bad_parameters_name_the_field():
    with pytest.raises(InputError, match="^wing_fuel"):
        fighter(wing_fuel=1.5)
    with pytest.raises(InputError, match="^wingspan"):
        fighter(wingspan=3.0)
    with pytest.raises(InputError, match="^stores"):
        store_fe("drop_tank")
    with pytest.raises(InputError, match="^k_pitch"):
        store_fe("bomb", k_pitch=-1.0)
    assert set(CATALOG) >= {"tank", "heavy_missile", "light_missile", "bomb", "stub_pylon"}
