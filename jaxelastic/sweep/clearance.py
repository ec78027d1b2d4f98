"""Store flutter clearance: seed 000's recommended process as one pipeline.

Seed 000 ("Numerical Examples", last paragraph) recommends, for the many thousands of store
cases of a flutter clearance:

1. a database of fictitious-mass clean-aircraft modes and their GAF matrices
   (:func:`fighter_database`: :func:`jaxelastic.models.fighter_system.aircraft_database`, one
   doublet-lattice table per Mach number, cached on disk);
2. a database of separate store modes, clamped to the ground
   (:func:`jaxelastic.sweep.stores.store_database`);
3. the massive flutter sweep with the store aerodynamics neglected
   (:func:`jaxelastic.sweep.run.run_sweep`, configurations x Mach, matched points or fixed
   density);
4. the flutter-sensitive cases identified: margin ``V_f,EAS / V_ref`` below ``margin``
   (default 1.15), damping inside the envelope above ``g_threshold`` (default 1e-6), an onset the
   tabulated-GAF refinement could not confirm, or a path already unstable at its first point
   (:func:`flag`, :func:`status`);
5. incremental store GAFs of the stores involved in the sensitive cases
   (:func:`jaxelastic.models.fighter_system.store_increment`: clean mesh plus one store's pylon
   and body plates, minus the clean mesh, in the basis of Eq. 8);
6. the sensitive cases repeated with the increments coupled, interference between stores
   neglected (:func:`repeat_with_store_aero`);
7. the most critical cases ranked (:func:`rank`), the candidates for ground and flight tests.

Step 6 uses the same flutter evaluation as the sweep (:mod:`jaxelastic.sweep.engine`: the roots
on the path grid to find the onset, Newton on the tabulated harmonic equation to refine it,
which is the p-k, g and k methods' flutter point, DESIGN.md) on each case's own coupled GAF.
The method that finds the onset is chosen per step (``Options.sweep_method`` for step 3,
``Options.repeat_method`` for step 6, :data:`~jaxelastic.sweep.engine.METHODS`):
``"state-space"`` (the roots of a minimum-state fit: of the aircraft table for the sweep, of
the case's own table for the repeat), ``"g"`` or ``"pk"`` (the tabulated GAF, no fit).
``store_aero="none"`` stops after step 4 and ranks the sweep's results.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Sequence

import jax.numpy as jnp
import numpy as np

from jaxelastic.flutter.crossing import DETECTION_TOL
from jaxelastic.structure.coupling import (AircraftModes, couple, coupled_modes,
                                           store_catalog)
from jaxelastic.sweep.engine import (DEFAULT_METHOD, check_method,
                                     check_structural_damping)
from jaxelastic.sweep.envelope import FIGHTER_ENVELOPE, Condition, Envelope, conditions
from jaxelastic.sweep.stores import (EMPTY, Catalog, Configurations, enumerate_configurations,
                                     load_catalog, store_database)
from jaxelastic.system import InputError

DEFAULT_MACHS = (0.8, 0.9)
# The default coupled basis: 32 coupled modes of 96 fictitious-mass aircraft modes and 12
# clamped modes per store, the basis the accuracy study verified against the direct path on
# every branch (docs/clearance-accuracy.md). With G_STRUCT its flags agree with 48 : 144 : 18
# to 0.013 in margin at the 1.15 line (279 against 284 flagged) and its damping is within
# 0.005 on all but 15 of 3,584 paths (docs/clearance.md, "Mode count and structural damping").
N_MODES, N_AIRCRAFT, N_STORE_MODES = 32, 96, 12
# Hysteretic structural damping of every coupled mode: seed 001's g = 0.02 ("reduced to a
# minimum of 0.02" over the service life). Without it the nearly undamped tank modes (store
# aerodynamics neglected) cross g = 0 so shallowly that their margins do not converge in mode
# count (docs/clearance.md, "Mode count and structural damping").
G_STRUCT = 0.02
STORE_AERO = ("increments", "none")


@dataclass
class Database:
    """Steps 1 and 2: the modal and aerodynamic databases of one boundary condition.

    Attributes:
        fighter: the structural model. aircraft: fictitious-mass aircraft modes.
        k: ``(n_k,)`` reduced frequencies; Q: Mach -> ``(n_k, n_A, n_A)`` clean GAF.
        b_ref: reference semichord [m]. source: label of the aerodynamics.
        catalog: parsed catalog; store_modes: entry -> clamped modes; configs: the
        enumerated configurations; aero: the fighter's aerodynamic mesh (store increments).
    """

    fighter: Any
    aircraft: AircraftModes
    k: np.ndarray
    Q: dict
    b_ref: float
    source: str
    catalog: Catalog
    store_modes: dict
    configs: Configurations
    aero: Any = None

    @property
    def store_catalog(self):
        return store_catalog(self.store_modes)


def fighter_database(machs: Sequence[float] = DEFAULT_MACHS, antisymmetric: bool = False,
                     catalog_path: str | None = None, n_aircraft: int = N_AIRCRAFT,
                     n_store_modes: int = N_STORE_MODES) -> Database:
    """Steps 1-2 for the built-in fighter with its doublet-lattice GAFs (cached on disk).

    Args:
        machs: Mach numbers of the GAF tables. antisymmetric: boundary condition.
        catalog_path: store catalog TOML (default: the fighter's).
        n_aircraft: fictitious-mass aircraft modes (step 1; rigid-body modes included).
        n_store_modes: clamped modes per store (step 2).

    Raises:
        InputError: ``n_aircraft`` or ``n_store_modes`` not a positive integer.
    """
    _positive("n_aircraft", n_aircraft)
    _positive("n_store_modes", n_store_modes)
    from jaxelastic.models.fighter import fighter
    from jaxelastic.models.fighter_aero import fighter_aero, reference_semichord
    from jaxelastic.models.fighter_system import aircraft_database, default_k_grid

    catalog = load_catalog(catalog_path)
    f = fighter(antisymmetric=antisymmetric)
    Q, ac = {}, None
    for m in machs:
        ac, table = aircraft_database(m, antisymmetric, n_aircraft)
        Q[float(m)] = np.asarray(table.Q_hh)
    configs = enumerate_configurations(catalog, [s.name for s in f.stations])
    sms = store_database(catalog, f.hard_points["S1"], int(n_store_modes))
    return Database(f, ac, default_k_grid(), Q, float(reference_semichord()),
                    "doublet lattice (models.fighter_aero mesh)", catalog, sms, configs,
                    fighter_aero(f))


BASIS_FIELDS = {"n_modes": "n_modes", "n_aircraft": "n_aircraft",
                "n_store_modes": "n_store_modes"}


def _positive(name: str, value: Any) -> None:
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 1:
        raise InputError(f"{name}: expected a positive integer, got {value!r}")


@dataclass
class Options:
    """Settings of a clearance run (defaults: the built-in job).

    ``n_modes`` coupled modes of the flutter solution are taken from the coupled basis of
    ``n_aircraft`` fictitious-mass aircraft modes and ``n_store_modes`` clamped modes per
    mounted store (:func:`fighter_database`); ``n_modes <= n_aircraft`` (the clean aircraft's
    coupled basis is its aircraft modes).

    ``g_threshold`` (step 4's damping flag) defaults to the onset rule's ``DETECTION_TOL``
    (1e-6): a root within it of neutral is neutral to the screen. At 0 the flag rested on
    the sign of rounding: store modes that move no lifting surface (store aerodynamics
    neglected) have ``|g| ~ 1e-15`` without structural damping: in the default job at
    ``g_struct = 0`` 194 configurations have their largest damping in the envelope in (0, 1e-6],
    and at 0 the flag would add 147 of them for nothing else (docs/clearance.md, "Mode count
    and structural damping").
    """

    machs: tuple = DEFAULT_MACHS
    kind: str = "matched"
    altitudes: tuple | None = None
    envelope: Envelope = FIGHTER_ENVELOPE
    margin: float = 1.15
    g_threshold: float = DETECTION_TOL
    top: float = 1.3
    n_points: int = 24
    n_modes: int = N_MODES
    n_aircraft: int = N_AIRCRAFT
    n_store_modes: int = N_STORE_MODES
    n_states: int = 8
    f_min: float = 1.0
    g_struct: float = G_STRUCT
    store_aero: str = "increments"
    sweep_method: str = DEFAULT_METHOD
    repeat_method: str = DEFAULT_METHOD
    n_critical: int = 10
    chunk_size: int | None = None
    threads: int = 1
    extra: dict = field(default_factory=dict)

    def check(self, labels: dict[str, str] | None = None) -> None:
        """Raise :class:`InputError` naming the bad field (``labels``: field -> the name to
        give instead, e.g. the command-line option)."""
        check_method(self.sweep_method, "sweep_method")
        check_method(self.repeat_method, "repeat_method")
        if self.store_aero not in STORE_AERO:
            raise InputError(f"store_aero: expected one of {', '.join(STORE_AERO)}, got "
                             f"{self.store_aero!r}")
        if not (np.isfinite(self.margin) and 1.0 <= self.margin < self.top):
            raise InputError(f"margin: expected 1 <= margin < top ({self.top}), got "
                             f"{self.margin!r}")
        if not (np.isfinite(self.g_threshold) and self.g_threshold >= 0):
            raise InputError(f"g_threshold: expected a damping >= 0, got {self.g_threshold!r}")
        if int(self.n_critical) != self.n_critical or self.n_critical < 1:
            raise InputError(f"n_critical: expected a positive integer, got {self.n_critical!r}")
        name = {**BASIS_FIELDS, "g_struct": "g_struct", **(labels or {})}
        check_structural_damping(self.g_struct, name["g_struct"])
        for f in BASIS_FIELDS:
            _positive(name[f], getattr(self, f))
        if self.n_modes > self.n_aircraft:
            raise InputError(f"{name['n_modes']}: expected at most {name['n_aircraft']} "
                             f"({self.n_aircraft}) coupled modes, got {self.n_modes}")

    def conditions(self) -> list[Condition]:
        return conditions(self.machs, self.kind, self.altitudes, self.envelope, self.top,
                          self.n_points)


STATUSES = ("cleared", "onset", "unconfirmed", "unstable at start")


def status(found, converged, unstable_start) -> np.ndarray:
    """The status of (configuration, condition) results (arrays of any one shape) as strings
    of :data:`STATUSES`: ``"unstable at start"`` where a root's damping is already
    ``>= DETECTION_TOL`` at the path's first point (whatever else the path shows: a later
    onset on another branch keeps its speed and margin, the status says the path never was
    stable), else ``"onset"`` (found and confirmed), ``"unconfirmed"`` (found, the Newton
    refinement not confirmed) or ``"cleared"`` (no onset below the path's end)."""
    found, conv, start = (np.asarray(x) > 0 for x in (found, converged, unstable_start))
    return np.where(start, STATUSES[3], np.where(~found, STATUSES[0],
                                                 np.where(conv, STATUSES[1], STATUSES[2])))


def flag(results: dict, margin: float, g_threshold: float) -> np.ndarray:
    """Step 4: ``(n,)`` True for a flutter-sensitive configuration (any condition): margin
    below ``margin``, damping in the envelope above ``g_threshold``, an unconfirmed onset, or
    a path unstable at its first point (``unstable_start``)."""
    low = results["margin"] < margin
    damped = results["g_envelope"] > g_threshold
    unconfirmed = (results["found"] > 0) & (results["converged"] == 0)
    start = results["unstable_start"] > 0
    return np.any(low | damped | unconfirmed | start, axis=1)


def rank(names: Sequence[str], results: dict, conds: Sequence[Condition], rows: np.ndarray,
         n: int) -> list[dict]:
    """Step 7: the ``n`` lowest-margin (configuration, condition) pairs among ``rows``."""
    rows = np.asarray(rows, dtype=int)
    if rows.size == 0:
        return []
    m = results["margin"][rows]
    flat = np.argsort(m, axis=None, kind="stable")[:n]
    out = []
    for f in flat:
        r, c = np.unravel_index(f, m.shape)
        i = rows[r]
        found = bool(results["found"][i, c])
        out.append(dict(name=str(names[i]), mach=float(conds[c].mach), condition=conds[c].label,
                        speed=float(results["speed"][i, c]) if found else None,
                        eas=float(results["eas"][i, c]) if found else None,
                        frequency_hz=float(results["frequency_hz"][i, c]) if found else None,
                        margin=float(results["margin"][i, c]), found=found,
                        converged=bool(results["converged"][i, c]),
                        unstable_start=bool(results["unstable_start"][i, c]),
                        status=str(status(results["found"][i, c], results["converged"][i, c],
                                          results["unstable_start"][i, c])),
                        g_envelope=float(results["g_envelope"][i, c])))
    return out


def repeat_with_store_aero(db: Database, model, names: Sequence[str], options: Options,
                           increments: bool = True) -> dict[str, np.ndarray]:
    """Steps 5-6 for the configurations ``names``: store increments (cached per station,
    store geometry and Mach) coupled into each configuration's GAF, and the flutter evaluation
    of :mod:`jaxelastic.sweep.engine` with a minimum-state fit of that GAF. With
    ``increments=False`` the same without store aerodynamics: the sweep's onset confirmed with
    the configuration's own coupled GAF (the sweep's projected fit of the 48-mode
    aircraft table is a few per cent off on the low coupled modes, docs/clearance.md).

    Returns:
        the quantities of :func:`~jaxelastic.sweep.engine.evaluate_configuration` stacked as
        ``(len(names), n_conditions)`` arrays.
    """
    from jaxelastic.models.fighter_system import (embed_aircraft_gaf, increment_coordinates,
                                                  store_increment)
    from jaxelastic.sweep.engine import evaluate_modal

    station_names = [s.name for s in db.fighter.stations]
    cache: dict = {}
    rows = []
    for name in names:
        loads = dict(part.split("=") for part in name.split(","))
        placement = {s: db.store_modes[x] for s, x in loads.items() if x != EMPTY}
        cs = couple(db.aircraft, placement)
        cm = coupled_modes(cs, options.n_modes)
        per_condition = []
        for c, mach in enumerate(np.asarray(model.mach)):
            Q = embed_aircraft_gaf(jnp.asarray(db.Q[float(mach)]), cs)
            mounted = [st for st in station_names if st in placement] if increments else []
            for block, s in enumerate(mounted):
                entry = db.catalog.entry(loads[s])
                key = (s, entry.store, float(mach))  # fuel variants share the geometry
                if key not in cache:
                    cache[key] = np.asarray(store_increment(
                        db.fighter, db.aero, db.aircraft, s, entry.name, placement[s],
                        float(mach), db.k).Q_hh)
                idx = increment_coordinates(cs, block)
                Q = Q.at[:, idx[:, None], idx[None, :]].add(cache[key])
            per_condition.append(evaluate_modal(model, c, cm.omega2, cm.vectors, Q,
                                                options.n_states, options.repeat_method))
        rows.append({k: np.array([np.asarray(p[k]) for p in per_condition])
                     for k in per_condition[0]})
    return {k: np.stack([r[k] for r in rows]) for k in rows[0]}
