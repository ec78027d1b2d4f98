"""NumPy/SciPy baselines for the flutter benchmarks (and an independent check in the tests).

(a) The same algorithms as jaxelastic's methods, written plainly with NumPy: Newton
    continuation of each branch (``pk``, ``pk-robust``), the g-method's reduced-frequency sweep,
    the k-method. Same equations, same tolerances; the ratio shows what jit and vmap give.
(b) ``nastran_pk``: the p-k iteration as Nastran does it (Rodden and Johnson, MSC/NASTRAN
    Aeroelastic Analysis User's Guide, Sect. 2.6): per speed and per root, the 2n x 2n
    first-order matrix at the current k is fully eigen-decomposed, the root of the same
    frequency order is taken and k updated to ``Im(p)``, until ``|dk| < 1e-8``.

The GAF is interpolated with SciPy's not-a-knot cubic spline (an implementation independent of
jaxelastic's).
"""

from __future__ import annotations

import numpy as np
import scipy.interpolate
import scipy.linalg

from jaxelastic.flutter import pk


class Model:
    """Concrete copy of an AeroelasticSystem with a SciPy spline of Q."""

    def __init__(self, system):
        if system.g_struct is not None and np.any(np.asarray(system.g_struct) != 0):
            raise ValueError("g_struct: the NumPy baselines have no structural damping")
        self.M = np.asarray(system.M)
        self.K = np.asarray(system.K)
        self.B = np.asarray(system.B)
        self.b = float(system.b_ref)
        self.rho = float(system.rho)
        k, Q = np.asarray(system.k), np.asarray(system.Q)
        self.k_lo, self.k_hi = k[0], k[-1]
        self.spline = scipy.interpolate.CubicSpline(k, Q, axis=0, bc_type="not-a-knot")
        self.dspline = self.spline.derivative()
        self.d2spline = self.dspline.derivative()
        w2, phi = scipy.linalg.eigh(self.K, self.M)
        self.omega0 = np.sqrt(np.maximum(w2, 0.0))
        self.phi = phi
        self.scale = max(self.omega0.max(), 1e-12)

    def Q(self, k):
        kc = min(max(k, self.k_lo), self.k_hi)
        return self.spline(kc), self.dspline(kc)

    def D(self, method, V, sigma, omega):
        s = sigma + 1j * omega
        w = abs(omega)
        k = w * self.b / V
        q = 0.5 * self.rho * V**2
        Q, dQ = self.Q(k)
        if omega < 0:
            Q, dQ = np.conj(Q), np.conj(dQ)
        if method == "pk":
            QI_k = Q.imag / k if k > 1e-8 else dQ.imag
            return self.M * s**2 + (self.B - q * self.b / V * QI_k) * s + self.K - q * Q.real
        if method == "g":
            Q = Q + sigma * self.b / V * (-1j * dQ)
        return self.M * s**2 + self.B * s + self.K - q * Q

    def frozen(self, method, V, k):
        """``(C1, C0)`` of ``D(s) = M s^2 + C1 s + C0`` at frozen ``k`` (p-k family, upper half
        plane; no structural damping), as ``jaxelastic.flutter.matrix.frozen_coefficients``."""
        q = 0.5 * self.rho * V**2
        Q, dQ = self.Q(k)
        if method == "pk":
            QI_k = Q.imag / k if k > 1e-8 else dQ.imag
            return self.B - q * self.b / V * QI_k, self.K - q * Q.real
        return self.B.astype(complex), self.K - q * Q

    def pk_matrix(self, method, V, sigma, omega):
        """``(D, dD/dsigma, dD/domega)`` of the p-k family, derivatives analytic (as
        ``jaxelastic.flutter.matrix.pk_matrix_and_derivatives``): ``dD/dsigma = 2 M s + C1``,
        ``dD/domega = i dD/dsigma + sgn(omega) (b / V)(C1' s + C0')``, ``C'`` zero beyond the
        table (the reduced frequency is clamped there)."""
        s, k = sigma + 1j * omega, abs(omega) * self.b / V
        q = 0.5 * self.rho * V**2
        kc = min(max(k, self.k_lo), self.k_hi)
        Q, dQ, d2Q = self.spline(kc), self.dspline(kc), self.d2spline(kc)
        if kc != k:
            dQ_t, d2Q_t = np.zeros_like(dQ), np.zeros_like(d2Q)
        else:
            dQ_t, d2Q_t = dQ, d2Q
        if method == "pk":
            QI_k = Q.imag / k if k > 1e-8 else dQ.imag
            dQI_k = (dQ_t.imag - QI_k) / k if k > 1e-8 else d2Q_t.imag
            C1, C0 = self.B - q * self.b / V * QI_k, self.K - q * Q.real
            dC1, dC0 = -q * self.b / V * dQI_k, -q * dQ_t.real
        else:
            C1, C0, dC1, dC0 = self.B.astype(complex), self.K - q * Q, np.zeros_like(Q), -q * dQ_t
            if omega < 0:
                C1, C0, dC1, dC0 = np.conj(C1), np.conj(C0), np.conj(dC1), np.conj(dC0)
        D_sigma = 2.0 * self.M * s + C1
        return (self.M * s**2 + C1 * s + C0, D_sigma,
                1j * D_sigma + (1.0 if omega >= 0 else -1.0) * self.b / V * (dC1 * s + dC0))

    def harmonic(self, V, omega):
        q = 0.5 * self.rho * V**2
        return -(omega**2) * self.M + 1j * omega * self.B + self.K - q * self.Q(omega * self.b / V)[0]


