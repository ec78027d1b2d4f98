"""Clearance accuracy: the coupled path of the store clearance against the direct path.

Issue 6's accuracy item, on the built-in fighter and its shipped store catalog
(``jaxelastic/sweep/catalogs/fighter.toml``), for five configurations named here in advance
(:data:`CONFIGURATIONS`):

* Coupled path (what the clearance runs, seed 000 Eqs. 1-14): the 48 fictitious-mass aircraft
  modes (``models.fighter_system.N_AIRCRAFT``; clean aircraft included: its modes come from
  the same database, with no store coupled) plus ``n_store_modes`` clamped modes per store
  (``N_STORE_MODES = 6`` by default, the clearance's; ``sweep.stores.store_database``), coupled (``structure.coupling.couple``), the lowest
  ``n_modes`` coupled modes kept; GAF ``V_A^T Q_aa V_A`` from the doublet-lattice table
  ``Q_aa`` of the aircraft modes (``V_A`` the aircraft rows of the coupled eigenvectors).
* Direct path: the full FE model of aircraft plus stores (``structure.coupling.
  physical_matrices``, what ``jaxelastic modes --direct`` solves), its ``n_modes`` lowest
  normal modes (the same three rigid-body vectors), the doublet-lattice GAF of those modes on
  the same mesh and splines (``models.fighter_system.aircraft_gaf``).

Same aerodynamics in both: the clean mesh (wing, tip launcher, tail), store aerodynamics
neglected (seed 000 approach 1, the clearance sweep's). Condition: Mach 0.8 GAF (14 reduced
frequencies, 0 to 2), fixed sea-level density 1.225 kg/m^3, the fighter's dive speed there
``V_D = 750 KEAS = 385.8 m/s`` (``sweep.envelope.FIGHTER_ENVELOPE``), p-k (tracked,
``flutter.solve``) from 40 m/s to ``1.2 V_D`` on a uniform grid.

Comparison. Branches of the two paths are paired by the optimal assignment on the MAC of
their physical eigenvectors at the first speed (``Phi x`` over the FE DOFs of aircraft plus
stores, the same DOF layout in both paths; ``scipy.optimize.linear_sum_assignment``).
Per pair: ``max |g_coupled - g_direct|`` over the speeds below ``1.2 V_D`` where both roots
converged and are oscillatory; the rigid-body zero roots (``|s| < ZERO_ROOT = 1e-3``
1/s: surge, without aerodynamic force, and the heave root, whose 1e-5-sized real or complex
values are rounding) have no damping to compare and are left out. Flutter points: ``flutter.flutter_points`` (onsets of the
harmonic flutter equation refined to 1e-12) with detection tolerance ``DETECTION_G = 1e-4``
on ``g`` (store modes without aerodynamic forces have ``|g|`` of 1e-7 to 1e-4 below their
crossing: without it their rounding is reported as onsets); an onset of one path is paired
with the nearest onset on the paired branch of the other. Each crossing is classified by the
slope ``sigma = V_f dg/dV`` of the direct path's branch at the crossing (the grid interval
that brackets it), ``dg`` per relative change of speed:

* ``hump``: after the onset the branch's damping peaks and falls back, below half its
  peak by ``1.2 V_D`` (or restabilises),
* ``steep``: ``sigma >= STEEP_SIGMA = 0.1`` (``g`` changes by at least 0.001 for 1 % in
  speed: a damping error of 0.001 moves such a crossing by at most 1 %),
* ``shallow``: otherwise.

Mode-count convergence (one rule for every branch of all five configurations).
Both paths are built with ``N_REF = 40`` modes and truncated (their leading coordinates are
their lowest modes). The reference is the direct path with ``N_REF`` modes; on a coarse grid
(``N_COARSE = 43`` speeds, about 10 m/s) both paths are solved with ``CONV_COUNTS = (13, 16,
20, 24, 32)`` modes, and per count and branch kind the table gives ``|g_c - g_d|`` (the
coupling error at that count), ``|g_d - g_ref|`` (the truncation error of the direct model)
and ``|g_c - g_ref|``, the kinds being the rigid-body branches and the *band*: the elastic
branches of the direct path's ``n_modes`` lowest modes (the clearance model's), so that counts
above ``n_modes`` hold the higher modes as convergence modes only (the usual practice of
retaining modes above the band of interest). A branch of the ``n_modes`` comparison is
*converged in mode count* when its direct-path truncation error at ``n_modes`` is at most
``G_TOL``: a model whose own truncation error exceeds the tolerance cannot resolve a
difference of that size.

Issue 6's tolerances, asserted by tests/sweep/test_clearance_accuracy.py on the ``--small``
run (there on every branch) and reported for the full one: ``max |dg| <= 0.005`` below
``1.2 V_D`` for every paired branch converged in mode count, speed and frequency of steep
crossings within 1 %. The branches not converged in mode count are listed with their
difference and truncation error, and every branch above 0.005, converged or not, is listed
too; shallow and hump crossings are reported with their differences, each onset also with the
reference model's onset on the paired branch.

Why the convergence criterion (measured for the full-tank loading at 1.2 V_D, 16 modes;
docs/clearance.md): the short-period root there, ``s = -3.25 + 3.48i`` 1/s (``zeta = 0.68``,
``g = -1.87``), moves by up to 0.64 in ``g`` when one mode is added (direct path, 15 / 16 / 17
modes: -1.75 / -1.87 / -1.23) and is within 1e-3 of -1.958 only from 32 direct modes on;
beyond 27 modes the two bases hold different modes (the direct path's store elastic modes at
38-39 Hz are not in the coupled basis of six clamped modes per store). Up to 15 modes the
paths agree within 8.5e-4 (1.8e-4 from 9 modes on); the 16th mode (10.6 Hz, MAC 0.9998, +0.12 %
in frequency) brings the 6.4e-3.

Run:  python benchmarks/clearance_accuracy.py [--write] [--json]     (5 configurations)
      python benchmarks/clearance_accuracy.py --only LABEL --json > LABEL.json   (one each, then
      python benchmarks/clearance_accuracy.py --merge *.json --write   one section of them all)
      python benchmarks/clearance_accuracy.py --small [--json]      (CI: 1 configuration,
                                          10 modes, reference 16, coarser grids)
"""

from __future__ import annotations

import argparse
import json
import os
import shlex
import sys
import time
from dataclasses import dataclass

