"""Clearance optimisation: the smallest store changes that clear every configuration.

Design variables, each acting on one catalog store wherever the catalog carries it, or only
at the stations it names (``stations``: a pylon, and what is mounted on it, is a station's
part, so a station-specific pylon or ballast is a realistic design freedom):

* a point ballast mass ``m_b`` [kg] on one body node (:class:`StoreBallast`): the store's FE
  mass matrix becomes ``M_s + m_b P`` (``P`` ones on the node's three translations, the
  lumped-mass term of :func:`jaxelastic.models.stores.store_fe`);
* a change ``x`` [%] of one section stiffness of its pylon (:class:`StoreStiffness`): the
  stiffness matrix becomes ``K_s + sign (x / 100) dK``, exact because a beam's stiffness is
  linear in its section properties; the connector's ``EI_y`` is the store's pitch stiffness
  on the pylon, its ``GJ`` the yaw stiffness (a soft pitch connector is the "decoupler
  pylon" of store flutter, Reed, Foughner and Runyan, NASA TP-1617, 1980).

The store's clamped modes, its padded catalog entry and the coupling table of seed 000 Eqs.
(11)-(14) are recomputed from the changed matrices (:func:`design_model`,
:func:`store_entries`), all traceable, so the coupled modes of every configuration are
differentiable in the design. A store with mass variants (the tank's fuel states) carries
the same change in each: the variants reuse the changed first variant's clamped modes with
their own mass matrix plus ``m_b P``, as the store database reuses them (seed 000 Eq. 11).
A per-station variable changes the coupling table's terms of its stations only (the terms
are formed per station-store pair). A design is one variable or a sequence of them (several
may act on one store). Which stores and which variables is decided by measurement on the
built-in fighter (docs/clearance-optimisation.md): one ballast per store kind moves the
failures into the multi-heavy-store loadings; decoupler pylons (the pitch connectors of the
heavy missile, the tank, the bomb and the light missile softened 99 %) with per-station yaw
stiffness changes and small ballasts on the outboard light missile and the S2 bomb clear all
1,792 configurations of the default catalog (472 fail at the baseline); the active-set loop
lowers those ballasts from 35 to 24 kg, verified by a full sweep. The
objective is ``sum_i z_i``, ``z = value / s``: with the default ``s`` = 100, 1 kg of
ballast weighs as 1 % of stiffness change.

Margin. For configuration ``i`` and condition ``j`` the normalised margin is

    mu_ij = V_f,EAS,ij / (r V_ref,j),    r = 1.15 (MIL-A-8870C),

``V_f`` the onset the sweep engine reports (:func:`jaxelastic.sweep.engine.evaluate_configuration`):
the Newton-refined point of the tabulated harmonic flutter equation where the engine confirms
it, the state-space fit's onset where not (``converged`` 0; the engine's rule, docs/clearance.md),
and ``V_ref top`` (the path's end, a bounded constant) where no onset lies on the path; so it
is continuous in ``m_b`` when an onset leaves the path. Its derivative is the implicit-function
rule at the reported point (:func:`jaxelastic.flutter.point.implicit_tangents`): with ``x``, ``u``
right and left null vectors of the flutter matrix ``D(t, omega; m_b)`` at the onset (``t`` the
path parameter, density for matched points),

    [Re a, Re b; Im a, Im b] (dt, domega) = -(Re c, Im c),
    a = u^H D_t x,  b = u^H D_omega x,  c = u^H (dD/dm_b) x,

``dD/dm_b`` a forward-mode product through the coupled modes, the projected GAF and (for a fit
onset) the projected fit; ``D`` is the tabulated GAF's harmonic matrix for a confirmed onset and
the fit's (:func:`jaxelastic.ase.statespace.harmonic_matrix`) otherwise. No bisection or Newton
iteration is differentiated; configurations without an onset have derivative 0 (no NaN).
(A sweep model without a fit, the engine's fit-free methods, gets the tabulated rule at every
onset: exact where confirmed, at the engine's estimate elsewhere.)

Aggregation (Kreisselmeier and Steinhauser 1979), a smooth lower bound of the minimum:

    KS(mu) = mu* - (1 / rho) ln sum_ij exp(-rho (mu_ij - mu*)),   mu* = min mu,
    min mu - ln(N) / rho <= KS(mu) <= min mu,

so ``KS >= 1`` guarantees every margin ``>= r`` (``mu*`` is a shift only; held out of the
derivative, which it does not change).

Problem and method: minimise ``f = sum_i z_i``, ``z = m / s`` (``s`` the mass scale; one
ballast of each kind, per store) subject to ``c = 1 - KS(mu(m)) <= 0`` by the augmented
Lagrangian for an inequality (Nocedal and Wright, Numerical Optimization, 2nd ed., Sect. 17.4):

    L(z; lam, pen) = f(z) + psi(c(z)),   psi = lam c + pen c^2 / 2  if c >= -lam / pen,
                                          psi = -lam^2 / (2 pen)     otherwise,
    lam <- max(0, lam + pen c)  after each inner minimisation, starting from the least-squares
    multiplier estimate ``lam = (grad f . grad KS) / |grad KS|^2`` at the starting point
    (Sect. 18.3). Inner iterations: one margin evaluation each (every evaluation is a sweep
    of the batch with its tangents, ``dKS/dz`` in forward mode, one variable after the
    other), the damped Gauss-Newton step of ``L`` with ``c`` linearised, within a trust
    radius ``r`` (``max_step`` at each multiplier update),

    (pen [c >= -lam/pen] g g^T + I / r) d = -grad L,   g = grad KS,

    each component of ``d`` capped at ``r``, the variables projected on ``0 <= z <= upper``.
    The margins are discontinuous in the design (onsets appear and leave the path), so a
    step whose point raises ``L`` is rejected: the iteration returns to the last accepted
    point and halves ``r``. The result is the accepted iterate of least ``sum z`` whose
    active-set minimum margin (the true minimum, not ``KS``) reaches the target, if any.
    Where the penalty is inactive ``L`` is linear and the step is ``-max_step grad L``. (Optax
    L-BFGS with unit steps, used before, broke down there: zero change of the gradient, no
    curvature, and a full-catalog run stepped every ballast by +-50 kg back and forth.)

Active set (cutting planes, :func:`active_set_clearance`). The margin is evaluated, and
differentiated, only on an active set of configurations (a padded batch of fixed size, the
padding masked out of ``KS``, so one compilation serves every round); the result is verified
on the whole catalog by an independent sweep (:func:`jaxelastic.sweep.run.run_sweep` on
:func:`design_model`, examples/clearance_optimisation.py), the configurations it finds below
the margin join the active set, and the loop repeats until the verification finds none.
Configurations that carry none of the design's stores do not depend on it.

Evaluation order. The optimiser's evaluation runs configurations, conditions and tangent
directions one after the other (``lax.map``) and puts barriers between independent parts
(:func:`jaxelastic.sweep.engine.serial`): jaxlib 0.10.2's batched CPU LAPACK kernels
deadlock XLA's intra-op pool when as many of them as it has threads run at once
(docs/clearance-optimisation.md, "The hang"); the sweep's chunk function
(:func:`jaxelastic.sweep.run.run_sweep`) has one such barrier of its own.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import Any, Callable, Sequence

import jax
import jax.numpy as jnp
import numpy as np
from jax import Array

from jaxelastic.ase.statespace import harmonic_matrix as fitted_harmonic_matrix
from jaxelastic.flutter.matrix import harmonic_matrix
from jaxelastic.flutter.point import implicit_tangents
from jaxelastic.models.stores import N_BODY, StoreFE, clamped_modes, store_fe
from jaxelastic.structure.coupling import (StoreCatalog, StoreModes, couple_table, coupled_modes,
                                           coupling_table, store_with_mass)
from jaxelastic.structure.fe import dof
from jaxelastic.sweep.atmosphere import RHO0
from jaxelastic.sweep.engine import (SweepModel, evaluate_configuration, project_on_modes,
                                     serial)
from jaxelastic.sweep.envelope import path
from jaxelastic.sweep.stores import Catalog
from jaxelastic.system import AeroelasticSystem, InputError

REQUIRED_MARGIN = 1.15
BODY_NODE = {"nose": 5, "cg": 5 + N_BODY // 2, "tail": 5 + N_BODY - 1}  # models.stores layout


class _StoreVariable:
    """What the design variables share: the catalog entries they act on (``entry`` and the
    names of ``variants``) and the stations where they act (``stations``, empty: all)."""

    entry: str
    variants: tuple
    stations: tuple

    @property
    def entries(self) -> tuple[str, ...]:
        """Every catalog entry that carries the change."""
        return (self.entry,) + tuple(name for name, _ in self.variants)

    def acts_at(self, station: str) -> bool:
        """The change is made to the store when it hangs at ``station``."""
        return not self.stations or station in self.stations

    @property
    def where(self) -> str:
        """`` at S2,S3`` for a per-station variable, empty for one at every station."""
        return f" at {','.join(self.stations)}" if self.stations else ""


@dataclass(frozen=True)
class StoreBallast(_StoreVariable):
    """Design variable: a point ballast mass [kg] on one body node of a catalog store.

    Attributes:
        entry: the catalog entry that carries it (e.g. ``"heavy_missile"``), at every station;
            for a store with mass variants, the variant whose clamped modes the store
            database computes (the first in catalog order, :func:`store_ballast`).
        store: the entry's FE model (:func:`jaxelastic.models.stores.store_fe`).
        position: ``"nose"``, ``"cg"`` or ``"tail"`` (first, middle, last body node).
        n_modes: clamped store modes (those of the sweep's store database, default 6).
        variants: ``(entry name, StoreFE)`` of the store's other mass variants (a tank's fuel
            states), which carry the same ballast and reuse the ballasted ``entry``'s modes
            with their own mass, as the store database does (seed 000 Eq. 11,
            :func:`jaxelastic.sweep.stores.store_database`).
        stations: the station names where the store carries the ballast (a pylon, and what
            is mounted on it, is a station's part); empty (default): every station.
    """

    entry: str
    store: StoreFE
    position: str = "tail"
    n_modes: int = 6
    variants: tuple = ()
    stations: tuple = ()

    def __post_init__(self) -> None:
        if self.position not in BODY_NODE:
            raise InputError(f"position: expected one of {', '.join(BODY_NODE)}, got "
                             f"{self.position!r}")

    @property
    def label(self) -> str:
        """What the variable changes (distinct variables of one store differ in it)."""
        return f"ballast at the {self.position}{self.where}"

    unit = "kg"
    upper = np.inf  # no upper bound on the ballast

    @property
    def pattern(self) -> np.ndarray:
        """``dM_s/dm_b`` ``(n_s, n_s)``: 1 on the three translations of the ballast node."""
        P = np.zeros(np.shape(self.store.M))
        for comp in ("ux", "uy", "uz"):
            i = dof(self.store.fe, BODY_NODE[self.position], comp)
            P[i, i] = 1.0
        return P

    def increments(self, mass: Array | float) -> tuple[Array | float, Array | float]:
        """``(dK_s, dM_s)`` of ``mass`` kg: ``(0, m_b P)``, in every mass variant."""
        return 0.0, mass * jnp.asarray(self.pattern)

    def modes(self, mass: Array | float) -> StoreModes:
        """Clamped modes of the ballasted store (traceable in ``mass``)."""
        return store_entries((self,), [mass])[0][1]

    def catalog_entries(self, mass: Array | float) -> list[tuple[str, StoreModes]]:
        """``(entry name, StoreModes)`` of every entry carrying ``mass`` kg (traceable)."""
        return store_entries((self,), [mass])


STIFFNESS_SECTIONS = ("connector", "pylon")


@dataclass(frozen=True, eq=False)
class StoreStiffness(_StoreVariable):
    """Design variable: a change of one section stiffness of a catalog store's pylon, in
    per cent of its nominal value, the same store wherever the catalog carries it.

    The store's stiffness matrix is linear in each section property ``p`` (beam elements), so
    ``K_s(x) = K_s + sign (x / 100) dK``, ``dK = K_s(p = 2 p_0) - K_s(p_0)`` the nominal
    contribution of ``p`` (exact, no linearisation); ``sign`` -1 softens, +1 stiffens, and
    ``x >= 0`` [%] is the design variable. Softening is bounded by :attr:`upper` (99 %: the
    section keeps 1 % of its stiffness). The connector's ``EI_y`` is the store's pitch
    stiffness relative to the pylon, its ``GJ`` the yaw stiffness
    (:func:`jaxelastic.models.stores.store_fe`): the classical store-flutter lever is the
    separation of the store's pitch and yaw frequencies from the wing's (a soft "decoupler"
    pylon, Reed, Foughner and Runyan, NASA TP-1617, 1980). Variants (a tank's fuel states)
    reuse the changed modes with their own mass (seed 000 Eq. 11).

    Attributes:
        entry, store, n_modes, variants, stations: as :class:`StoreBallast`.
        section: ``"connector"`` (the pylon-to-body beam) or ``"pylon"`` (the three pylon
            beams). key: the section property (``EA``, ``GJ``, ``EI_y``, ``EI_z``).
        sign: -1 (soften) or +1 (stiffen). dK: ``(n_s, n_s)`` the property's nominal
            contribution to ``K_s`` (:func:`store_stiffness` computes it).
    """

    entry: str
    store: StoreFE
    section: str
    key: str
    sign: float
    dK: np.ndarray
    n_modes: int = 6
    variants: tuple = ()
    stations: tuple = ()

    unit = "%"

    @property
    def upper(self) -> float:
        """Largest change [%]: 99 for a softening, unbounded for a stiffening."""
        return 99.0 if self.sign < 0 else np.inf

    @property
    def label(self) -> str:
        return (f"{self.section} {self.key} {'softened' if self.sign < 0 else 'stiffened'}"
                f"{self.where}")

    def increments(self, percent: Array | float) -> tuple[Array | float, Array | float]:
        """``(dK_s, dM_s)`` of a change of ``percent`` %: ``(sign percent / 100 dK, 0)``."""
        return self.sign * percent / 100.0 * jnp.asarray(self.dK), 0.0


def store_stiffness(catalog: Catalog, store: str, hard_point: Any, section: str, key: str,
                    sign: float = -1.0, n_modes: int = 6,
                    stations: Sequence[str] = ()) -> StoreStiffness:
    """A :class:`StoreStiffness` of catalog store ``store`` (every mass variant), built as
    :func:`jaxelastic.sweep.stores.store_database` builds the store (same ``hard_point``);
    ``stations``: where it acts (empty: every station).

    Raises:
        InputError: an unknown ``store``, ``section``, ``key``, a ``sign`` not +-1, or a
        station the catalog does not have.
    """
    from jaxelastic.models.stores import PYLON

    if section not in STIFFNESS_SECTIONS:
        raise InputError(f"section: expected one of {', '.join(STIFFNESS_SECTIONS)}, got "
                         f"{section!r}")
    if key not in PYLON:
        raise InputError(f"key: expected one of {', '.join(PYLON)}, got {key!r}")
    if sign not in (-1, 1, -1.0, 1.0):
        raise InputError(f"sign: expected -1 (soften) or +1 (stiffen), got {sign!r}")
    fes = _store_fes(catalog, store, hard_point)
    name, fe = fes[0]
    entry = next(e for e in catalog.entries if e.name == name)
    doubled = store_fe(entry.model, hard_point, fuel=entry.fuel,
                       **{section: {key: 2.0 * PYLON[key]}})
    dK = np.asarray(doubled.K) - np.asarray(fe.K)
    return StoreStiffness(name, fe, section, key, float(sign), dK, n_modes, tuple(fes[1:]),
                          _stations(catalog, stations))


def _stations(catalog: Catalog, stations: Sequence[str]) -> tuple[str, ...]:
    """``stations`` checked against the catalog's (in the catalog's order)."""
    if isinstance(stations, str):
        stations = (stations,)
    unknown = [s for s in stations if s not in catalog.stations]
    if unknown or len(set(stations)) != len(stations):
        raise InputError(f"stations: expected distinct station names of {list(catalog.stations)}, "
                         f"got {list(stations)}")
    return tuple(s for s in catalog.stations if s in stations)


def _store_fes(catalog: Catalog, store: str, hard_point: Any) -> list[tuple[str, StoreFE]]:
    """``(entry name, StoreFE)`` of every mass variant of catalog store ``store``."""
    entries = [e for e in catalog.entries if e.store == store]
    if not entries:
        raise InputError(f"store: {store!r} is not in the catalog; its stores: "
                         f"{sorted({e.store for e in catalog.entries})}")
    return [(e.name, store_fe(e.model, hard_point, fuel=e.fuel)) for e in entries]


def store_ballast(catalog: Catalog, store: str, hard_point: Any, position: str = "tail",
                  n_modes: int = 6, stations: Sequence[str] = ()) -> StoreBallast:
    """A :class:`StoreBallast` on catalog store ``store`` (e.g. ``"tank"``: every fuel state
    ``tank_full``, ``tank_half``, ``tank_empty`` carries it), built as
    :func:`jaxelastic.sweep.stores.store_database` builds the store (same ``hard_point``);
    ``stations``: where the store carries it (empty: every station).

    Raises:
        InputError: ``store`` is not a store of the catalog (naming ``store``), or a station
        the catalog does not have (``stations``).
    """
    fes = _store_fes(catalog, store, hard_point)
    return StoreBallast(fes[0][0], fes[0][1], position, n_modes, tuple(fes[1:]),
                        _stations(catalog, stations))


Variable = StoreBallast | StoreStiffness


def as_design(design: Variable | Sequence[Variable]) -> tuple[Variable, ...]:
    """A design as a tuple of variables (:class:`StoreBallast`, :class:`StoreStiffness`; one
    value each). Several variables may act on one store (they then share its entries).

    Raises:
        InputError: an empty design, two identical variables, or variables of one store
        with different entries.
    """
    ds = (design,) if isinstance(design, (StoreBallast, StoreStiffness)) else tuple(design)
    keys = [(d.entry, d.label) for d in ds]
    by_store: dict = {}
    for d in ds:
        by_store.setdefault(d.entry, d.entries)
    overlap = [n for n in {n for d in ds for n in d.entries}
               if sum(n in e for e in by_store.values()) > 1]
    if (not ds or len(set(keys)) != len(keys) or overlap
            or any(by_store[d.entry] != d.entries for d in ds)):
        raise InputError(f"design: expected distinct StoreBallast/StoreStiffness variables, "
                         f"got {[f'{e}: {lab}' for e, lab in keys]}")
    return ds


def store_entries(design: Sequence[Variable], values: Sequence) -> list[tuple[str, StoreModes]]:
    """``(entry name, StoreModes)`` of every catalog entry the variables of one store act on
    (traceable in ``values``): the store's clamped modes from ``K_s + sum dK``,
    ``M_s + sum dM`` (:meth:`StoreBallast.increments`, :meth:`StoreStiffness.increments`),
    and its mass variants on those modes with their own mass plus ``sum dM``."""
    first = design[0]
    dK = sum(d.increments(v)[0] for d, v in zip(design, values))
    dM = sum(d.increments(v)[1] for d, v in zip(design, values))
    base = clamped_modes(replace(first.store, K=jnp.asarray(first.store.K) + dK,
                                 M=jnp.asarray(first.store.M) + dM), first.n_modes)
    return [(first.entry, base)] + [(name, store_with_mass(base, jnp.asarray(fe.M) + dM))
                                    for name, fe in first.variants]


def with_entry(catalog: StoreCatalog, name: str, store: StoreModes) -> StoreCatalog:
    """``catalog`` with entry ``name`` replaced by ``store``, padded as
    :func:`~jaxelastic.structure.coupling.store_catalog` pads (traceable). The extra
    connections are kept from the catalog (a ballast does not change them).

    Raises:
        InputError: an unknown entry, or a store larger than the catalog's padded entries.
    """
    c = catalog.index(name)
    n_i, n_b, n_m = store.n_interface, store.n_internal, store.n_modes
    if (n_m > catalog.phi.shape[-1] or n_i > catalog.n_interface or n_b > catalog.n_internal
            or len(store.extra_dofs) > catalog.extra_dofs.shape[-1]):
        raise InputError(f"store: {name!r} is larger than the catalog's padded entries")
    rows = np.r_[np.arange(n_i), catalog.n_interface + np.arange(n_b)]
    return replace(
        catalog,
        phi=catalog.phi.at[c].set(jnp.zeros_like(catalog.phi[c]).at[:n_b, :n_m].set(store.phi)),
        omega2=catalog.omega2.at[c].set(jnp.zeros_like(catalog.omega2[c]).at[:n_m].set(
            store.omega2)),
        R=catalog.R.at[c].set(jnp.zeros_like(catalog.R[c]).at[:n_b, :n_i].set(store.R)),
        M=catalog.M.at[c].set(jnp.zeros_like(catalog.M[c]).at[np.ix_(rows, rows)].set(store.M)),
        K=catalog.K.at[c].set(jnp.zeros_like(catalog.K[c]).at[np.ix_(rows, rows)].set(store.K)),
        mode_mask=catalog.mode_mask.at[c].set(jnp.arange(catalog.phi.shape[-1]) < n_m))


def design_model(model: SweepModel, catalog: StoreCatalog,
                 design: Variable | Sequence[Variable], mass: Array | float) -> SweepModel:
    """The sweep model of the fighter with the design: ``mass`` the value of a single
    variable (ballast [kg], stiffness change [%]), or ``(n,)`` values of a sequence of ``n``
    of them; the coupling table rebuilt from the changed stores' clamped modes
    (differentiable in ``mass``; the GAF tables and their fits do not depend on store masses
    or pylon stiffness, module doc of :mod:`jaxelastic.sweep.engine`).

    Per-station variables (``stations`` set): the coupling table's terms of a station and
    an entry (seed 000 Eqs. (11)-(14), formed per station-store pair) are those of the store
    with the variables acting at that station; the catalog's store mode shapes ``phi_B``,
    which only the recovered physical shapes use (the sweep projects on the aircraft
    modes), keep the nominal store's where a change does not act at every station."""
    ds = as_design(design)
    single = isinstance(design, (StoreBallast, StoreStiffness))
    masses = [mass] if single else list(jnp.asarray(mass))
    if len(masses) != len(ds):
        raise InputError(f"mass: expected {len(ds)} design values, got {len(masses)}")
    aircraft = model.table.aircraft
    names = [st.name for st in aircraft.stations]
    # the distinct sets of variables acting on one store, and the stations of each
    groups: dict = {}
    for entry in dict.fromkeys(d.entry for d in ds):
        for s, name in enumerate(names):
            acting = tuple(i for i, d in enumerate(ds) if d.entry == entry and d.acts_at(name))
            if acting:
                groups.setdefault(acting, []).append(s)
    everywhere = [g for g, st in groups.items() if len(st) == len(names)]

    def changed(base: StoreCatalog, g: tuple) -> tuple[StoreCatalog, list]:
        """``base`` with the stores of variables ``g`` changed, and their entries."""
        entries = store_entries([ds[i] for i in g], [masses[i] for i in g])
        for name, store in entries:
            base = with_entry(base, name, store)
        return base, entries

    cat = catalog
    for g in everywhere:  # changes at every station: one catalog, as the store database
        cat, _ = changed(cat, g)
        _, *masses = serial(cat.K, *masses)  # one group after the other (engine.serial)
    table = coupling_table(aircraft, cat)
    fields = ("MAA", "MAB", "MBB", "KAA", "KAB", "KBB", "phi_AB")
    for g, st in groups.items():
        if g in everywhere:
            continue
        _, *masses = serial(table.KAA, *masses)
        at_stations, entries = changed(catalog, g)
        part = coupling_table(aircraft, at_stations)
        rows = np.array(st)[:, None]
        cols = np.array([catalog.index(name) for name, _ in entries])[None, :]
        table = replace(table, **{f: getattr(table, f).at[rows, cols].set(
            getattr(part, f)[rows, cols]) for f in fields})
    return replace(model, table=table)


def _reduced(model: SweepModel, indices: Array, Q: Array, fit) -> tuple:
    """``(omega2, Qr, fit_r)``: the configuration's coupled modes and the condition's GAF and
    fit projected on them, as the engine forms them (``Q``, ``fit`` of one condition)."""
    cs = couple_table(model.table, indices)
    cm = coupled_modes(cs, model.n_modes)
    Qr, fit_r = project_on_modes(cm.vectors[:cs.n_aircraft], Q, fit)
    return cm.omega2, Qr, fit_r


def _system(model: SweepModel, omega2: Array, Qr: Array, rho: Array) -> AeroelasticSystem:
    n = omega2.shape[0]
    return AeroelasticSystem(M=jnp.eye(n), K=jnp.diag(omega2), B=jnp.zeros((n, n)), k=model.k,
                             Q=Qr, b_ref=model.b_ref, rho=rho,
                             g_struct=jnp.full(n, model.g_struct))


@jax.custom_jvp
def configuration_margins(model: SweepModel, indices: Array) -> tuple[Array, Array, Array]:
    """Margins ``V_f,EAS / V_ref`` of one configuration at every condition, differentiable in
    ``model`` (its coupling table: the design) by the implicit rule of the module doc.

    Args:
        model: :class:`~jaxelastic.sweep.engine.SweepModel`.
        indices: ``(n_stations,)`` int catalog index per station.

    Returns:
        ``(margin, found, confirmed)``, each ``(n_c,)``: the engine's margin, an onset on the
        path, and the onset confirmed by the tabulated-GAF refinement.
    """
    out = evaluate_configuration(model, indices)
    return out["margin"], out["found"], out["found"] & out["converged"]


@configuration_margins.defjvp
def _configuration_margins_jvp(primals, tangents):
    model, indices = primals
    dmodel, _ = tangents
    out = evaluate_configuration(model, indices)
    # the tangent starts once the primal is done (serial: the jaxlib deadlock)
    out, model = serial(out, model)
    found, confirmed = out["found"], out["found"] & out["converged"]
    t_f = out["density"] if model.kind == "matched" else out["speed"]

    def one(Q, fit, dQ, dfit, t_grid, mach, rho_f, v_ref, t0, omega0, found, confirmed):
        s, ds = jax.jvp(lambda m, q, f: _reduced(m, indices, q, f), (model, Q, fit),
                        (dmodel, dQ, dfit))
        t = jnp.where(found, t0, t_grid[-1])  # finite stand-ins where no onset (no NaN)
        w = jnp.where(found, omega0, 1.0)

        def tabulated(s, t, w):
            V, rho = path(model.kind, mach, rho_f, t)
            system = _system(model, s[0], s[1], rho)
            return harmonic_matrix(system, system.spline(), V, w)

        def fitted(s, t, w):
            V, rho = path(model.kind, mach, rho_f, t)
            return fitted_harmonic_matrix(_system(model, s[0], s[1], rho), s[2], V, w)

        if s[2] is None:  # a sweep without a fit: the tabulated rule at every onset
            dt, _ = implicit_tangents(s, ds, t, w, found, tabulated)
        else:
            dt_tab, _ = implicit_tangents(s, ds, t, w, confirmed, tabulated)
            dt_tab, s, ds = serial(dt_tab, s, ds)
            dt_fit, _ = implicit_tangents(s, ds, t, w, found & ~confirmed, fitted)
            dt = jnp.where(confirmed, dt_tab, dt_fit)

        def eas(t):
            V, rho = path(model.kind, mach, rho_f, t)
            return V * jnp.sqrt(rho / RHO0) / v_ref

        _, dm = jax.jvp(eas, (t,), (dt,))
        return jnp.where(found, dm, 0.0)

    # one condition after the other (lax.map, not vmap: unbatched LAPACK calls, serial)
    dmargin = jax.lax.map(lambda a: one(*a), (
        model.Q, model.fit, dmodel.Q, dmodel.fit, model.t, model.mach, model.rho_fixed,
        model.v_ref, t_f, 2 * jnp.pi * out["frequency_hz"], found, confirmed))
    zero = np.zeros(found.shape, jax.dtypes.float0)
    return (out["margin"], found, confirmed), (dmargin, zero, zero)


def batch_margins(model: SweepModel, indices: Array) -> tuple[Array, Array, Array]:
    """:func:`configuration_margins` of each of ``indices`` ``(n_cfg, n_stations)``:
    ``(n_cfg, n_c)`` arrays.

    One configuration after the other (``lax.map``), not ``vmap``: a batched LAPACK call of
    jaxlib 0.10.2 blocks its thread-pool thread until its tasks on the same pool are done,
    and two of them in flight at once (the primal's and the tangent's, two of the tangent's)
    deadlock a 2-thread pool (:func:`jaxelastic.sweep.engine.serial`); unbatched calls run
    inline. Measured: two independent ``vmap``-ed triangular solves (batch 256, 40 x 40) in
    one ``jit`` froze on the first of 300 calls; the same under ``lax.map`` ran all 300 (/tmp script of this
    session, docs/clearance-optimisation.md)."""
    return jax.lax.map(lambda i: configuration_margins(model, i), indices)


def ks_min(x: Array, rho: float, mask: Array | None = None) -> Array:
    """Kreisselmeier-Steinhauser lower bound of ``min x`` over all entries (module doc):
    ``min x - ln(N) / rho <= ks_min <= min x``; ``mask`` (broadcast to ``x``) leaves out the
    entries where it is False (padding rows of a fixed-size batch)."""
    keep = jnp.ravel(jnp.ones(jnp.shape(x), bool) if mask is None
                     else jnp.broadcast_to(mask, jnp.shape(x)))
    x = jnp.ravel(x)
    m = jax.lax.stop_gradient(jnp.min(jnp.where(keep, x, jnp.inf)))
    return m - jnp.log(jnp.sum(jnp.where(keep, jnp.exp(-rho * (x - m)), 0.0))) / rho


def aggregated_margin(model: SweepModel, catalog: StoreCatalog,
                      design: Variable | Sequence[Variable], indices: Array,
                      mass: Array, required: float = REQUIRED_MARGIN, rho: float = 100.0,
                      mask: Array | None = None) -> tuple[Array, dict]:
    """``KS(mu)`` of the normalised margins ``mu = margin / required`` of ``indices``
    ``(n_cfg, n_stations)`` with the design's ballast ``mass`` (kg, a scalar or ``(n,)``,
    :func:`design_model`), and the per-case results; ``mask`` ``(n_cfg,)`` leaves padding
    rows out of ``KS``."""
    margin, found, confirmed = batch_margins(design_model(model, catalog, design, mass),
                                             indices)
    keep = None if mask is None else mask[:, None]
    return ks_min(margin / required, rho, keep), dict(margin=margin, found=found,
                                                       confirmed=confirmed)


def _psi(c: Array, lam: Array, pen: Array) -> Array:
    """The augmented-Lagrangian term of an inequality ``c <= 0`` (module doc)."""
    return jnp.where(c >= -lam / pen, lam * c + 0.5 * pen * c * c, -0.5 * lam * lam / pen)


@dataclass
class OptimisationResult:
    """Outcome of :func:`clearance_optimisation`.

    Attributes:
        mass: ballast [kg] at the end: a float for a single :class:`StoreBallast`, an
        ``(n,)`` array for a sequence of them. ks: ``KS(mu)`` there. min_margin: ``min`` of
        the (unnormalised) margins there. converged: the stopping test was met.
        history: one dict per inner iteration (``outer``, ``inner``, ``mass``, ``ks``,
        ``dks`` [1/kg], ``min_margin``, ``lagrangian``, ``lam``, ``radius`` (the trust
        radius), ``rejected`` (the point raised ``L`` and was left), ``confirmed``
        fraction), the values at ``mass`` before the iteration's step.
        margin, found, confirmed: ``(n_cfg, n_c)`` per-case results at the end.
    """

    mass: Any
    ks: float
    min_margin: float
    converged: bool
    history: list = field(default_factory=list)
    margin: np.ndarray | None = None
    found: np.ndarray | None = None
    confirmed: np.ndarray | None = None


class _Solver:
    """The augmented-Lagrangian iterations on a batch of fixed size (module doc):
    ``evaluate(z, lam, pen, rows, mask)`` (compiled once per batch size, so that a growing
    active set padded to a fixed capacity reuses one compilation) gives ``L``, ``KS`` and
    its gradient on the rows where ``mask`` holds; :meth:`direction` the capped, damped
    Gauss-Newton step of ``L`` within a trust radius."""

    def __init__(self, model: SweepModel, catalog: StoreCatalog,
                 design: Variable | Sequence[Variable], scale: float, required: float,
                 rho: float, max_step: float, hold: Sequence[int] = ()) -> None:
        single = isinstance(design, (StoreBallast, StoreStiffness))
        self.n = len(as_design(design))
        self.scale, self.single, self.max_step = scale, single, max_step
        self.required = required
        self.upper = np.asarray([d.upper for d in as_design(design)]) / scale
        self.held = np.isin(np.arange(self.n), np.asarray(hold, int))
        free = np.nonzero(~self.held)[0]

        def ks(z, rows, mask):
            mass = z[0] * scale if single else z * scale
            return aggregated_margin(model, catalog, design, rows, mass, required, rho, mask)

        def evaluate(z, lam, pen, rows, mask):
            # forward mode (a handful of variables), one direction after the other: the
            # margins' JVP rule runs as written, the primal once, then each tangent, with no
            # transposed pass and no LAPACK call batched over directions (engine.serial)
            k, tangent, aux = jax.linearize(lambda z: ks(z, rows, mask), z, has_aux=True)
            dk = jnp.zeros_like(z).at[free].set(
                jax.lax.map(tangent, jnp.eye(z.shape[0], dtype=z.dtype)[free]))  # held: 0
            return jnp.sum(z) + _psi(1.0 - k, lam, pen), k, dk, aux

        self.evaluate = jax.jit(evaluate)

    @staticmethod
    def direction(k: float, dk: np.ndarray, lam: float, pen: float, radius: float,
                  z: np.ndarray | None = None, upper: np.ndarray | None = None,
                  fixed: np.ndarray | None = None) -> np.ndarray:
        """``L = sum z + psi(c)``, ``c = 1 - KS``: ``dL/dz = 1 - psi'(c) dKS/dz``; the damped
        Gauss-Newton step with ``c`` linearised, ``(pen [on] g g^T + I / radius) d = -dL/dz``,
        each component capped at ``radius`` (module doc). Variables at a bound of
        ``0 <= z <= upper`` whose descent direction leaves it are held (projected
        Gauss-Newton: their columns of ``g`` are left out), so that the linearised
        constraint is not met by a change the projection then removes; ``fixed`` variables
        (held at their starting values) do not move."""
        c = 1.0 - k
        on = c >= -lam / pen
        grad = 1.0 - (lam + pen * c if on else 0.0) * dk
        held = np.zeros(dk.size, bool)
        if z is not None:
            top = np.inf if upper is None else upper
            held = ((z >= top - 1e-12) & (grad < 0)) | ((z <= 1e-12) & (grad > 0))
        if fixed is not None:
            held = held | fixed
        g = np.where(held, 0.0, dk)
        H = (pen if on else 0.0) * np.outer(g, g) + np.eye(dk.size) / radius
        return np.where(held, 0.0, np.clip(-np.linalg.solve(H, grad), -radius, radius))

    def masses(self, z: Array) -> Any:
        """The design values (ballast [kg], stiffness change [%]) of ``z``: a float for a
        single variable, else an array."""
        m = np.asarray(z) * self.scale
        return float(m[0]) if self.single else m

    def minimise(self, z: Array, rows: Array, mask: Array, penalty: float, outer: int,
                 inner: int, tol: float, log: Callable[[str], None] | None,
                 history: list) -> tuple[Array, bool, OptimisationResult]:
        """The augmented-Lagrangian loop from ``z`` (module doc), appending to ``history``;
        returns the end point, the stopping test, and the result there (``mask``ed rows).

        Safeguards, because the margins are discontinuous in the design (onsets appear and
        leave the path): a step that raises ``L`` (the same ``lam``, ``pen``) is rejected,
        the iteration returns to the last accepted point and halves the trust radius (reset
        to ``max_step`` at each multiplier update); and the end point is the accepted
        iterate of least ``sum z`` whose active-set minimum margin reaches ``required`` (the
        true minimum, not ``KS``) if there is one, else the last accepted point."""
        pen = float(penalty)
        keep = np.asarray(mask)

        def fmt(z):
            return "  ".join(f"{m:8.3f}" for m in np.atleast_1d(self.masses(z)))

        def at(z, lam):
            value, k, dk, aux = self.evaluate(jnp.asarray(z), jnp.asarray(lam), jnp.asarray(pen),
                                              rows, mask)
            return float(value), float(k), np.asarray(dk), aux

        # start from the least-squares multiplier estimate grad f = lam grad KS (grad f = 1)
        z = np.asarray(z, float)
        _, k, g, aux = at(z, 0.0)
        lam = max(0.0, g.sum() / (g @ g)) if g @ g > 0 else 0.0
        if log is not None:
            log(f"start: {fmt(z)}  KS {k:.5f}  dKS/dz "
                f"{'  '.join(f'{x / self.scale:.4e}' for x in g)} per unit  lam {lam:.4f}")
        best = None  # (sum z, z, k, aux) of the best feasible accepted iterate
        converged = False
        for o in range(outer):
            radius, moved = self.max_step, np.inf
            value, k, dk, aux = at(z, lam)
            z_acc, acc = z, (value, k, dk, aux)
            for i in range(inner):
                if i > 0:
                    value, k, dk, aux = at(z, lam)
                m = np.asarray(aux["margin"])[keep]
                rejected = value > acc[0] + 1e-12
                d = dk / self.scale
                history.append(dict(outer=o, inner=i, mass=_plain(self.masses(z)), ks=k,
                                    dks=float(d[0]) if self.single else d.tolist(),
                                    min_margin=float(np.min(m)), lagrangian=value, lam=lam,
                                    radius=radius, rejected=bool(rejected),
                                    confirmed=float(np.mean(np.asarray(aux["confirmed"])[keep]))))
                if log is not None:
                    log(f"outer {o} inner {i}: {fmt(z)}  KS {k:.5f}  min margin "
                        f"{np.min(m):.4f}  L {value:.5f}  lam {lam:.4f}  radius {radius:.3f}"
                        + ("  rejected" if rejected else ""))
                if rejected:
                    radius /= 2
                    z = z_acc
                    value, k, dk, aux = acc
                else:
                    z_acc, acc = z, (value, k, dk, aux)
                    if np.all(m >= self.required) and (best is None or z.sum() < best[0]):
                        best = (z.sum(), z, k, aux)
                if moved <= tol or radius <= tol:
                    break
                step = self.direction(k, dk, lam, pen, radius, z, self.upper, self.held)
                z_new = np.clip(z + step, 0.0, self.upper)
                moved = float(np.max(np.abs(z_new - z)))
                z = z_new
            else:  # the inner loop's last step: evaluated here, kept if L does not rise
                value, k, dk, aux = at(z, lam)
                m = np.asarray(aux["margin"])[keep]
                if value > acc[0] + 1e-12:
                    z, (value, k, dk, aux) = z_acc, acc
                elif np.all(m >= self.required) and (best is None or z.sum() < best[0]):
                    best = (z.sum(), z, k, aux)
            c = 1.0 - k
            lam = max(0.0, lam + pen * c)
            if abs(c) <= tol and moved <= tol and lam > 0:
                converged = True
                break
        feasible = np.all(np.asarray(aux["margin"])[keep] >= self.required)
        if best is not None and (not feasible or best[0] < z.sum()):
            _, z, k, aux = best
        m = np.asarray(aux["margin"])[keep]
        return jnp.asarray(z), converged, OptimisationResult(
            self.masses(z), float(k), float(m.min()), converged, history, m,
            np.asarray(aux["found"])[keep], np.asarray(aux["confirmed"])[keep])


def _plain(mass: Any) -> Any:
    return mass if isinstance(mass, float) else [float(x) for x in mass]


def _check(model: SweepModel, catalog: StoreCatalog,
           design: Variable | Sequence[Variable], indices: Any, mass0: Any,
           hold: Sequence[int] = (), **scalars: float) -> tuple[np.ndarray, np.ndarray]:
    """Validated ``indices`` and starting ``mass0`` (``(n,)``) of an optimisation."""
    indices = np.asarray(indices)
    n_st = len(model.table.aircraft.stations)
    if indices.ndim != 2 or indices.shape[0] == 0 or indices.shape[1] != n_st:
        raise InputError(f"indices: expected (n_cfg, {n_st}) catalog indices, got shape "
                         f"{indices.shape}")
    n = len(as_design(design))
    m0 = np.broadcast_to(np.asarray(mass0, float), (n,)) if np.ndim(mass0) == 0 else np.asarray(
        mass0, float)
    if m0.shape != (n,) or not np.all(np.isfinite(m0)) or np.any(m0 < 0):
        raise InputError(f"mass0: expected {n} non-negative ballast masses, got {mass0!r}")
    for name, v in scalars.items():
        if not np.isfinite(v) or v <= 0:
            raise InputError(f"{name}: expected a positive number, got {v!r}")
    for d in as_design(design):
        for e in d.entries:
            catalog.index(e)
    distinct = len(set(hold)) == len(hold)
    if not (all(int(i) == i and 0 <= i < n for i in hold) and distinct and len(hold) < n):
        raise InputError(f"hold: expected distinct variable numbers in 0..{n - 1}, at least "
                         f"one variable free, got {list(hold)}")
    return indices, m0


def clearance_optimisation(model: SweepModel, catalog: StoreCatalog,
                           design: Variable | Sequence[Variable], indices: Any,
                           mass0: Any = 50.0, scale: float = 100.0,
                           required: float = REQUIRED_MARGIN, rho: float = 100.0,
                           penalty: float = 50.0, outer: int = 4, inner: int = 4,
                           tol: float = 1e-3, max_step: float = 0.5,
                           hold: Sequence[int] = (),
                           log: Callable[[str], None] | None = None) -> OptimisationResult:
    """The smallest ballast with ``KS(mu) >= 1`` on the configurations ``indices`` (module
    doc: augmented Lagrangian, damped Gauss-Newton inner iterations): minimise ``m_b / s`` for one
    :class:`StoreBallast`, ``sum_i m_i / s`` (the mass added per store of each kind) for a
    sequence of them.

    Args:
        model, catalog: the sweep model and the padded store catalog it was built from.
        design: a :class:`StoreBallast` or a sequence of them (their entries in ``catalog``).
        indices: ``(n_cfg, n_stations)`` int, the configurations to clear.
        mass0: starting ballast [kg], a scalar (every variable) or ``(n,)``.
        scale: design scale [kg] (``z = m_b / scale``).
        required: the margin to reach (1.15). rho: KS aggregation parameter.
        penalty: augmented-Lagrangian penalty ``pen``. outer, inner: iteration caps.
        max_step: largest change of each ``z`` per iteration (0.5: 50 kg at the default scale).
        tol: stop when ``|c| <= tol`` with ``lam > 0`` and the last inner step moved every
            ballast by less than ``tol * scale``.
        hold: numbers of the design's variables held at ``mass0`` (part of the design, not
            optimised; e.g. a decoupler softening at its bound).
        log: called with one line per iteration.

    Raises:
        InputError: an empty or malformed ``indices``, bad scalars, an unknown entry.
    """
    indices, m0 = _check(model, catalog, design, indices, mass0, hold, scale=scale,
                         required=required, rho=rho, penalty=penalty, tol=tol,
                         max_step=max_step)
    solver = _Solver(model, catalog, design, scale, required, rho, max_step, hold)
    rows = jnp.asarray(indices)
    _, _, result = solver.minimise(jnp.asarray(m0 / scale), rows, jnp.ones(len(rows), bool),
                                   penalty, outer, inner, tol, log, [])
    return result


@dataclass
class ActiveSetResult:
    """Outcome of :func:`active_set_clearance`.

    Attributes:
        mass: ballast [kg] at the end (as :attr:`OptimisationResult.mass`).
        cleared: the last verification found no configuration below ``required``.
        margin: ``(n_all, n_c)`` margins of the last verification (the independent sweep).
        rounds: one dict per round: ``active`` (configuration numbers optimised on),
            ``mass``, ``ks`` and ``min_margin`` on the active set, ``converged``,
            ``failing`` (configuration numbers below ``required`` in the verification, or
            with a NaN margin), ``min_margin_verified``, ``nan_verified`` (NaN margins).
        history: every inner iteration of every round (:attr:`OptimisationResult.history`,
            with ``round``).
    """

    mass: Any
    cleared: bool
    margin: np.ndarray
    rounds: list = field(default_factory=list)
    history: list = field(default_factory=list)


def active_set_clearance(model: SweepModel, catalog: StoreCatalog,
                         design: Variable | Sequence[Variable], indices: Any,
                         verify: Callable[[Any], np.ndarray], initial: Sequence[int],
                         capacity: int = 32, add: int = 8, rounds: int = 5,
                         mass0: Any = 50.0, scale: float = 100.0,
                         required: float = REQUIRED_MARGIN, rho: float = 100.0,
                         penalty: float = 50.0, outer: int = 4, inner: int = 4,
                         tol: float = 1e-3, max_step: float = 0.5, target: float | None = None,
                         hold: Sequence[int] = (),
                         log: Callable[[str], None] | None = None) -> ActiveSetResult:
    """Clear every configuration of ``indices`` by an active-set (cutting-plane) loop: the
    ballast is optimised (:func:`clearance_optimisation`'s problem) on the active set only,
    then ``verify(mass)`` sweeps every configuration independently; the lowest ``add`` of
    the configurations it finds below ``required`` join the active set, and the loop repeats
    until the verification finds none (``cleared``), the active set would exceed
    ``capacity``, or ``rounds`` are done. The active set is padded to ``capacity`` rows
    (padding masked out of ``KS``), so every round reuses one compilation; each round
    starts from the previous round's ballast. The optimisation targets ``target`` (default
    ``required (1 + 2 tol)``, so that the stopping tolerance does not leave an active
    configuration just below ``required`` in the verification; a larger one leaves slack
    for the configurations outside the active set).

    Args:
        indices: ``(n_all, n_stations)`` every configuration of the catalog.
        verify: ballast [kg] -> ``(n_all, n_c)`` margins of every configuration, computed
            independently of the optimisation (e.g. :func:`jaxelastic.sweep.run.run_sweep`
            on :func:`design_model`).
        initial: configuration numbers (rows of ``indices``) of the first active set.
        capacity: the active set's largest size. add: violators added per round.
        target: the margin the optimisation reaches on the active set (``>= required``).
        rounds: most optimisation-verification rounds.
        The other arguments are :func:`clearance_optimisation`'s.

    Raises:
        InputError: malformed ``indices``, ``initial``, ``capacity``, ``add`` or scalars.
    """
    indices, m0 = _check(model, catalog, design, indices, mass0, hold, scale=scale,
                         required=required, rho=rho, penalty=penalty, tol=tol,
                         max_step=max_step)
    active = [int(i) for i in initial]
    if not active or len(set(active)) != len(active) or not all(
            0 <= i < len(indices) for i in active):
        raise InputError(f"initial: expected distinct configuration numbers in "
                         f"0..{len(indices) - 1}, got {list(initial)}")
    for name, v in (("capacity", capacity), ("add", add), ("rounds", rounds)):
        if int(v) != v or v < 1:
            raise InputError(f"{name}: expected a positive integer, got {v!r}")
    if len(active) > capacity:
        raise InputError(f"capacity: {capacity} is smaller than the initial active set "
                         f"({len(active)})")
    target = required * (1 + 2 * tol) if target is None else target
    if not np.isfinite(target) or target < required:
        raise InputError(f"target: expected a margin >= required ({required}), got {target!r}")
    solver = _Solver(model, catalog, design, scale, target, rho, max_step, hold)
    z = jnp.asarray(m0 / scale)
    out = ActiveSetResult(solver.masses(z), False, np.empty((0, 0)))
    for r in range(rounds):
        rows = indices[np.r_[active, np.full(capacity - len(active), active[0])]]
        mask = np.arange(capacity) < len(active)
        history: list = []
        z, converged, res = solver.minimise(z, jnp.asarray(rows), jnp.asarray(mask), penalty,
                                            outer, inner, tol, log, history)
        out.history += [dict(h, round=r) for h in history]
        margin = np.asarray(verify(res.mass))
        low = margin.min(axis=1)  # NaN where the sweep returned one: counted as failing
        failing = np.nonzero(~(low >= required))[0]
        out.mass, out.margin = res.mass, margin
        out.rounds.append(dict(round=r, active=list(active), mass=_plain(res.mass), ks=res.ks,
                               min_margin=res.min_margin, converged=converged,
                               failing=failing.tolist(), min_margin_verified=float(low.min()),
                               nan_verified=int(np.isnan(low).sum())))
        if log is not None:
            log(f"round {r}: active {len(active)}, ballast {_plain(res.mass)} kg, verification "
                f"{failing.size} below {required} (min margin {low.min():.4f})")
        if failing.size == 0:
            out.cleared = True
            break
        new = [int(i) for i in failing[np.argsort(low[failing], kind="stable")]
               if int(i) not in active][:min(add, capacity - len(active))]
        if not new and all(int(i) in active for i in failing) and converged:
            break  # the active set's own optimum leaves them failing: no progress possible
        active += new
    return out