def newton(fun, y, x, c, scale, tol=1e-12, max_iter=40, max_step=0.5):
    """Real bordered Newton for ``fun(y) x = 0``, ``c^H x = 1`` (as jaxelastic.flutter.newton).

    ``scale`` is a scalar or one scale per component of ``y`` (``(2,)``): the central
    differences of ``dD/dy`` step ``1e-7 scale``, a step longer than ``max_step scale`` is
    shortened, and convergence is ``|dy| <= tol scale``, ``|dx| <= tol |x|``.
    """
    n = x.size
    x = x / np.vdot(c, x)
    scale = np.broadcast_to(np.asarray(scale, dtype=float), (2,))
    h = 1e-7 * scale
    for _ in range(max_iter):
        D = fun(y)
        dD = np.stack([(fun(y + h[i] * e) - fun(y - h[i] * e)) @ x / (2 * h[i])
                       for i, e in enumerate(np.eye(2))], axis=1)
        F = D @ x
        J = np.zeros((2 * n + 2, 2 * n + 2))
        J[:n, :n], J[:n, n:2 * n], J[:n, 2 * n:] = D.real, -D.imag, dD.real
        J[n:2 * n, :n], J[n:2 * n, n:2 * n], J[n:2 * n, 2 * n:] = D.imag, D.real, dD.imag
        J[2 * n, :n], J[2 * n, n:2 * n] = c.real, c.imag
        J[2 * n + 1, :n], J[2 * n + 1, n:2 * n] = -c.imag, c.real
        cx = np.vdot(c, x)
        r = np.concatenate([F.real, F.imag, [cx.real - 1.0, cx.imag]])
        try:
            d = np.linalg.solve(J, -r)
        except np.linalg.LinAlgError:
            return y, x, False
        step = np.max(np.abs(d[2 * n:]) / scale)
        if step > max_step:
            d *= max_step / step
        x = x + d[:n] + 1j * d[n:2 * n]
        y = y + d[2 * n:]
        if np.all(np.abs(d[2 * n:]) <= tol * scale) and np.linalg.norm(d[:2 * n]) <= tol * np.linalg.norm(x):
            return y, x, True
    return y, x, False


class Predictor:
    """NumPy copy of ``jaxelastic.flutter.pk.Predictor``: Newton-form quadratic extrapolation of
    ``s`` and ``x`` through a branch's last three accepted points (``order`` terms of two)."""

    def __init__(self, n):
        self.m_s = self.c_s = 0j
        self.m_x = self.c_x = np.zeros(n, complex)
        self.dV_p, self.order = 0.0, 0

    def at(self, V_c, s_c, x_c, V):
        t = V - V_c
        w1 = t if self.order >= 1 else 0.0
        w2 = t * (t + self.dV_p) if self.order >= 2 else 0.0
        return s_c + w1 * self.m_s + w2 * self.c_s, x_c + w1 * self.m_x + w2 * self.c_x

    def extend(self, V_c, s_c, x_c, V, s, x):
        dV = V - V_c
        m_s, m_x = (s - s_c) / dV, (x - x_c) / dV
        out = Predictor(x.size)
        if self.order >= 1:
            out.c_s, out.c_x = (m_s - self.m_s) / (dV + self.dV_p), (m_x - self.m_x) / (dV + self.dV_p)
        out.m_s, out.m_x, out.dV_p, out.order = m_s, m_x, dV, min(self.order + 1, 2)
        return out