import jax.numpy as jnp
import numpy as np
from scipy.interpolate import CubicSpline
from scipy.optimize import linear_sum_assignment

import jaxelastic  # noqa: F401  (float64)
from jaxelastic import flutter
from jaxelastic.flutter.tracking import mac_matrix
from jaxelastic.models.fighter import Fighter, fighter
from jaxelastic.models.fighter_aero import FighterAero, fighter_aero
from jaxelastic.models.fighter_system import N_AIRCRAFT, aircraft_gaf, default_k_grid
from jaxelastic.models.stores import store_fe
from jaxelastic.structure.coupling import (AircraftModes, StoreModes, aircraft_modes, couple,
                                           coupled_modes, physical_matrices)
from jaxelastic.structure.modes import normal_modes
from jaxelastic.structure.transform import transform_matrix
from jaxelastic.sweep.envelope import FIGHTER_ENVELOPE
from jaxelastic.sweep.stores import Catalog, enumerate_configurations, load_catalog, store_database
from jaxelastic.system import AeroelasticSystem, InputError

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import results_file  # noqa: E402

TITLE = "Clearance accuracy: coupled versus direct path (benchmarks/clearance_accuracy.py)"
SCAN_TITLE = "Clearance accuracy: short-period root versus mode count (benchmarks/clearance_accuracy.py --scan)"

# The five configurations of issue 6, named in advance (catalog configuration names).
CONFIGURATIONS: dict[str, str] = {
    "clean": "S1=-,S2=-,S3=-,S4=-",
    "all tanks full": "S1=tank_full,S2=tank_full,S3=tank_full,S4=-",
    "missiles only": "S1=-,S2=light_missile,S3=light_missile,S4=heavy_missile",
    "heavy mixed": "S1=tank_full,S2=tank_full,S3=heavy_missile,S4=light_missile",
    "overdetermined (bombs)": "S1=bomb,S2=bomb,S3=bomb,S4=-",
}
SMALL_CONFIGURATIONS = ("heavy mixed",)

MACH = 0.8
RHO = 1.225                     # kg/m^3, sea level (ISA)
V_D = FIGHTER_ENVELOPE.dive_speed(0.0)  # 385.8 m/s at sea level (750 KEAS)
TOP = 1.2                       # speeds to TOP * V_D
V_START = 40.0                  # m/s
N_MODES = 16                    # 3 rigid-body + 13 elastic, both paths
N_SPEEDS = 424                  # 1.0 m/s steps from 40 to 1.2 V_D

G_TOL = 0.005                   # issue 6: damping curves within 0.005 below 1.2 V_D
STEEP_TOL = 0.01                # issue 6: steep flutter speed and frequency within 1 %
STEEP_SIGMA = 0.1               # steep when V_f |dg/dV| >= 0.1 (module doc)
DETECTION_G = 1e-4              # onset detection tolerance on g (module doc)
ZERO_ROOT = 1e-3                # 1/s: rigid-body zero roots below it (module doc)
RIGID_HZ = 1.0                  # branches below it at the first speed: rigid-body (reported apart)
N_STORE_MODES = 6               # clamped modes per store in the coupled path (store_database's default)
N_REF = 40                      # mode-count reference: the direct path with 40 modes (module doc)
CONV_COUNTS = (13, 16, 20, 24, 32)  # mode counts of the convergence table, both paths
N_COARSE = 43                   # convergence table speeds: about 10 m/s steps, 40 m/s to 1.2 V_D
REF_ONSET_DF = 0.05             # a reference onset within 5 % in frequency is the same mechanism
# --small (CI): one configuration, 10 modes, reference 16, coarse grids
SMALL = dict(n_modes=10, n_speeds=141, counts=(10,), n_ref=16, n_coarse=29)


@dataclass(frozen=True)
class PathSystem:
    """One path's modal system and the physical shapes of its modal coordinates.

    Attributes:
        system: the :class:`~jaxelastic.system.AeroelasticSystem` (``n_modes`` coordinates).
        shapes: ``(n_phys, n_modes)`` physical mode shapes over the DOFs of aircraft plus
            stores (the row layout of ``structure.coupling.physical_matrices``).
        frequencies_hz: ``(n_modes,)`` natural frequencies [Hz].
    """

    system: AeroelasticSystem
    shapes: np.ndarray
    frequencies_hz: np.ndarray


def truncated(path: PathSystem, n: int, aero: FighterAero) -> PathSystem:
    """The ``n`` lowest modes of ``path`` (its leading ``n`` coordinates: the lowest ``n``
    coupled or normal modes, the same as building the path with ``n`` modes)."""
    S = path.system
    return PathSystem(_modal_system(np.asarray(S.M)[:n, :n], np.asarray(S.K)[:n, :n],
                                    np.asarray(S.Q)[:, :n, :n], aero),
                      path.shapes[:, :n], path.frequencies_hz[:n])


def placement(catalog: Catalog, stations: tuple[str, ...], name: str) -> dict[str, str]:
    """Station -> catalog entry of a configuration named as the catalog enumerates it.

    Raises:
        InputError: a name the catalog does not admit (unknown entry, or a station that does
            not accept it).
    """
    configs = enumerate_configurations(catalog, stations)
    if name not in configs.names:
        raise InputError(f"configuration: {name!r} is not admitted by {catalog.source}")
    loads = configs.loads[configs.names.index(name)]
    return {s: str(x) for s, x in zip(stations, loads) if x != "-"}


def _modal_system(M: np.ndarray, K: np.ndarray, Q: np.ndarray, aero: FighterAero) -> AeroelasticSystem:
    return AeroelasticSystem.create(M=0.5 * (M + M.T), K=0.5 * (K + K.T), k=default_k_grid(), Q=Q,
                                    b_ref=aero.b_ref, rho=RHO, mach=MACH)


def coupled_path(aircraft: AircraftModes, Q_aa: np.ndarray, stores: dict[str, StoreModes],
                 aero: FighterAero, n_modes: int) -> PathSystem:
    """Coupled path: ``M = V^T M_c V``, ``K = V^T K_c V``, ``Q = V_A^T Q_aa V_A``, with ``V``
    the ``n_modes`` lowest coupled eigenvectors of ``couple(aircraft, stores)`` (Eq. 12)."""
    cs = couple(aircraft, stores)
    cm = coupled_modes(cs, n_modes)
    V = np.asarray(cm.vectors)
    Q = np.asarray(transform_matrix(jnp.asarray(V[:cs.n_aircraft]), jnp.asarray(Q_aa)))
    return PathSystem(_modal_system(V.T @ np.asarray(cs.M) @ V, V.T @ np.asarray(cs.K) @ V, Q, aero),
                      np.asarray(cm.shapes), np.asarray(cm.frequencies_hz))


