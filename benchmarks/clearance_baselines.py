"""NumPy/SciPy baselines of the clearance sweep, for benchmarks/bench_clearance.py and its test.

Two per-configuration loops, neither using JAX in its flutter work:

(b) :func:`engine_loop` -- the engine's steps (:mod:`jaxelastic.sweep.engine`, method
    ``"state-space"``) written plainly: coupled matrices of Eq. (12) gathered from the same
    coupling table (padded coordinates dropped instead of padded), ``scipy.linalg.eigh`` for
    the ``n`` lowest coupled modes (``X^T M X = I``), the aircraft fit projected on them
    (``A_i -> X_A^T A_i X_A``, ``D -> X_A^T D``, ``E -> E X_A``), the state matrix of seed 000
    Eq. 18 and its eigenvalues at every path point, the roots followed along the path by the
    engine's matching (:func:`tracked`), the first rise of a branch's damping
    ``2 Re s / Im s`` (roots above ``f_min`` and inside the GAF table's frequency range,
    :func:`judged_damping`) through ``DETECTION_TOL``, bisected
    ``BISECTIONS`` times on the branches rising in that interval, then the real bordered Newton iteration of ``baselines.newton``
    (central differences for ``dD/dy``) on the tabulated harmonic equation
    ``(-omega^2 I + (1 + i g) diag(omega_j^2) - q X_A^T Q_AA(omega b / V) X_A) x = 0`` in
    ``(t, omega)``, with SciPy's not-a-knot cubic spline of the table (an implementation
    independent of jaxelastic's), and the engine's acceptance window; the least stable root
    at every path point confirmed on the g-method's equation of the same spline
    (:func:`tabulated_damping`). A plain loop branches:
    a path without an onset skips the bisection and Newton steps (the vectorised engine
    computes and discards them).
(a) :func:`direct_configuration` -- what an engineer without the fictitious-mass database runs
    per configuration: the full FE model of aircraft plus stores (the ``modes --direct``
    model of :func:`jaxelastic.structure.coupling.physical_matrices`, assembled per
    configuration as a sparse matrix from each (station, store) pair's terms formed once;
    :func:`assembly_error` checks it against ``physical_matrices`` of the whole
    configuration), ``scipy.sparse.linalg.eigsh`` in shift-invert mode for the same number
    of modes, the GAF
    of those modes from the doublet-lattice mesh through the splines with the AIC matrices
    formed once per Mach (only ``(H_l Phi)^T diag(A) AIC(k) W(k) Phi`` per configuration,
    :mod:`jaxelastic.aero.gaf`), a minimum-state fit of that GAF (``bench_rfa``'s NumPy ALS,
    same roots, constraint and stopping rule as the engine's fit) and the flutter evaluation
    of (b).

Both return, per condition, the engine's quantities (``found``, ``converged``, ``speed``,
``eas``, ``density``, ``frequency_hz``, ``k``, ``margin``, ``g_envelope``,
``unstable_start``, ``g_curve``, ``f_curve``).
"""

from __future__ import annotations

import os
import sys
import time
from dataclasses import dataclass

import numpy as np
import scipy.interpolate
import scipy.linalg
import scipy.sparse
import scipy.sparse.linalg

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from baselines import newton  # noqa: E402
from bench_rfa import numpy_minimum_state  # noqa: E402

from jaxelastic.flutter.crossing import DETECTION_TOL  # noqa: E402
from jaxelastic.flutter.result import G_REAL  # noqa: E402
from jaxelastic.sweep import atmosphere as isa  # noqa: E402
from jaxelastic.sweep.engine import BISECTIONS, NEWTON_WINDOW  # noqa: E402


RHO_EXPONENT = isa.G0 / (isa.LAPSE * isa.R_AIR) - 1.0  # rho ~ T^(g / (L R) - 1), ISA troposphere