def _mac(x, y):
    return abs(np.vdot(x, y)) ** 2 / (np.vdot(x, x).real * np.vdot(y, y).real)


def _normalise(x):
    x = x / np.linalg.norm(x)
    p = x[np.argmax(np.abs(x))]
    return x * np.conj(p / abs(p))


def bordered_step(D, a, c, x, y, real):
    """NumPy copy of ``jaxelastic.flutter.newton.newton_step``: one complex ``(n+1)`` LU of
    ``[[D, a_1], [c^H, 0]]`` for the right-hand sides ``[-D x; 1 - c^H x]`` and ``[-a_2; 0]``,
    then ``dy_2 = -Im t_p / Im t_q`` (real ``dy``); on the real axis the real rows only."""
    n = x.size
    A = np.zeros((n + 1, n + 1), complex)
    F, cx = D @ x, np.vdot(c, x)
    if real:
        A[:n, :n], A[:n, n], A[n, :n] = D.real, a[:, 0].real, c.real
        b = np.r_[-F.real - D.imag @ x.imag, 1.0 - cx.real + c.imag @ x.imag]
        sol = np.linalg.solve(A, b)
        return np.array([sol[n].real, -y[1]]), sol[:n].real - 1j * x.imag
    A[:n, :n], A[:n, n], A[n, :n] = D, a[:, 0], np.conj(c)
    sol = np.linalg.solve(A, np.stack([np.r_[-F, 1.0 - cx], np.r_[-a[:, 1], 0.0]], axis=1))
    dy2 = -sol[n, 0].imag / sol[n, 1].imag
    return np.array([(sol[n, 0] + dy2 * sol[n, 1]).real, dy2]), sol[:n, 0] + dy2 * sol[:n, 1]


def null_newton(model, method, V, y, x, c, scale, real=False, max_iter=40, tol=1e-12, max_step=0.5):
    """NumPy copy of ``jaxelastic.flutter.newton.null_newton`` with ``estimate=True`` and
    analytic derivatives (:meth:`Model.pk_matrix`): the same steps, the same stopping rules."""
    x = x / np.vdot(c, x)
    y = np.array(y, dtype=float)
    d_prev = np.inf
    for _ in range(max_iter):
        D, D_sigma, D_omega = model.pk_matrix(method, V, y[0], y[1])
        try:
            dy, dx = bordered_step(D, np.stack([D_sigma @ x, D_omega @ x], axis=1), c, x, y, real)
        except np.linalg.LinAlgError:
            return y, x, False
        longest = np.max(np.abs(dy)) / scale
        shrink = max_step / longest if longest > max_step else 1.0
        dy, dx = dy * shrink, dx * shrink
        if not (np.all(np.isfinite(dy)) and np.all(np.isfinite(dx))):
            return y, x, False
        small = (np.all(np.abs(dy) <= tol * scale) and np.linalg.norm(dx) <= tol * np.linalg.norm(x)
                 and shrink == 1.0)
        d = max(np.max(np.abs(dy)) / scale, np.linalg.norm(dx) / np.linalg.norm(x)) if shrink == 1.0 else np.inf
        theta = d / d_prev if d_prev < np.inf else np.inf
        small = small or (theta <= 0.5 and theta**2 * d <= tol)
        y, x, d_prev = y + dy, x + dx, d
        if small:
            return y, x, True
    return y, x, False


def solve_root(model, method, V, s0, x0, scale, real=False, max_iter=40):
    """NumPy copy of ``jaxelastic.flutter.pk._solve_root``."""
    start = _normalise(x0).real + 0j if real else x0
    y, x, ok = null_newton(model, method, V, [s0.real, 0.0 if real else s0.imag], start, start, scale,
                           real, max_iter)
    omega = 0.0 if abs(y[1]) <= pk.REAL_AXIS * scale else abs(y[1])
    return y[0] + 1j * omega, (np.conj(x) if y[1] < 0 else x), ok