def direct_path(f: Fighter, aircraft: AircraftModes, stores: dict[str, StoreModes],
                loads: dict[str, str], catalog: Catalog, aero: FighterAero, n_modes: int,
                cache: bool = True) -> PathSystem:
    """Direct path: normal modes of the FE model of aircraft plus stores, the rigid-body
    vectors those of the coupled basis (the aircraft's, extended rigidly into the stores),
    and the DLM GAF of their aircraft DOFs (store aerodynamics neglected)."""
    fe = {}
    for s, name in loads.items():
        e = catalog.entry(name)
        fe[s] = store_fe(e.model, f.hard_points[s], fuel=e.fuel)
    K, M = physical_matrices(f.K, f.M, f.stations, {s: (fe[s].K, fe[s].M, stores[s]) for s in loads})
    cs = couple(aircraft, stores)
    rigid = np.asarray(cs.T)[:, :aircraft.modes.n_rigid]
    md = normal_modes(K, M, n_modes, jnp.asarray(rigid))
    phi = np.asarray(md.phi)
    Q = np.asarray(aircraft_gaf(aero, phi[:f.K.shape[0]], MACH, cache=cache).Q_hh)
    K, M = np.asarray(K), np.asarray(M)
    return PathSystem(_modal_system(phi.T @ M @ phi, phi.T @ K @ phi, Q, aero), phi,
                      np.sqrt(np.maximum(np.asarray(md.omega2), 0.0)) / (2 * np.pi))


@dataclass(frozen=True)
class Setup:
    """What both paths of every configuration share: the fighter, its aerodynamic model, the
    catalog and its store database (``n_store_modes`` clamped modes per store), the
    ``n_aircraft`` fictitious-mass aircraft modes and their doublet-lattice table ``Q_aa``."""

    fighter: Fighter
    aero: FighterAero
    catalog: Catalog
    stations: tuple[str, ...]
    db: dict
    aircraft: AircraftModes
    Q_aa: np.ndarray

    @classmethod
    def build(cls, n_aircraft: int = N_AIRCRAFT, cache: bool = True,
              n_store_modes: int = N_STORE_MODES) -> "Setup":
        if n_aircraft < 1 or n_store_modes < 1:
            raise InputError(f"n_aircraft, n_store_modes: need at least 1 mode each, got "
                             f"{n_aircraft}, {n_store_modes}")
        f = fighter()
        aero = fighter_aero(f)
        catalog = load_catalog()
        stations = tuple(s.name for s in f.stations)
        db = store_database(catalog, f.hard_points[stations[0]], n_modes=n_store_modes)
        ac = aircraft_modes(f.K, f.M, f.stations, None, n_aircraft, rigid=jnp.asarray(f.rigid))
        Q_aa = np.asarray(aircraft_gaf(aero, ac.modes.phi, MACH, cache=cache).Q_hh)
        return cls(f, aero, catalog, stations, db, ac, Q_aa)

    def paths(self, label: str, n_modes: int, cache: bool = True) -> tuple[PathSystem, PathSystem]:
        """``(coupled, direct)`` of the named configuration ``label`` with ``n_modes`` modes."""
        loads = placement(self.catalog, self.stations, CONFIGURATIONS[label])
        stores = {s: self.db[x] for s, x in loads.items()}
        return (coupled_path(self.aircraft, self.Q_aa, stores, self.aero, n_modes),
                direct_path(self.fighter, self.aircraft, stores, loads, self.catalog, self.aero,
                            n_modes, cache=cache))


def pair_branches(coupled: PathSystem, rc: flutter.FlutterResult, direct: PathSystem,
                  rd: flutter.FlutterResult) -> tuple[np.ndarray, np.ndarray]:
    """``perm`` with branch ``b`` of the coupled path paired to branch ``perm[b]`` of the
    direct one, and the MAC of each pair.

    Optimal assignment at the first speed on ``1 - MAC`` of the physical eigenvectors
    ``Phi x`` plus the relative distance of the roots, ``|s_c - s_d| / max(|s_c|, |s_d|,
    0.1 1/s)``: within the rigid-body subspace the zero roots' eigenvectors are any
    combination of the rigid modes, and the root distance keeps the one oscillatory
    rigid-body root (the short period) on its counterpart; between elastic modes the MAC
    decides.
    """
    xc = np.asarray(rc.x)[:, 0, :] @ coupled.shapes.T
    xd = np.asarray(rd.x)[:, 0, :] @ direct.shapes.T
    mac = np.asarray(mac_matrix(jnp.asarray(xc), jnp.asarray(xd)))
    sc, sd = np.asarray(rc.s)[:, 0], np.asarray(rd.s)[:, 0]
    dist = np.abs(sc[:, None] - sd[None, :]) / np.maximum(
        np.maximum(np.abs(sc)[:, None], np.abs(sd)[None, :]), 0.1)
    rows, cols = linear_sum_assignment(1.0 - mac + dist)
    perm = np.empty(len(rows), int)
    perm[rows] = cols
    return perm, mac[rows, cols][np.argsort(rows)]


def nearest_root_dg(r: flutter.FlutterResult, ref: flutter.FlutterResult) -> np.ndarray:
    """``(n_b, n_V)``: ``|g - g_ref|`` of each oscillatory root of ``r`` against the
    oscillatory root of ``ref`` nearest to it in the complex plane at the same speed (NaN
    where the root is not oscillatory or ``ref`` has none): the distance of two root loci,
    free of the branch identities of two different tracking runs."""
    s, s_ref = np.asarray(r.s), np.asarray(ref.s)
    osc, osc_ref = _root_kinds(r)[1], _root_kinds(ref)[1]
    dist = np.where(osc_ref[None], np.abs(s[:, None] - s_ref[None]), np.inf)  # (n_b, n_r, n_V)
    near = np.argmin(dist, axis=1)
    g_near = np.take_along_axis(np.asarray(ref.g), near, axis=0)
    ok = osc & np.isfinite(np.min(dist, axis=1))
    return np.where(ok, np.abs(np.asarray(r.g) - g_near), np.nan)