@dataclass
class Settings:
    """Concrete copy of a SweepModel's shared inputs (NumPy arrays).

    Attributes:
        kind: ``"matched"`` (``t`` is density [kg/m^3], ``V = M a(T(rho))``) or ``"fixed"``
            (``t`` is true airspeed [m/s] at density ``rho_fixed``).
        k: ``(n_k,)`` reduced frequencies. b_ref: semichord [m]. f_min [Hz]. g_struct.
        t, mach, rho_fixed, v_ref: the conditions' paths (``(n_c, n_points)``, ``(n_c,)``).
        fits: per condition ``(A0, A1, A2, D, E, R)`` of the aircraft fit.
        Q: ``(n_c, n_k, n_A, n_A)`` aircraft GAF tables.
        table: the coupling table's arrays (``MAA`` ... ``KBB``, ``mode_mask``), the
            aircraft's physical mass and stiffness ``M0``, ``K0``.
        n_modes: coupled modes retained.
    """

    kind: str
    k: np.ndarray
    b_ref: float
    f_min: float
    g_struct: float
    t: np.ndarray
    mach: np.ndarray
    rho_fixed: np.ndarray
    v_ref: np.ndarray
    fits: list
    Q: np.ndarray
    table: dict
    n_modes: int


def settings(model) -> Settings:
    """:class:`Settings` of a :class:`jaxelastic.sweep.engine.SweepModel` (state-space)."""
    tb = model.table
    table = {f: np.asarray(getattr(tb, f)) for f in ("MAA", "MAB", "MBB", "KAA", "KAB", "KBB",
                                                    "mode_mask")}
    table["M0"] = np.asarray(tb.aircraft.physical_mass)
    table["K0"] = np.asarray(tb.aircraft.modes.stiffness)
    fits = [tuple(np.asarray(getattr(model.fit, f))[c] for f in ("A0", "A1", "A2", "D", "E", "R"))
            for c in range(model.n_conditions)]
    return Settings(model.kind, np.asarray(model.k), float(model.b_ref), float(model.f_min),
                    float(model.g_struct), np.asarray(model.t), np.asarray(model.mach),
                    np.asarray(model.rho_fixed), np.asarray(model.v_ref), fits,
                    np.asarray(model.Q), table, int(model.n_modes))


def path(s: Settings, mach: float, rho_f: float, t: float) -> tuple[float, float]:
    """``(V, rho)`` at path parameter ``t`` (ISA troposphere ``T = T0 (rho/rho0)^(1/(n-1))``,
    isothermal above 11 km; ``jaxelastic.sweep.envelope.path`` in NumPy)."""
    if s.kind == "matched":
        T = isa.T0 * (t / isa.RHO0) ** (1.0 / RHO_EXPONENT) if t >= isa.RHO11 else isa.T11
        return mach * np.sqrt(isa.GAMMA * isa.R_AIR * T), t
    return t, rho_f


def judged_damping(w: np.ndarray, f_min: float, omega_max) -> np.ndarray:
    """``2 Re s / Im s`` of roots with ``2 pi f_min < Im s <= omega_max``, ``-G_REAL`` for the
    others (:func:`jaxelastic.sweep.engine.judged_damping`)."""
    ok = (w.imag > 2 * np.pi * f_min) & (w.imag <= omega_max)
    return np.where(ok, 2 * w.real / np.where(ok, w.imag, 1.0), -G_REAL)


