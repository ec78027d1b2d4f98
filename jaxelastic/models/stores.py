"""External-store catalog of the built-in fighter: small flexible FE models with pylon and
attachment springs, one statically determined and one overdetermined attachment layout.

Every store hangs from the two hard points of a wing station (forward and rear, ``spacing``
apart, NATO-lug style). Store model nodes::

    0 W1, 1 W2   wing-side forward / rear hard points (their connected DOFs are the
                 store's interface: u_x, u_y, u_z, theta_x at W1 and u_y, u_z at W2)
    2 P1, 3 P2   store-side attachment points, collocated with W1, W2
    4 P3         pylon lower node (ejector rack), below the mid point
    5..          store body nodes along x, body axis ``drop`` below the hard points

Attachment springs W1-P1 (x, y, z, roll) and W2-P2 (y, z) make the statically determined
set of seed 000's numerical example (forward hard point in all DOFs but yaw, rear one in
side and heave, less the forward pitch connection). In the *overdetermined* layout the
forward pitch connection exists too: a spring ``k_pitch`` between the station's wing-side
``theta_y`` at W1 (extra interface DOF, slot 0) and P1's ``theta_y`` (store side), which the
coupling adds as Eq. (14)'s stiffness increment, with a store-side fictitious inertia on
P1's ``theta_y`` for the clamped store modes (Fig. 5 of seed 000).

Catalog (numbers are generic, of the class of real stores; documented in the README):

===============  =======  ======  ========  =========================================
store            mass kg  length  attach    notes
===============  =======  ======  ========  =========================================
tank_full        1270     4.9 m   overdet.  1100 l tank, 1000 kg fuel (270 kg empty)
tank_half         770     4.9 m   overdet.  mass variant of tank_full (same modes)
tank_empty        270     4.9 m   overdet.  mass variant of tank_full (same modes)
heavy_missile     640     4.7 m   determ.   anti-ship class missile on launcher pylon
light_missile     160     3.7 m   determ.   air-to-air class missile on launcher pylon
bomb              480     3.8 m   overdet.  1000 lb class general-purpose bomb
stub_pylon         90     1.0 m   determ.   empty pylon (stub)
===============  =======  ======  ========  =========================================
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np
from jax import Array

from jaxelastic.system import InputError
from jaxelastic.structure.coupling import StoreModes, store_modes, store_with_mass
from jaxelastic.structure.fe import FEModel, dof, fe_model, matrices, rigid_body_vectors

SPACING = 0.76  # m between forward and rear hard points (30 in lugs)
INTERFACE = (("W1", "ux"), ("W1", "uy"), ("W1", "uz"), ("W1", "rx"), ("W2", "uy"), ("W2", "uz"))

# name: body mass [kg] (lumped on the body nodes, excluding pylon), fuel [kg], length [m],
# body radius [m] (for inertia), drop of body axis below the hard points [m], CG x offset
# from the hard-point mid point [m, + aft], body EI [N m^2], overdetermined attachment.
CATALOG: dict[str, dict[str, Any]] = {
    "tank": dict(body=200.0, fuel=1000.0, length=4.9, radius=0.33, drop=0.75, x_cg=0.10,
                 EI=4.0e6, overdetermined=True, pylon=70.0),
    "heavy_missile": dict(body=570.0, fuel=0.0, length=4.7, radius=0.18, drop=0.55,
                          x_cg=-0.15, EI=6.0e6, overdetermined=False, pylon=70.0),
    "light_missile": dict(body=100.0, fuel=0.0, length=3.7, radius=0.09, drop=0.40,
                          x_cg=0.0, EI=1.0e6, overdetermined=False, pylon=60.0),
    "bomb": dict(body=410.0, fuel=0.0, length=3.8, radius=0.18, drop=0.55, x_cg=0.05,
                 EI=8.0e6, overdetermined=True, pylon=70.0),
    "stub_pylon": dict(body=20.0, fuel=0.0, length=1.0, radius=0.08, drop=0.30, x_cg=0.0,
                       EI=2.0e6, overdetermined=False, pylon=70.0),
}
FUEL_STATES = {"tank_full": 1.0, "tank_half": 0.5, "tank_empty": 0.0}

# Attachment springs [N/m, N m/rad] and pylon section (a stiff box).
K_TRANS = 8.0e7
K_ROLL = 6.0e6
K_PITCH = 5.0e6  # forward hard-point pitch connection of an overdetermined attachment
PYLON = dict(EA=2.0e9, GJ=4.0e6, EI_y=1.5e7, EI_z=6.0e6)
STORE_FICTITIOUS_INERTIA = 100.0  # kg m^2 on P1 theta_y for the clamped store modes
N_BODY = 5


@dataclass(frozen=True)
class StoreFE:
    """A store FE model ready for :func:`~jaxelastic.structure.coupling.store_modes`.

    Attributes:
        name: catalog name. fe: the FE model (hard points ``hard_point`` [m] as W1).
        K, M: analysis-set matrices. interface: their interface indices (station order).
        extra: ``(store_dof, slot, stiffness)`` of the overdetermined connections.
        fictitious: store DOF -> store-side fictitious mass ``M_FB``.
        mass: total physical mass [kg], from the FE mass matrix. fuel_mass: fuel in it [kg].
    """

    name: str
    fe: FEModel
    K: Array
    M: Array
    interface: tuple[int, ...]
    extra: tuple[tuple[int, int, float], ...]
    fictitious: dict
    mass: float
    fuel_mass: float


def store_fe(name: str, hard_point: Any = (0.0, 0.0, 0.0), fuel: float | None = None,
             k_trans: float = K_TRANS, k_roll: float = K_ROLL,
             k_pitch: float = K_PITCH, pylon: Mapping[str, float] | None = None,
             connector: Mapping[str, float] | None = None) -> StoreFE:
    """Build a catalog store hanging from a forward hard point at ``hard_point``.

    Args:
        name: a :data:`CATALOG` key or a :data:`FUEL_STATES` key (tank mass variants).
        hard_point: forward wing-side hard point position [m]; the rear one is
            :data:`SPACING` aft.
        fuel: fuel fraction 0..1 (tanks only; default from the name, else full).
        k_trans, k_roll, k_pitch: attachment spring stiffnesses [N/m, N m/rad].
        pylon: section of the pylon's three beams P1-P2, P1-P3, P2-P3 (keys of
            :data:`PYLON`, ``EA`` [N], ``GJ``, ``EI_y``, ``EI_z`` [N m^2]; missing keys from
            :data:`PYLON`). connector: the same for the beam P3-body (the ejector rack
            to the store's middle body node, a vertical beam); its ``EI_y`` resists the
            store's pitch relative to the pylon, its ``GJ`` (torsion about the vertical) the
            store's yaw. The stiffness matrix is linear in each of them.
    """
    base = "tank" if name in FUEL_STATES else name
    if base not in CATALOG:
        raise InputError(f"stores: unknown store {name!r}; catalog: "
                         f"{sorted(set(CATALOG) - {'tank'}) + sorted(FUEL_STATES)}")
    c = CATALOG[base]
    if fuel is None:
        fuel = FUEL_STATES.get(name, 1.0)
    if not 0.0 <= float(fuel) <= 1.0:
        raise InputError(f"fuel: expected a fraction in [0, 1], got {fuel!r}")
    for fname, v in (("k_trans", k_trans), ("k_roll", k_roll), ("k_pitch", k_pitch)):
        if not float(v) > 0:
            raise InputError(f"{fname}: expected a positive stiffness, got {v!r}")
    sections = {}
    for fname, sec in (("pylon", pylon), ("connector", connector)):
        sec = dict(sec or {})
        bad = sorted(set(sec) - set(PYLON))
        if bad:
            raise InputError(f"{fname}: unknown section key {bad[0]!r}; keys: {sorted(PYLON)}")
        for key, v in sec.items():
            if not float(v) >= 0:
                raise InputError(f"{fname}: expected a non-negative {key}, got {v!r}")
        sections[fname] = dict(PYLON, **{k: float(v) for k, v in sec.items()})
    p = np.asarray(hard_point, dtype=float)
    x_mid = p[0] + SPACING / 2
    z_body = p[2] - c["drop"]
    xs = x_mid + c["x_cg"] + np.linspace(-c["length"] / 2, c["length"] / 2, N_BODY)
    X = np.array([p, p + (SPACING, 0, 0), p, p + (SPACING, 0, 0),
                  (x_mid, p[1], p[2] - 0.6 * c["drop"])]
                 + [(x, p[1], z_body) for x in xs])
    py = dict(sections["pylon"], mass=c["pylon"] / (SPACING + 2 * 0.6 * c["drop"]),
              inertia=(0.5, 0, 0), orientation=(0.0, 1.0, 0.0))
    beams = [dict(nodes=(2, 3), **py), dict(nodes=(2, 4), **py), dict(nodes=(3, 4), **py)]
    r = c["radius"]
    body_mass = c["body"] + fuel * c["fuel"]
    body = dict(EA=1e9, GJ=c["EI"], EI_y=c["EI"], EI_z=c["EI"], orientation=(0.0, 1.0, 0.0),
                mass=1.0, inertia=(0.5 * r * r, 0.25 * r * r, 0.25 * r * r))
    beams += [dict(nodes=(5 + i, 6 + i), **body) for i in range(N_BODY - 1)]
    mid = 5 + N_BODY // 2
    beams.append(dict(nodes=(4, mid), **dict(sections["connector"], mass=5.0, inertia=(0.1, 0, 0),
                                             orientation=(0.0, 1.0, 0.0))))
    # body mass lumped on its nodes, each with a rod's share of the pitch/yaw inertia
    share = body_mass / N_BODY
    seg = c["length"] / N_BODY
    J = share * np.array([0.5 * r * r, seg**2 / 12 + 0.25 * r * r, seg**2 / 12 + 0.25 * r * r])
    masses = [dict(node=5 + i, mass=share, inertia=J) for i in range(N_BODY)]
    k1 = np.array([k_trans, k_trans, k_trans, k_roll, 0.0, 0.0])
    k2 = np.array([0.0, k_trans, k_trans, 0.0, 0.0, 0.0])
    springs = [dict(nodes=(0, 2), stiffness=k1), dict(nodes=(1, 3), stiffness=k2)]
    # W1, W2 keep only their connected components; the rest belong to the aircraft.
    fe = fe_model(X, beams=beams, masses=masses, springs=springs,
                  spc=[(0, "56"), (1, "1456")])
    K, M = matrices(fe)
    names = {"W1": 0, "W2": 1}
    interface = tuple(dof(fe, names[n], comp) for n, comp in INTERFACE)
    extra, fict = (), {}
    if c["overdetermined"]:
        p1_ry = dof(fe, 2, "ry")
        extra = ((p1_ry, 0, float(k_pitch)),)
        fict = {p1_ry: STORE_FICTITIOUS_INERTIA}
    ex = np.asarray(rigid_body_vectors(fe, p))[:, 0]
    total = float(ex @ np.asarray(M) @ ex)
    return StoreFE(name, fe, K, M, interface, extra, fict, total, fuel * c["fuel"])


def clamped_modes(store: StoreFE, n_modes: int = 6) -> StoreModes:
    """:func:`~jaxelastic.structure.coupling.store_modes` of a catalog store."""
    return store_modes(store.K, store.M, store.interface, n_modes,
                       extra_connections=store.extra, store_fictitious_mass=store.fictitious)


def tank_variant(modes: StoreModes, tank: StoreFE) -> StoreModes:
    """Reuse a tank's clamped modes with another fuel state's mass (seed 000, Eq. 11)."""
    return store_with_mass(modes, tank.M)