def classify(V: np.ndarray, g: np.ndarray, speed: float) -> tuple[str, float]:
    """Kind (``steep``, ``shallow``, ``hump``) and ``dg/dV`` [1/(m/s)] of an onset at
    ``speed`` on a branch with damping ``g`` on the grid ``V`` (module doc)."""
    i = int(np.clip(np.searchsorted(V, speed) - 1, 0, len(V) - 2))
    slope = float((g[i + 1] - g[i]) / (V[i + 1] - V[i]))
    after = g[i + 1:]
    peak = float(np.max(after))
    if peak > 0 and after[-1] < 0.5 * peak:
        return "hump", slope
    return ("steep" if speed * slope >= STEEP_SIGMA else "shallow"), slope


def _onsets(path: PathSystem, r: flutter.FlutterResult) -> list:
    points, _ = flutter.flutter_points(path.system, r, tol=DETECTION_G)
    return [p for p in points if p.kind == "onset"]


def _root_kinds(r: flutter.FlutterResult) -> tuple[np.ndarray, np.ndarray]:
    """``(n_b, n_V)`` masks of the converged roots that are not rigid-body zeros
    (``|s| > ZERO_ROOT``) and of those among them that are complex (oscillatory)."""
    known = np.asarray(r.converged) & (np.abs(np.asarray(r.s)) > ZERO_ROOT)
    return known, known & ~np.asarray(r.real_root)


def compare(label: str, name: str, coupled: PathSystem, direct: PathSystem,
            speeds: np.ndarray) -> dict:
    """Both paths' p-k solutions, branch pairs, damping differences and flutter points."""
    t0 = time.perf_counter()
    rc = flutter.solve(coupled.system, jnp.asarray(speeds))
    rd = flutter.solve(direct.system, jnp.asarray(speeds))
    perm, pair_mac = pair_branches(coupled, rc, direct, rd)
    gc, gd = np.asarray(rc.g), np.asarray(rd.g)[perm]
    (known_c, osc_c), (known_d, osc_d) = _root_kinds(rc), (m[perm] for m in _root_kinds(rd))
    ok = osc_c & osc_d
    mismatch = known_c & known_d & (osc_c != osc_d)
    unconverged = ~np.asarray(rc.converged) | ~np.asarray(rd.converged)[perm]
    below = speeds <= TOP * V_D
    fz = np.asarray(rd.frequency_hz)[perm]
    branches = []
    for b in range(gc.shape[0]):
        m = ok[b] & below
        dg = np.abs(gc[b] - gd[b])[m]
        branches.append(dict(branch=b, direct_branch=int(perm[b]), mac=float(pair_mac[b]),
                             frequency_hz=float(fz[b, 0]), compared=int(m.sum()),
                             kind_mismatch=int(np.sum(mismatch[b] & below)),
                             unconverged=int(np.sum(unconverged[b] & below)),
                             max_dg=float(dg.max()) if dg.size else None,
                             at_speed=float(speeds[m][np.argmax(dg)]) if dg.size else None))
    pc, pd = _onsets(coupled, rc), _onsets(direct, rd)
    crossings, used = [], set()
    for p in pc:
        cands = [(abs(q.speed - p.speed), j) for j, q in enumerate(pd)
                 if q.branch == perm[p.branch] and j not in used]
        q = None
        if cands:
            j = min(cands)[1]
            q = pd[j]
            used.add(j)
        kind, slope = classify(speeds, gd[p.branch], q.speed if q else p.speed)
        crossings.append(_crossing(p.branch, p, q, kind, slope))
    inv = np.argsort(perm)
    for j, q in enumerate(pd):
        if j not in used:
            kind, slope = classify(speeds, gd[inv[q.branch]], q.speed)
            crossings.append(_crossing(int(inv[q.branch]), None, q, kind, slope))
    crossings.sort(key=lambda c: c["direct_speed"] or c["coupled_speed"])
    return dict(label=label, configuration=name, n_modes=int(coupled.system.M.shape[0]),
                n_speeds=int(len(speeds)), solve_s=time.perf_counter() - t0,
                coupled_hz=coupled.frequencies_hz.tolist(), direct_hz=direct.frequencies_hz.tolist(),
                branches=branches, max_dg=max(b["max_dg"] or 0.0 for b in branches),
                crossings=crossings)


def _crossing(branch: int, p, q, kind: str, slope: float) -> dict:
    out = dict(branch=int(branch), kind=kind, dg_dV=slope,
               coupled_speed=p.speed if p else None, coupled_hz=p.frequency_hz if p else None,
               coupled_converged=bool(p.converged) if p else None,
               direct_speed=q.speed if q else None, direct_hz=q.frequency_hz if q else None,
               direct_converged=bool(q.converged) if q else None, speed_diff=None, freq_diff=None)
    if p and q:
        out["speed_diff"] = (p.speed - q.speed) / q.speed
        out["freq_diff"] = (p.frequency_hz - q.frequency_hz) / q.frequency_hz
    vf = q.speed if q else p.speed
    out["sigma"] = vf * slope
    return out


def _max_abs(a: np.ndarray, b: np.ndarray, mask: np.ndarray) -> float | None:
    """``max |a - b|`` where ``mask``, ``None`` where nothing is masked in."""
    d = np.abs(a - b)[mask]
    return float(d.max()) if d.size else None


def _worst(values: list) -> float | None:
    known = [v for v in values if v is not None]
    return max(known) if known else None