def tabulated_damping(s: "Settings", spline, K_g: np.ndarray, V: float, rho: float,
                      w: np.ndarray, g: np.ndarray) -> float:
    """The engine's step 5 at one point (:func:`jaxelastic.sweep.engine.tabulated_damping`):
    the judged root of largest damping ``g`` among the state-space roots ``w`` refined by
    Newton (:func:`baselines.newton`) on the g-method's flutter equation of the tabulated GAF
    (SciPy spline ``spline`` and its derivative, ``k`` clamped to the table), its damping
    replacing the fit's when it converges to a judged root within 25 % in frequency; the
    larger of that and the next root's fit damping."""
    top = int(np.argmax(g))
    second = float(np.max(np.delete(g, top))) if g.size > 1 else -G_REAL
    if g[top] <= -G_REAL:
        return max(float(g[top]), second)
    n, q, omega_max = K_g.shape[0], 0.5 * rho * V * V, s.k[-1] * V / s.b_ref

    def D(y):
        kk = min(abs(y[1]) * s.b_ref / V, s.k[-1])
        Q = spline(kk) + (y[0] * s.b_ref / V) * (-1j * spline(kk, 1))
        if y[1] < 0:
            Q = np.conj(Q)
        K = K_g if y[1] >= 0 else np.conj(K_g)
        return (y[0] + 1j * y[1]) ** 2 * np.eye(n) + K - q * Q

    y0 = np.array([w[top].real, w[top].imag])
    D0 = D(y0 * (1 + 1e-9))
    x = np.ones(n, complex)
    for _ in range(2):
        x = np.linalg.solve(D0, x)
        x = x / np.linalg.norm(x)
    y, _, ok = newton(D, y0, x, x, np.array([abs(w[top])] * 2), tol=1e-12, max_iter=40,
                      max_step=0.25)
    g_tab = judged_damping(np.array([y[0] + 1j * y[1]]), s.f_min, omega_max)[0]
    ok = bool(ok and np.all(np.isfinite(y)) and abs(y[1] - y0[1]) <= 0.25 * y0[1]
              and g_tab > -G_REAL)
    return max(float(g_tab if ok else g[top]), second)


def order_up(s_grid: np.ndarray) -> np.ndarray:
    """Each point's roots by decreasing imaginary part (stable, as the engine's argsort)."""
    return np.argsort(-s_grid.imag, axis=1, kind="stable")


def tracked(s_grid: np.ndarray) -> np.ndarray:
    """The roots ``s_grid`` ``(n_points, m)`` reordered so each column follows one branch
    (the engine's rule, :func:`jaxelastic.sweep.engine.track_roots`, written as a loop): at
    each point the roots are assigned one to one to the branches' linear extrapolations from
    the two previous points (the previous point's roots at the second point), the closest
    remaining (prediction, root) pair first."""
    out = [s_grid[0]]
    for p in range(1, s_grid.shape[0]):
        pred = out[-1] if p == 1 else 2 * out[-1] - out[-2]
        D = np.abs(pred[:, None] - s_grid[p][None, :])
        cur = np.empty_like(pred)
        for _ in range(pred.size):
            r, c = np.unravel_index(np.argmin(D), D.shape)
            cur[r] = s_grid[p][c]
            D[r, :], D[:, c] = np.inf, np.inf
        out.append(cur)
    return np.stack(out)


def state_matrix(omega2: np.ndarray, fit: tuple, g_struct: float, b: float, V: float,
                 rho: float) -> np.ndarray:
    """Seed 000 Eq. 18 for mass-normalised modes (``M = I``, ``K = diag(omega2)``), states
    ``(xi, xi', x_a)``: ``Mbar = I - q (b/V)^2 A2``, ``xi'' = Mbar^-1 (-(K - q A0) xi
    - (B_g - q (b/V) A1) xi' + q D x_a)``, ``x_a' = E xi' + (V/b) diag(R) x_a``; ``B_g =
    diag(g omega_j)`` (``jaxelastic.ase.statespace``). ``(2 n + n_a, 2 n + n_a)`` real."""
    A0, A1, A2, D, E, R = fit
    n, n_a = omega2.size, R.size
    q, tau = 0.5 * rho * V * V, b / V
    Bg = np.diag(g_struct * np.sqrt(np.maximum(omega2, 0.0)))
    acc = np.linalg.solve(np.eye(n) - q * tau * tau * A2,
                          np.hstack([-(np.diag(omega2) - q * A0), -(Bg - q * tau * A1), q * D]))
    return np.vstack([np.hstack([np.zeros((n, n)), np.eye(n), np.zeros((n, n_a))]), acc,
                      np.hstack([np.zeros((n_a, n)), E, (V / b) * np.diag(R)])])