def eig_pick(model, method, V, s0, x0, avoid, scale, iterations=12):
    """NumPy copy of ``jaxelastic.flutter.pk.eig_pick``: the classical p-k iteration picking
    the root by MAC, then Newton."""
    n = model.M.shape[0]
    Minv = np.linalg.inv(model.M)
    s, x = complex(s0), x0
    for _ in range(iterations):
        C1, C0 = model.frozen(method, V, abs(s.imag) * model.b / V)
        lam, vec = np.linalg.eig(np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ C0, -Minv @ C1]]))
        X = vec[:n].T
        taken = np.any(np.abs(lam[:, None] - np.asarray(avoid)[None, :]) <= 1e3 * pk.DUPLICATE * scale, axis=1)
        score = (np.abs(np.conj(X) @ x) ** 2 / (np.sum(np.abs(X) ** 2, 1) * np.vdot(x, x).real)
                 - 2.0 * (lam.imag < 0) - 4.0 * taken)
        best = np.argmax(score)
        settled = abs(abs(lam[best].imag) - abs(s.imag)) <= pk.PICK_TOL * scale
        s, x = lam[best], X[best] / np.linalg.norm(X[best])
        if settled:
            break
    return solve_root(model, method, V, s, x, scale)


def advance(model, method, scale, V_c, s_c, x_c, pred, V_target):
    """NumPy copy of ``jaxelastic.flutter.pk._advance`` (one branch to ``V_target``: steps
    doubled on success, halved on failure; after ``MAX_HALVINGS`` the nudge, then the real
    root). Returns ``(s, x, predictor, converged)``."""
    h, tries, phase, conv = V_target - V_c, 0, (3 if V_c >= V_target else 0), True
    while phase < 3:
        stepping = phase == 0
        V_n = min(V_c + h, V_target) if stepping else V_target
        s_p, x_p = pred.at(V_c, s_c, x_c, V_n)
        s0 = s_p if stepping else (s_c + 0.05 * max(abs(s_c), 0.05 * scale) if phase == 1 else s_c)
        real = (s_c.imag == 0) if stepping else phase == 2
        s, x, ok = solve_root(model, method, V_n, s0, x_p if stepping else x_c, scale, real,
                              pk.STEP_ITERATIONS if stepping else 40)
        x = x / np.linalg.norm(x)
        x = x * np.exp(-1j * np.angle(np.vdot(x_c, x)))
        near = abs(s - s0) <= pk.JUMP * max(abs(s_c), 0.05 * scale)
        accept = (ok and near and _mac(x, x_c) >= pk.MAC_MIN) if stepping else (ok or phase == 2)
        tries += 0 if accept else 1
        done = accept and V_n >= V_target
        if accept and stepping:
            pred = pred.extend(V_c, s_c, x_c, V_n if V_n > V_c else V_c + 1.0, s, x)
        elif not stepping:
            pred = Predictor(x.size)
        if stepping and not accept and tries >= pk.MAX_HALVINGS:
            phase = 1
        elif phase == 1 and not accept:
            phase = 2
        if accept:
            V_c, s_c, x_c, h = V_n, s, x, 2.0 * h
        else:
            h = 0.5 * h
        conv = ok if done else False
        phase = 3 if done else phase
    return s_c, x_c, pred, conv


def _duplicates(s, x, scale):
    """NumPy copy of ``jaxelastic.flutter.pk._duplicates`` (same root and eigenvector as an
    earlier branch)."""
    n = s.size
    return np.array([any(abs(s[i] - s[j]) <= pk.DUPLICATE * scale and _mac(x[i], x[j]) >= pk.MAC_MIN
                         for j in range(i)) for i in range(n)], dtype=bool)