def convergence(coupled: PathSystem, direct: PathSystem, aero: FighterAero, n_modes: int,
                counts: tuple[int, ...], n_ref: int, speeds: np.ndarray) -> dict:
    """Mode-count convergence of both paths (module doc), on the grid ``speeds``.

    ``coupled`` and ``direct`` hold at least ``max(counts + (n_ref,))`` modes; the reference
    is the direct path with ``n_ref`` modes. For each count ``n``: both paths truncated to
    ``n`` modes and solved, coupled branches paired to direct ones (:func:`pair_branches`),
    and per branch kind (``rigid``: below ``RIGID_HZ`` at the first speed; ``band``: the
    elastic branches of the direct path's ``n_modes`` lowest modes, the clearance model's
    branches, so that counts above ``n_modes`` carry the higher modes only as convergence
    modes) the largest ``|g_c - g_d|`` of paired branches, and ``|g_d - g_ref|``,
    ``|g_c - g_ref|`` against the reference root nearest in the complex plane at each speed
    (:func:`nearest_root_dg`), over the speeds below ``1.2 V_D`` where the roots are
    oscillatory.

    Returns:
        ``rows`` (one per count), ``truncation`` (per direct branch of the ``n_modes`` model:
        ``max |g_d - g_ref|``, ``None`` where no speed compares), ``ref_onsets`` (the
        reference model's converged onsets, ``(speed [m/s], frequency [Hz])``) and ``solve_s``.
    """
    t0 = time.perf_counter()
    ref = truncated(direct, n_ref, aero)
    r_ref = flutter.solve(ref.system, jnp.asarray(speeds))
    below = speeds <= TOP * V_D
    onsets = _onsets(ref, r_ref)
    rows, truncation = [], None
    for n in sorted(set(counts) | {n_modes}):
        c, d = truncated(coupled, n, aero), truncated(direct, n, aero)
        rc = flutter.solve(c.system, jnp.asarray(speeds))
        rd = flutter.solve(d.system, jnp.asarray(speeds))
        p_cd, _ = pair_branches(c, rc, d, rd)
        gc, gd = np.asarray(rc.g), np.asarray(rd.g)
        osc_c, osc_d = _root_kinds(rc)[1], _root_kinds(rd)[1]
        dg_d, dg_c = nearest_root_dg(rd, r_ref)[:, below], nearest_root_dg(rc, r_ref)[:, below]
        f0 = np.asarray(rd.frequency_hz)[:, 0]
        kinds = {"rigid": [], "band": []}
        for b in range(n):
            j = int(p_cd[b])
            kind = "rigid" if f0[j] < RIGID_HZ else ("band" if j < n_modes else None)
            if kind is not None:
                kinds[kind].append((_max_abs(gc[b], gd[j], osc_c[b] & osc_d[j] & below),
                                    _nanmax(dg_d[j]), _nanmax(dg_c[b])))
        row = dict(n=n)
        for kind, vals in kinds.items():
            row[kind] = dict(branches=len(vals), **{key: _worst([v[i] for v in vals]) for i, key in
                                                    enumerate(("coupled_direct", "direct_ref", "coupled_ref"))})
        if n in counts:
            rows.append(row)
        if n == n_modes:
            truncation = [_nanmax(dg_d[j]) for j in range(n)]
    return dict(n_ref=n_ref, n_speeds=int(len(speeds)), rows=rows, truncation=truncation,
                ref_onsets=[(q.speed, q.frequency_hz) for q in onsets
                            if q.converged and q.speed >= speeds[0]],
                solve_s=time.perf_counter() - t0)


def _nanmax(a: np.ndarray) -> float | None:
    return float(np.nanmax(a)) if np.any(np.isfinite(a)) else None


def _apply_convergence(case: dict, conv: dict) -> None:
    """Mark each compared branch and crossing of ``case`` with the mode-count convergence of
    its direct branch (module doc): ``truncation`` (``max |g_d - g_ref|``), ``converged``
    (``truncation <= G_TOL``), and per crossing the reference model's onset nearest in speed
    among those within ``REF_ONSET_DF`` in frequency."""
    for b in case["branches"]:
        t = conv["truncation"][b["direct_branch"]]
        b["truncation"] = t
        b["converged"] = t is not None and t <= G_TOL
    for x in case["crossings"]:
        v = x["direct_speed"] or x["coupled_speed"]
        f = x["direct_hz"] or x["coupled_hz"]
        near = [u for u, fu in conv["ref_onsets"] if abs(fu - f) <= REF_ONSET_DF * f]
        x["ref_speed"] = min(near, key=lambda u: abs(u - v)) if near else None
    case["convergence"] = conv


def run(labels: tuple[str, ...], n_modes: int, n_speeds: int, n_aircraft: int = N_AIRCRAFT,
        cache: bool = True, counts: tuple[int, ...] = CONV_COUNTS, n_ref: int = N_REF,
        n_coarse: int = N_COARSE, n_store_modes: int = N_STORE_MODES) -> dict:
    """Build both paths of every named configuration and compare them (module doc): the
    ``n_modes`` comparison on ``n_speeds`` speeds, the mode-count convergence (``counts``,
    reference ``n_ref`` direct modes) on ``n_coarse`` speeds."""
    t0 = time.perf_counter()
    setup = Setup.build(n_aircraft, cache, n_store_modes)
    aero = setup.aero
    speeds = np.linspace(V_START, TOP * V_D, n_speeds)
    coarse = np.linspace(V_START, TOP * V_D, n_coarse)
    n_build = max((n_modes, n_ref) + tuple(counts))
    if n_ref <= n_modes:
        raise InputError(f"n_ref: the reference needs more modes than n_modes={n_modes}, got {n_ref}")
    cases = []
    for label in labels:
        name = CONFIGURATIONS[label]
        tc = time.perf_counter()
        c_all, d_all = setup.paths(label, n_build, cache)
        c, d = truncated(c_all, n_modes, aero), truncated(d_all, n_modes, aero)
        case = compare(label, name, c, d, speeds)
        conv = convergence(c_all, d_all, aero, n_modes, counts, n_ref, coarse)
        _apply_convergence(case, conv)
        case["build_s"] = time.perf_counter() - tc - case["solve_s"] - conv["solve_s"]
        cases.append(case)
    return dict(mach=MACH, rho=RHO, v_d=V_D, top=TOP, v_start=V_START, n_aircraft=n_aircraft,
                n_store_modes=n_store_modes,
                n_modes=n_modes, n_speeds=n_speeds, n_ref=n_ref, counts=list(counts),
                n_coarse=n_coarse, g_tol=G_TOL, steep_tol=STEEP_TOL, steep_sigma=STEEP_SIGMA,
                detection_g=DETECTION_G, cases=cases, elapsed_s=time.perf_counter() - t0)