def evaluate_condition(s: Settings, c: int, omega2: np.ndarray, Qr: np.ndarray,
                       fit: tuple) -> dict:
    """Steps 3-5 of the engine on condition ``c`` for modes ``omega2`` ``(n,)``, their GAF
    table ``Qr`` ``(n_k, n, n)`` and its rational fit (module doc (b))."""
    n = omega2.size
    t_grid, mach, rho_f, v_ref = s.t[c], s.mach[c], s.rho_fixed[c], s.v_ref[c]

    def A_at(t):
        V, rho = path(s, mach, rho_f, t)
        return state_matrix(omega2, fit, s.g_struct, s.b_ref, V, rho)

    s_grid = np.stack([np.linalg.eigvals(A_at(t)) for t in t_grid])
    VR = np.array([path(s, mach, rho_f, t) for t in t_grid])
    g_all = judged_damping(s_grid, s.f_min, (s.k[-1] * VR[:, 0] / s.b_ref)[:, None])
    order = order_up(s_grid)[:, :n]
    g_curve = np.take_along_axis(g_all, order, axis=1)[:, ::-1]
    f_curve = np.take_along_axis(s_grid, order, axis=1)[:, ::-1].imag / (2 * np.pi)
    spline = scipy.interpolate.CubicSpline(s.k, Qr, axis=0, bc_type="not-a-knot")
    K_g = np.diag(omega2 * (1 + 1j * s.g_struct))
    G = np.array([tabulated_damping(s, spline, K_g, V, rho, w, g)
                  for (V, rho), w, g in zip(VR, s_grid, g_all)])
    eas_grid = VR[:, 0] * np.sqrt(VR[:, 1] / isa.RHO0)
    inside = eas_grid <= v_ref * (1 + 1e-12)
    g_env = float(np.max(np.where(inside, G, -G_REAL)))
    start = bool(G[0] >= DETECTION_TOL)
    out = dict(found=False, converged=True, speed=0.0, eas=0.0, density=0.0,
               frequency_hz=0.0, k=0.0,
               margin=float((eas_grid[0] if start else eas_grid[-1]) / v_ref),
               g_envelope=g_env, unstable_start=start, g_curve=g_curve, f_curve=f_curve)
    m = min(s_grid.shape[1], n + (max(s_grid.shape[1] - 2 * n, 0) + 1) // 2)  # upper half
    s_tr = tracked(np.take_along_axis(s_grid, order_up(s_grid)[:, :m], axis=1))
    w_max = (s.k[-1] * VR[:, 0] / s.b_ref)[:, None]
    g_tr = judged_damping(s_tr, s.f_min, w_max)
    beyond = s_tr.imag > w_max  # a root coming into the table's range does not rise
    rise = ((g_tr[:-1] < DETECTION_TOL) & (g_tr[1:] >= DETECTION_TOL)
            & ~(beyond[:-1] & ~beyond[1:]))
    cross = np.flatnonzero(rise.any(axis=1))
    if cross.size == 0:
        return out
    i = cross[0]
    rising = rise[i]
    lo, hi, s_lo, s_hi = t_grid[i], t_grid[i + 1], s_tr[i], s_tr[i + 1]
    for _ in range(BISECTIONS):  # the first zero of any branch rising in the interval
        mid = 0.5 * (lo + hi)
        w = np.linalg.eigvals(A_at(mid))
        s_mid = w[np.argmin(np.abs(w[None, :] - 0.5 * (s_lo + s_hi)[:, None]), axis=1)]
        w_max = s.k[-1] * path(s, mach, rho_f, mid)[0] / s.b_ref
        if np.any(rising & (judged_damping(s_mid, s.f_min, w_max) >= 0.0)):
            hi, s_hi = mid, s_mid
        else:
            lo, s_lo = mid, s_mid
    w_max = s.k[-1] * path(s, mach, rho_f, hi)[0] / s.b_ref
    b = np.argmax(np.where(rising, judged_damping(s_hi, s.f_min, w_max), -np.inf))
    w, vec = np.linalg.eig(A_at(hi))
    j = np.argmin(np.abs(w - s_hi[b]))
    x0, omega0 = vec[:n, j], w[j].imag

    def harmonic(y):
        V, rho = path(s, mach, rho_f, y[0])
        kk = min(max(y[1] * s.b_ref / V, s.k[0]), s.k[-1])
        return -(y[1] ** 2) * np.eye(n) + K_g - 0.5 * rho * V * V * spline(kk)

    cvec = x0 / np.linalg.norm(x0)
    y, _, ok = newton(harmonic, np.array([hi, omega0]), cvec, cvec, np.array([hi, omega0]),
                      tol=1e-12, max_iter=40, max_step=0.25)
    span = t_grid[i + 1] - t_grid[i]
    ok = bool(ok and np.all(np.isfinite(y)) and abs(y[0] - hi) <= NEWTON_WINDOW * span
              and abs(y[1] - omega0) <= 0.25 * omega0 and y[1] > 0)
    t_f, omega_f = (y[0], y[1]) if ok else (hi, omega0)
    V_f, rho_ff = path(s, mach, rho_f, t_f)
    eas_f = V_f * np.sqrt(rho_ff / isa.RHO0)
    out.update(found=True, converged=ok, speed=V_f, eas=eas_f, density=rho_ff,
               frequency_hz=omega_f / (2 * np.pi), k=omega_f * s.b_ref / V_f,
               margin=eas_f / v_ref)
    return out


def coupled_matrices(s: Settings, indices: np.ndarray) -> tuple[np.ndarray, np.ndarray, int]:
    """``(M, K, n_A)`` of Eq. (12) for one configuration from the coupling table: aircraft
    block plus each station's entry, store blocks of the mounted stations only (unused
    padded store modes dropped)."""
    tb = s.table
    n_A = tb["M0"].shape[0]
    rows = np.arange(len(indices))
    MAA = tb["M0"] + tb["MAA"][rows, indices].sum(axis=0)
    KAA = tb["K0"] + tb["KAA"][rows, indices].sum(axis=0)
    keep = tb["mode_mask"][indices].reshape(-1)                     # (n_st * n_m,)
    MAB = np.concatenate(list(tb["MAB"][rows, indices]), axis=1)[:, keep]
    KAB = np.concatenate(list(tb["KAB"][rows, indices]), axis=1)[:, keep]
    MBB = scipy.linalg.block_diag(*tb["MBB"][rows, indices])[np.ix_(keep, keep)]
    KBB = scipy.linalg.block_diag(*tb["KBB"][rows, indices])[np.ix_(keep, keep)]
    M = np.block([[MAA, MAB], [MAB.T, MBB]])
    K = np.block([[KAA, KAB], [KAB.T, KBB]])
    return 0.5 * (M + M.T), 0.5 * (K + K.T), n_A


def engine_loop(s: Settings, indices: np.ndarray) -> list[dict]:
    """Baseline (b) for one configuration (catalog index per station): one result dict per
    condition (module doc)."""
    M, K, n_A = coupled_matrices(s, np.asarray(indices))
    omega2, X = scipy.linalg.eigh(K, M, subset_by_index=[0, s.n_modes - 1])
    XA = X[:n_A]
    out = []
    for c, (A0, A1, A2, D, E, R) in enumerate(s.fits):
        fit = (XA.T @ A0 @ XA, XA.T @ A1 @ XA, XA.T @ A2 @ XA, XA.T @ D, E @ XA, R)
        Qr = np.einsum("ai,kab,bj->kij", XA, s.Q[c], XA)
        out.append(evaluate_condition(s, c, omega2, Qr, fit))
    return out


@dataclass
class DirectModel:
    """What the direct path forms once: aircraft FE matrices, each catalog entry's FE model,
    the AIC matrices per condition and the spline rows (NumPy), the fit settings.

    Attributes:
        K_A, M_A: ``(n_dof, n_dof)`` aircraft FE matrices. stations: the aircraft's stations.
        stores: ``(station, catalog index)`` -> ``(rows, cols, K values, M values, n_b)``:
            the terms one mounted store adds to the FE matrices (its own matrices, its
            attachment to the station's DOFs and its connection springs) in the layout of
            :func:`~jaxelastic.structure.coupling.physical_matrices` with that store alone,
            its ``n_b`` internal DOFs numbered from ``n_dof``.
        aic: per condition ``(n_k, n_box, n_box)``. area: ``(n_box,)`` [m^2].
        H, H_dx, H_l: ``(n_box, n_dof)`` splines (collocation displacement and slope, load
            points). R: ``(n_a,)`` lag roots. rfa_iterations, rfa_tol: the fit's cap and tol.
    """

    K_A: np.ndarray
    M_A: np.ndarray
    stations: tuple
    stores: dict
    aic: list
    area: np.ndarray
    H: np.ndarray
    H_dx: np.ndarray
    H_l: np.ndarray
    R: np.ndarray
    rfa_iterations: int
    rfa_tol: float


def direct_model(db, s: Settings, n_states: int, rfa_iterations: int = 1000,
                 rfa_tol: float = 1e-9, configurations: np.ndarray | None = None) -> DirectModel:
    """Form the :class:`DirectModel` of a clearance :class:`~jaxelastic.sweep.clearance.
    Database` for the conditions of ``s`` (AIC by :func:`jaxelastic.aero.dlm.aic`), with the
    store terms of every (station, entry) pair, or of those that ``configurations``
    ``(n, n_stations)`` (catalog indices) mount."""
    from jaxelastic.aero.dlm import aic
    from jaxelastic.aero.mesh import box_geometry
    from jaxelastic.models.stores import store_fe
    from jaxelastic.rfa import default_roots

    from jaxelastic.structure.coupling import physical_matrices

    f, aero = db.fighter, db.aero
    hp = f.hard_points[f.stations[0].name]  # store models do not depend on the station
    K_A, M_A = np.asarray(f.K), np.asarray(f.M)
    n_A = K_A.shape[0]
    used = (None if configurations is None
            else {(f.stations[p].name, int(i)) for row in configurations for p, i in enumerate(row)})
    stores = {}
    for j, e in enumerate(db.catalog.entries):
        fe = store_fe(e.model, hp, fuel=e.fuel)
        one = (np.asarray(fe.K), np.asarray(fe.M), db.store_modes[e.name])
        for st in f.stations:
            if used is not None and (st.name, j + 1) not in used:
                continue
            K, M = (np.array(x) for x in physical_matrices(K_A, M_A, f.stations,
                                                             {st.name: one}))
            K[:n_A, :n_A] -= K_A
            M[:n_A, :n_A] -= M_A
            r, c = np.nonzero((K != 0) | (M != 0))
            stores[st.name, j + 1] = (r, c, K[r, c], M[r, c], K.shape[0] - n_A)
    aics = [np.asarray(aic(aero.corners, float(m), s.k, s.b_ref, symmetry=aero.symmetry))
            for m in s.mach]
    return DirectModel(K_A, M_A, tuple(f.stations), stores, aics,
                       np.asarray(box_geometry(aero.corners).area), np.asarray(aero.spline.H),
                       np.asarray(aero.spline.H_dx), np.asarray(aero.load_spline.H),
                       -default_roots(s.k, n_states), int(rfa_iterations), float(rfa_tol))


def direct_matrices(dm: DirectModel, indices: np.ndarray):
    """Sparse ``(K, M)`` of aircraft plus the stores of ``indices`` (catalog index per
    station, 0 empty): the aircraft matrices plus each mounted store's terms, its internal
    DOFs numbered after those of the stations before it (the layout of
    :func:`~jaxelastic.structure.coupling.physical_matrices`)."""
    n_A = dm.K_A.shape[0]
    r0, c0 = np.nonzero((dm.K_A != 0) | (dm.M_A != 0))
    rows, cols, kv, mv = [r0], [c0], [dm.K_A[r0, c0]], [dm.M_A[r0, c0]]
    n = n_A
    for st, i in zip(dm.stations, indices):
        if int(i) == 0:
            continue
        r, c, k, m, n_b = dm.stores[st.name, int(i)]
        rows.append(np.where(r >= n_A, r + n - n_A, r))
        cols.append(np.where(c >= n_A, c + n - n_A, c))
        kv.append(k)
        mv.append(m)
        n += n_b
    rc = (np.concatenate(rows), np.concatenate(cols))
    K = scipy.sparse.csc_matrix((np.concatenate(kv), rc), shape=(n, n))
    M = scipy.sparse.csc_matrix((np.concatenate(mv), rc), shape=(n, n))
    return K, M


def assembly_error(db, dm: DirectModel, indices: np.ndarray) -> float:
    """Largest difference between :func:`direct_matrices` and ``physical_matrices`` of the
    whole configuration (store FE models at their own stations' hard points), relative to
    the largest entry of each matrix (max over ``K`` and ``M``)."""
    from jaxelastic.models.stores import store_fe
    from jaxelastic.structure.coupling import physical_matrices

    f, entries = db.fighter, db.catalog.entries
    mounted = {}
    for st, i in zip(f.stations, indices):
        if int(i) > 0:
            e = entries[int(i) - 1]
            fe = store_fe(e.model, f.hard_points[st.name], fuel=e.fuel)
            mounted[st.name] = (fe.K, fe.M, db.store_modes[e.name])
    ref = [np.asarray(x) for x in physical_matrices(f.K, f.M, f.stations, mounted)]
    ours = [x.toarray() for x in direct_matrices(dm, indices)]
    return max(float(np.max(np.abs(a - b)) / np.max(np.abs(b))) for a, b in zip(ours, ref))


def direct_modes(dm: DirectModel, indices: np.ndarray, n_modes: int) -> tuple[np.ndarray, np.ndarray]:
    """``(omega2, Phi)``: the ``n_modes`` lowest modes of the full FE model of aircraft plus
    the stores of ``indices`` (:func:`direct_matrices`; shift-invert Lanczos about
    ``sigma = -1 rad^2/s^2``, below the zero rigid-body eigenvalues), ``Phi^T M Phi = I``,
    aircraft DOFs first."""
    K, M = direct_matrices(dm, indices)
    w, X = scipy.sparse.linalg.eigsh(K, n_modes, M, sigma=-1.0, which="LM")
    order = np.argsort(w)
    return w[order], X[:, order]


def direct_gaf(dm: DirectModel, c: int, phi: np.ndarray, k: np.ndarray, b_ref: float) -> np.ndarray:
    """``Q_hh(ik) = (H_l Phi)^T diag(A) AIC(k) W(k) Phi``, ``W = -(H_dx + i k / b H) Phi``
    (:mod:`jaxelastic.aero.gaf`) for aircraft mode shapes ``phi`` ``(n_dof, n)`` on condition
    ``c``'s AIC: ``(n_k, n, n)`` complex."""
    rows = (dm.H_l @ phi) * dm.area[:, None]
    h, dh = dm.H @ phi, dm.H_dx @ phi
    w = -(dh[None] + 1j * (k / b_ref)[:, None, None] * h[None])
    return np.einsum("an,kam->knm", rows, dm.aic[c] @ w)


def direct_configuration(s: Settings, dm: DirectModel, indices: np.ndarray,
                         stages: dict | None = None) -> list[dict]:
    """Baseline (a) for one configuration: FE model, eigsh, DLM GAF by splines, own fit,
    flutter evaluation of (b); one result dict per condition (module doc). ``stages``, if
    given, accumulates the seconds of each stage (``modes``, ``gaf``, ``fit``, ``flutter``)."""
    clock = Stopwatch(stages)
    omega2, X = direct_modes(dm, indices, s.n_modes)
    phi = X[:dm.K_A.shape[0]]
    clock.lap("modes")
    out = []
    for c in range(len(s.mach)):
        Q = direct_gaf(dm, c, phi, s.k, s.b_ref)
        clock.lap("gaf")
        A0, A1, A2, D, E, _ = numpy_minimum_state(s.k, Q, np.ones(Q.shape), dm.R,
                                                  dm.rfa_iterations, tol=dm.rfa_tol)
        clock.lap("fit")
        out.append(evaluate_condition(s, c, omega2, Q, (A0, A1, A2, D, E, dm.R)))
        clock.lap("flutter")
    return out


class Stopwatch:
    """Adds the seconds since the previous lap to ``totals[name]`` (no-op without totals)."""

    def __init__(self, totals: dict | None):
        self.totals, self.t = totals, time.perf_counter()

    def lap(self, name: str) -> None:
        if self.totals is not None:
            now = time.perf_counter()
            self.totals[name] = self.totals.get(name, 0.0) + now - self.t
            self.t = now