def separate_duplicates(model, method, scale, V, s, x, x_prev, conv):
    """NumPy copy of ``jaxelastic.flutter.pk.separate_duplicates``."""
    dup = _duplicates(s, x, scale)
    if not dup.any():
        return s, x, conv
    s1, x1, ok = s.copy(), x.copy(), np.ones(s.size, bool)
    for i in np.nonzero(dup)[0]:
        s1[i], xm, ok[i] = solve_root(model, method, V, -np.conj(s[i]), np.conj(x[i]), scale)
        x1[i] = xm / np.linalg.norm(xm)
    still = _duplicates(s1, x1, scale)
    s2, x2 = s1.copy(), x1.copy()
    if still.any():
        j = int(np.argmax(still))
        others = np.where(np.arange(s.size) == j, np.inf + 0j, s1)
        s_j, x_j, ok_j = eig_pick(model, method, V, s1[j], x_prev[j], others, scale)
        x_j = x_j / np.linalg.norm(x_j)
        clash = any(abs(s_j - others[i]) <= pk.DUPLICATE * scale and _mac(x_j, x1[i]) >= pk.MAC_MIN
                    for i in range(s.size))
        if not clash:
            s2[j], x2[j], ok[j] = s_j, x_j, ok_j
    return s2, x2, conv & ok & ~_duplicates(s2, x2, scale)


def continuation(model: Model, speeds, method="pk"):
    """The p-k continuation of ``jaxelastic.flutter.pk.continuation`` in NumPy, branch by
    branch and speed by speed (the same starts, predictor, Newton iteration and stopping rule,
    step control, branch-end phases and duplicate separation). Returns ``(s (n, n_V),
    converged (n, n_V))``."""
    n = model.M.shape[0]
    speeds = np.asarray(speeds, dtype=float)
    scale = max(model.omega0.max(), 1e-3 * speeds[0] / model.b)
    x_start = np.array([_normalise(p.astype(complex)) for p in model.phi.T])
    first = [eig_pick(model, method, speeds[0], 1j * max(w, 1e-3 * scale), x0, [np.inf + 0j], scale)
             for w, x0 in zip(model.omega0, x_start)]
    s = np.array([f[0] for f in first])
    x = np.array([f[1] / np.linalg.norm(f[1]) for f in first])
    ok_0 = np.array([f[2] for f in first])
    V_c, preds = speeds[0], [Predictor(n) for _ in range(n)]
    out, conv_out = np.zeros((n, speeds.size), complex), np.zeros((n, speeds.size), bool)
    for i, V in enumerate(speeds):
        steps = [advance(model, method, scale, V_c, s[j], x[j], preds[j], V) for j in range(n)]
        s_c = np.array([st[0] for st in steps])
        x_c = np.array([st[1] for st in steps])
        conv = np.array([st[3] for st in steps], dtype=bool)
        s_n, x_n, conv = separate_duplicates(model, method, scale, V, s_c, x_c, x, conv)
        preds = [Predictor(n) if s_n[j] != s_c[j] else steps[j][2] for j in range(n)]
        V_c, s, x = V, s_n, x_n
        out[:, i], conv_out[:, i] = s, conv
    conv_out[:, 0] &= ok_0
    return out, conv_out


def nastran_pk(model: Model, speeds, tol=1e-8, max_iter=100):
    """Nastran-style p-k: per speed and per root, k iterated with a full eigen-decomposition."""
    n = model.M.shape[0]
    Minv = np.linalg.inv(model.M)
    out = np.zeros((n, len(speeds)), complex)
    k_prev = None
    for i, V in enumerate(speeds):
        q = 0.5 * model.rho * V**2
        for j in range(n):
            k = model.omega0[j] * model.b / V if k_prev is None else k_prev[j]
            for _ in range(max_iter):
                Q, dQ = model.Q(k)
                QI_k = Q.imag / k if k > 1e-8 else dQ.imag
                A = np.block([[np.zeros((n, n)), np.eye(n)],
                              [-Minv @ (model.K - q * Q.real), -Minv @ (model.B - q * model.b / V * QI_k)]])
                p = np.linalg.eigvals(A)
                upper = np.sort_complex(p[p.imag >= 0] if np.sum(p.imag >= 0) >= n else p)
                upper = upper[np.argsort(upper.imag)][-n:]
                root = upper[j]
                k_new = abs(root.imag) * model.b / V
                if abs(k_new - k) < tol:
                    k = k_new
                    break
                k = k_new
            out[j, i] = root
            if k_prev is None:
                k_prev = np.zeros(n)
            k_prev[j] = k
    return out