def failures(result: dict) -> list[str]:
    """Issue 6's tolerances not met: a branch converged in mode count (module doc) with
    ``max |dg| > G_TOL`` below 1.2 V_D, a branch oscillatory in one path and a real root in
    the other, a steep crossing of one path missing in the other or off by more than 1 % in
    speed or frequency, a flutter point whose refinement did not converge."""
    out = []
    for c in result["cases"]:
        for b in c["branches"]:
            if b["converged"] and b["max_dg"] is not None and b["max_dg"] > G_TOL:
                out.append(f"{c['label']}: branch {b['branch']} max |dg| {b['max_dg']:.4f}")
            if b["kind_mismatch"]:
                out.append(f"{c['label']}: branch {b['branch']} oscillatory in one path, a real "
                           f"root in the other, at {b['kind_mismatch']} speeds")
        for x in c["crossings"]:
            if x["coupled_converged"] is False or x["direct_converged"] is False:
                out.append(f"{c['label']}: unconverged flutter point {x}")
            if x["kind"] != "steep":
                continue
            if x["speed_diff"] is None:
                out.append(f"{c['label']}: steep crossing in one path only {x}")
            elif abs(x["speed_diff"]) > STEEP_TOL or abs(x["freq_diff"]) > STEEP_TOL:
                out.append(f"{c['label']}: steep crossing off by {x['speed_diff']:.4f} in speed, "
                           f"{x['freq_diff']:.4f} in frequency")
    return out


def unconverged(result: dict) -> list[str]:
    """The compared branches not converged in mode count (not held to ``G_TOL``), each with
    its coupled-direct difference and its truncation error."""
    return [f"{c['label']}: branch {b['branch']} ({b['frequency_hz']:.2f} Hz) max |dg| "
            f"{b['max_dg']:.2e}, truncation {_fmt(b['truncation'], '.2e')}"
            for c in result["cases"] for b in c["branches"]
            if b["max_dg"] is not None and not b["converged"]]


def classical_pk(system: AeroelasticSystem, V: float, s0: complex, iterations: int = 300,
                 tol: float = 1e-12, highest: bool = False) -> tuple[complex, bool]:
    """The p-k root nearest ``s0`` by Hassig's classical iteration, in NumPy/SciPy,
    independent of :mod:`jaxelastic.flutter` (a check of its roots).

    At ``k = |Im s| b_ref / V`` the frozen problem ``(M s^2 + C1 s + C0) x = 0``,
    ``C1 = B - q (b_ref / V) Q_I(k) / k``, ``C0 = K - q Q_R(k)``, ``q = rho V^2 / 2``
    (Nastran's split, Rodden and Johnson 1994, Sect. 2.6; ``Q_I / k -> dQ_I/dk`` as
    ``k -> 0``) is solved by a dense eigen-decomposition of its first-order form and the
    upper-half-plane eigenvalue nearest the current ``s`` taken (``highest``: the one of
    largest ``Im s``), until ``s`` moves less than ``tol`` (relative). ``Q(k)``: SciPy's
    not-a-knot cubic spline of the table.

    Returns:
        ``(s, converged)``, ``s`` in 1/s.

    Raises:
        InputError: a system with hysteretic damping ``g_struct`` (not modelled here).
    """
    if system.g_struct is not None and np.any(np.asarray(system.g_struct) != 0):
        raise InputError("g_struct: classical_pk models no hysteretic damping")
    spline = CubicSpline(np.asarray(system.k), np.asarray(system.Q), axis=0, bc_type="not-a-knot")
    M, K, Bd = (np.asarray(a) for a in (system.M, system.K, system.B))
    n, b, q = M.shape[0], float(system.b_ref), 0.5 * float(system.rho) * V**2
    Minv = np.linalg.inv(M)
    s = complex(s0)
    for _ in range(iterations):
        k = abs(s.imag) * b / V
        Q = spline(k)
        QI_k = Q.imag / k if k > 1e-8 else spline(k, 1).imag
        A = np.block([[np.zeros((n, n)), np.eye(n)],
                      [-Minv @ (K - q * Q.real), -Minv @ (Bd - q * (b / V) * QI_k)]])
        lam = np.linalg.eigvals(A)
        new = lam[np.argmax(lam.imag) if highest else
                  np.argmin(np.where(lam.imag >= 0, np.abs(lam - s), np.inf))]
        done = abs(new - s) <= tol * max(1.0, abs(s))
        s = complex(new)
        if done:
            return s, True
    return s, False


def mode_scan(label: str, n_max: int = N_REF, n_steps: int = 30,
              n_aircraft: int = N_AIRCRAFT, cache: bool = True,
              n_store_modes: int = N_STORE_MODES) -> dict:
    """The short-period root of configuration ``label`` at ``1.2 V_D`` against the number of
    modes retained, ``4 .. n_max``, both paths (:func:`classical_pk`, continued over
    ``n_steps`` speeds from ``V_START``; at ``V_START`` from the complex root of the
    rigid-body 3-mode model, then from the previous count's root there).

    Returns:
        ``rows``: per count ``n``, ``s`` and ``g = 2 Re s / Im s`` of both paths and their
        converged flags; the natural frequencies of both paths.
    """
    t0 = time.perf_counter()
    setup = Setup.build(n_aircraft, cache, n_store_modes)
    aero = setup.aero
    paths = dict(zip(("coupled", "direct"), setup.paths(label, n_max, cache)))
    speeds = np.linspace(V_START, TOP * V_D, n_steps)
    start = {}
    for key, path in paths.items():  # the short period: the complex root of the rigid model
        start[key], _ = classical_pk(truncated(path, 3, aero).system, V_START, 1j, highest=True)
    rows = []
    for n in range(4, n_max + 1):
        row = dict(n=n)
        for key, path in paths.items():
            S = truncated(path, n, aero).system
            s, ok = start[key], True
            for i, V in enumerate(speeds):
                s, conv = classical_pk(S, float(V), s)
                ok &= conv
                if i == 0:
                    start[key] = s
            row[key] = dict(s=[s.real, s.imag], g=2 * s.real / s.imag, converged=bool(ok))
        rows.append(row)
    return dict(label=label, configuration=CONFIGURATIONS[label], speed=float(speeds[-1]),
                rows=rows, coupled_hz=paths["coupled"].frequencies_hz.tolist(),
                direct_hz=paths["direct"].frequencies_hz.tolist(), elapsed_s=time.perf_counter() - t0)


def scan_markdown(scan: dict, command: str) -> str:
    """RESULTS.md body of :func:`mode_scan`."""
    lines = [f"`{command}` ({scan['elapsed_s']:.0f} s wall on the shared machine).", "",
             f"{scan['label']} ({scan['configuration']}): the short-period root at "
             f"{scan['speed']:.1f} m/s (1.2 V_D), by an independent classical p-k iteration "
             "(NumPy/SciPy, `classical_pk`), against the number of modes retained in both paths; "
             "g = 2 Re s / Im s.", "",
             "| modes | f_n of the last mode added, direct (coupled) Hz | direct s 1/s | direct g | "
             "coupled s 1/s | coupled g | g_c - g_d |",
             "| --- | --- | --- | --- | --- | --- | --- |"]
    for row in scan["rows"]:
        n, c, d = row["n"], row["coupled"], row["direct"]
        flag = "" if c["converged"] and d["converged"] else " (not converged)"
        lines.append(f"| {n} | {scan['direct_hz'][n - 1]:.2f} ({scan['coupled_hz'][n - 1]:.2f}) | "
                     f"{d['s'][0]:.4f}{d['s'][1]:+.4f}i | {d['g']:.4f} | {c['s'][0]:.4f}{c['s'][1]:+.4f}i | "
                     f"{c['g']:.4f} | {c['g'] - d['g']:+.2e}{flag} |")
    return "\n".join(lines)


def _fmt(v, spec: str, none: str = "-") -> str:
    return none if v is None else format(v, spec)