def g_method(model: Model, speeds, n_grid=80):
    """g-method reduced-frequency sweep per speed, Newton polish, greedy MAC tracking."""
    n = model.M.shape[0]
    out = np.zeros((n, len(speeds)), complex)
    prev = None
    for i, V in enumerate(speeds):
        Vh, q = V / model.b, 0.5 * model.rho * V**2
        hi = max(model.k_hi, 2 * model.scale * model.b / V)
        grid = np.concatenate([[0.0], np.geomspace(min(model.k_lo if model.k_lo > 0 else 1e-3 * hi, 1e-4 * hi), hi, n_grid - 1)])
        gams, vecs = [], []
        for k in grid:
            Q, dQ = model.Q(k)
            C = 2j * k * Vh**2 * model.M + Vh * model.B + 1j * q * dQ
            Kh = model.K + 1j * k * Vh * model.B - Vh**2 * k**2 * model.M - q * Q
            A = np.block([[np.zeros((n, n)), np.eye(n)],
                          [-np.linalg.solve(Vh**2 * model.M, Kh), -np.linalg.solve(Vh**2 * model.M, C)]])
            g, v = np.linalg.eig(A)
            o = np.argsort(g.imag)[n:]
            gams.append(g[o])
            vecs.append(v[:n, o].T)
        gams, vecs = np.array(gams), np.array(vecs)
        s_i, x_i = [], []
        for j in range(n):
            f = gams[:, j].imag
            ch = np.nonzero((f[:-1] > 0) & (f[1:] <= 0))[0]
            m = ch[0] if ch.size else n_grid - 2
            t = f[m] / (f[m] - f[m + 1]) if ch.size else 1.0
            kk = grid[m] + t * (grid[m + 1] - grid[m])
            gg = gams[m, j].real + t * (gams[m + 1, j].real - gams[m, j].real)
            c = vecs[m, j] / np.linalg.norm(vecs[m, j])
            y, x, _ = newton(lambda y: model.D("g", V, *y), np.array([gg * V / model.b, kk * V / model.b]),
                             c, c, model.scale)
            s_i.append(y[0] + 1j * abs(y[1]))
            x_i.append(x / np.linalg.norm(x))
        s_i, x_i = np.array(s_i), np.array(x_i)
        ref = model.phi.T if prev is None else prev
        macs = np.abs(np.conj(ref) @ x_i.T) ** 2 / (
            np.sum(np.abs(ref) ** 2, 1)[:, None] * np.sum(np.abs(x_i) ** 2, 1)[None])
        perm, cost = np.zeros(n, int), 1 - macs
        for _ in range(n):
            a, b = np.unravel_index(np.argmin(cost), cost.shape)
            perm[a] = b
            cost[a, :], cost[:, b] = np.inf, np.inf
        out[:, i], prev = s_i[perm], x_i[perm]
    return out


def k_method(model: Model, k_grid):
    """k-method eigenvalues on a decreasing k grid (no tracking: a like-for-like cost)."""
    out = []
    for k in np.sort(k_grid)[::-1]:
        A = model.M + model.rho * model.b**2 / (2 * k**2) * model.Q(k)[0]
        out.append(scipy.linalg.eigvals(model.K, A))
    return np.array(out)


def flutter_speed(model: Model, roots, speeds, tol=1e-6):
    """Lowest onset refined by Newton on the harmonic equation (for cross-checks)."""
    g = 2 * roots.real / np.where(np.abs(roots.imag) > 0, roots.imag, np.inf)
    best = None
    for j in range(roots.shape[0]):
        idx = np.nonzero((g[j, :-1] < tol) & (g[j, 1:] >= tol))[0]
        if idx.size:
            i = idx[0]
            t = -g[j, i] / (g[j, i + 1] - g[j, i]) if g[j, i] < 0 else 0.0
            V0 = speeds[i] + t * (speeds[i + 1] - speeds[i])
            w0 = roots[j, i].imag + t * (roots[j, i + 1].imag - roots[j, i].imag)
            if best is None or V0 < best[0]:
                best = (V0, w0)
    if best is None:
        return None
    _, vec = np.linalg.eig(model.harmonic(*best))
    x = vec[:, np.argmin(np.abs(np.linalg.eigvals(model.harmonic(*best))))]
    y, _, ok = newton(lambda y: model.harmonic(*y), np.array(best), x, x / np.linalg.norm(x),
                      max(best[0], 1.0))
    return y if ok else None