def markdown(result: dict, command: str) -> str:
    """RESULTS.md body: condition, per-configuration damping agreement, the mode-count
    convergence table, Table-2-style flutter points, the verdict."""
    r = result
    lines = [f"`{command}` ({r['elapsed_s']:.0f} s wall on the shared machine).", "",
             f"Fighter, symmetric, Mach {r['mach']} DLM GAF, fixed density {r['rho']} kg/m^3 (sea level), "
             f"V_D = {r['v_d']:.1f} m/s, p-k from {r['v_start']:.0f} m/s to {r['top']} V_D on "
             f"{r['n_speeds']} speeds; {r['n_modes']} modes (3 rigid) in both paths; coupled: "
             f"{r['n_aircraft']} fictitious-mass aircraft modes + {r['n_store_modes']} clamped modes per store; direct: "
             "full FE of aircraft plus stores; store aerodynamics neglected in both. Branches paired by "
             f"MAC of the physical eigenvectors and root distance at {r['v_start']:.0f} m/s. "
             "Mode-count convergence: a "
             f"branch is converged when its direct-path g with {r['n_modes']} modes is within "
             f"{r['g_tol']} of the direct path with {r['n_ref']} modes on {r['n_coarse']} speeds "
             f"(truncation: against the reference root nearest in the complex plane); the {r['g_tol']} tolerance is held on converged branches. Steep: "
             f"V_f dg/dV >= {r['steep_sigma']}; hump: damping falls below half its peak again by "
             f"1.2 V_D; onset detection |g| > {r['detection_g']}.", "",
             "| configuration | elastic: max \\|g_c - g_d\\| (branch, f at "
             f"{r['v_start']:.0f} m/s) | elastic: largest truncation | rigid-body (below {RIGID_HZ:g} Hz): "
             "max \\|g_c - g_d\\|, truncation | lowest pair MAC, elastic | natural frequencies, "
             "largest difference |",
             "| --- | --- | --- | --- | --- | --- |"]
    for c in r["cases"]:
        el = [b for b in c["branches"] if b["frequency_hz"] >= RIGID_HZ]
        rb = [b for b in c["branches"] if b["frequency_hz"] < RIGID_HZ and b["max_dg"] is not None]
        worst = max(el, key=lambda b: b["max_dg"] or 0.0)
        rigid = ("; ".join(f"{b['max_dg']:.2e}, {_fmt(b['truncation'], '.2e')}" for b in rb)
                 if rb else "none oscillatory")
        fc, fd = np.array(c["coupled_hz"]), np.array(c["direct_hz"])
        nz = fd > 0.1
        rel = np.abs(fc[nz] - fd[nz]) / fd[nz]
        lines.append(f"| {c['label']} ({c['configuration']}) | {worst['max_dg']:.2e} (branch "
                     f"{worst['branch']}, {worst['frequency_hz']:.2f} Hz) | "
                     f"{_fmt(_worst([b['truncation'] for b in el]), '.2e')} | {rigid} | "
                     f"{min(b['mac'] for b in el):.4f} | {100 * rel.max():.2f} % |")
    lines += ["", f"Mode-count convergence ({r['n_coarse']} speeds, 40 m/s to 1.2 V_D; max over "
              "branches and speeds; band: the elastic branches of the direct path's "
              f"{r['n_modes']} lowest modes, the higher modes of a larger count retained as "
              f"convergence modes; ref: direct path with {r['n_ref']} modes, its root nearest in the "
              "complex plane):", "",
              "| configuration | modes | rigid: \\|g_c - g_d\\| | rigid: \\|g_d - g_ref\\| | "
              "rigid: \\|g_c - g_ref\\| | band: \\|g_c - g_d\\| | band: \\|g_d - g_ref\\| | "
              "band: \\|g_c - g_ref\\| |",
              "| --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in r["cases"]:
        for row in c["convergence"]["rows"]:
            cells = [_fmt(row[k][q], ".2e") for k in ("rigid", "band")
                     for q in ("coupled_direct", "direct_ref", "coupled_ref")]
            lines.append(f"| {c['label']} | {row['n']} | " + " | ".join(cells) + " |")
    lines += ["", "Flutter onsets (seed 000 Table 2 style: direct is the reference; last column the "
              f"direct path with {r['n_ref']} modes on the coarse grid, its onset nearest in speed "
              f"within {100 * REF_ONSET_DF:g} % in frequency):", "",
              "| configuration | branch | direct V_f m/s (f Hz) | coupled V_f m/s (f Hz) | "
              f"dV/V | df/f | dg/dV 1/(m/s) | V_f dg/dV | kind | direct, {r['n_ref']} modes, V_f m/s |",
              "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
    for c in r["cases"]:
        if not c["crossings"]:
            lines.append(f"| {c['label']} | - | none below 1.2 V_D | none below 1.2 V_D | | | | | | |")
        for x in c["crossings"]:
            d = (f"{x['direct_speed']:.2f} ({x['direct_hz']:.3f})" if x["direct_speed"] else "none")
            p = (f"{x['coupled_speed']:.2f} ({x['coupled_hz']:.3f})" if x["coupled_speed"] else "none")
            lines.append(f"| {c['label']} | {_fmt(x['branch'], 'd')} | {d} | {p} | "
                         f"{_fmt(x['speed_diff'] and 100 * x['speed_diff'], '+.2f')} % | "
                         f"{_fmt(x['freq_diff'] and 100 * x['freq_diff'], '+.2f')} % | "
                         f"{x['dg_dV']:.2e} | {x['sigma']:.3f} | {x['kind']} | "
                         f"{_fmt(x['ref_speed'], '.1f', 'none')} |")
    bad, loose = failures(r), unconverged(r)
    over = [f"{c['label']}: branch {b['branch']} {b['max_dg']:.2e}" for c in r["cases"]
            for b in c["branches"] if b["max_dg"] is not None and b["max_dg"] > G_TOL]
    lines += ["", f"Issue 6 tolerances (g within {G_TOL} below 1.2 V_D on the branches converged in "
              f"mode count, steep onsets within {100 * STEEP_TOL:g} %): "
              + ("met." if not bad else "NOT met: " + "; ".join(bad)),
              "", "Branches not converged in mode count (truncation above the tolerance; "
              "reported, not held to it): " + ("; ".join(loose) if loose else "none") + ".",
              "", f"Every branch, converged or not, above {G_TOL}: " + ("; ".join(over) if over else "none") + "."]
    return "\n".join(lines)


# The settings every merged run must share (:func:`merge_results`).
MERGE_KEYS = ("mach", "rho", "v_d", "top", "v_start", "n_aircraft", "n_store_modes", "n_modes",
              "n_speeds", "n_ref", "counts", "n_coarse", "g_tol", "steep_tol", "steep_sigma",
              "detection_g")


def merge_results(results: list[dict]) -> dict:
    """One result of :func:`run` from several (``--json`` output of runs of one configuration
    each, as run one after another to bound memory and load): their cases in the order of
    :data:`CONFIGURATIONS`, ``elapsed_s`` the sum.

    Raises:
        InputError: runs with different settings (naming the key), or a configuration twice.
    """
    if not results:
        raise InputError("merge: no results given")
    first = results[0]
    for r in results[1:]:
        for key in MERGE_KEYS:
            if r.get(key) != first.get(key):
                raise InputError(f"merge: {key} differs between runs ({first.get(key)!r}, {r.get(key)!r})")
    cases = [c for r in results for c in r["cases"]]
    labels = [c["label"] for c in cases]
    if len(set(labels)) != len(labels):
        raise InputError(f"merge: a configuration appears twice in {labels}")
    order = list(CONFIGURATIONS)
    cases.sort(key=lambda c: order.index(c["label"]))
    return dict(first, cases=cases, elapsed_s=sum(r["elapsed_s"] for r in results))


def section_title(base: str, n_modes: int, n_aircraft: int, n_store_modes: int) -> str:
    """RESULTS.md title: ``base`` for the default bases (16 modes, ``N_AIRCRAFT`` aircraft
    modes, ``N_STORE_MODES`` per store), else ``base`` with the bases named, so that a run with
    other bases is a section of its own beside the default one."""
    if (n_modes, n_aircraft, n_store_modes) == (N_MODES, N_AIRCRAFT, N_STORE_MODES):
        return base
    return f"{base}, {n_modes} modes, {n_aircraft} aircraft + {n_store_modes} store modes"


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", action="store_true", help="CI: one configuration, 10 modes, 141 speeds, reference 16 modes")
    ap.add_argument("--json", action="store_true", help="print the result as one JSON document")
    ap.add_argument("--write", action="store_true", help="write the RESULTS.md section")
    ap.add_argument("--only", action="append", choices=tuple(CONFIGURATIONS),
                    help="one of the named configurations (repeatable; default all five)")
    ap.add_argument("--n-modes", type=int, default=N_MODES, help="modes kept in both paths")
    ap.add_argument("--n-aircraft", type=int, default=N_AIRCRAFT,
                    help="fictitious-mass aircraft modes of the coupled path")
    ap.add_argument("--n-store-modes", type=int, default=N_STORE_MODES,
                    help="clamped modes per store in the coupled path's store database")
    ap.add_argument("--n-ref", type=int, default=N_REF,
                    help="modes of the direct reference model for mode-count convergence")
    ap.add_argument("--scan", choices=tuple(CONFIGURATIONS),
                    help="the short-period root at 1.2 V_D against the mode count (4 .. --n-ref)")
    ap.add_argument("--merge", nargs="+", metavar="RUN.json",
                    help="merge the --json outputs of runs of one configuration each (and --write them)")
    ap.add_argument("--command", help="with --merge: the command line that produced the runs, "
                    "shown in the RESULTS.md section")
    a = ap.parse_args(argv)
    command = shlex.join(["python", "benchmarks/clearance_accuracy.py"]
                         + (argv if argv is not None else sys.argv[1:]))
    if a.merge:
        runs = []
        for path in a.merge:
            with open(path) as fh:
                runs.append(json.load(fh))
        result = merge_results(runs)
        shown = a.command or command
        print(json.dumps(result) if a.json else markdown(result, shown))
        if a.write:
            results_file.write_section(section_title(TITLE, result["n_modes"], result["n_aircraft"],
                                                     result["n_store_modes"]), markdown(result, shown))
        return 0
    if a.scan:
        scan = mode_scan(a.scan, n_max=a.n_ref, n_aircraft=a.n_aircraft,
                         n_store_modes=a.n_store_modes)
        print(json.dumps(scan) if a.json else scan_markdown(scan, command))
        if a.write:
            results_file.write_section(section_title(SCAN_TITLE, N_MODES, a.n_aircraft, a.n_store_modes),
                                       scan_markdown(scan, command))
        return 0
    if a.small:
        result = run(SMALL_CONFIGURATIONS, **SMALL)
    else:
        result = run(tuple(a.only or CONFIGURATIONS), n_modes=a.n_modes, n_speeds=N_SPEEDS,
                     n_aircraft=a.n_aircraft, n_ref=a.n_ref, n_store_modes=a.n_store_modes)
    if a.json:
        print(json.dumps(result))
    else:
        print(markdown(result, command))
    if a.write:
        n_modes = SMALL["n_modes"] if a.small else a.n_modes
        results_file.write_section(section_title(TITLE, n_modes, a.n_aircraft, a.n_store_modes),
                                   markdown(result, command))
    return 0


if __name__ == "__main__":
    sys.exit(main())
