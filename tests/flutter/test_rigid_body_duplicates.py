"""p-k continuation of a free aircraft: the rigid-body branches keep their zero roots.

tests/references/fighter_rigid_roots_clean.npz and fighter_rigid_roots_tanks.npz are the coupled
path of benchmarks/clearance_accuracy.py (``Setup.build(n_aircraft=96, n_store_modes=12)
.paths(label, 32)``, the coupled system truncated; this repository at commit 7b46464): the
built-in fighter, 96 fictitious-mass aircraft modes plus 12 clamped modes per store, Mach 0.8
doublet-lattice GAF, sea-level density; ``clean`` with its 20 lowest coupled modes, ``all tanks
full`` (S1-S3 ``tank_full``) with 32. Coordinates 0-2 are the rigid-body modes (mass-orthonormal
coupled eigenvectors: any mix of surge, heave and pitch), their stiffness 1e-9 by rounding.

Before the fix in ``flutter.pk`` (measured at 40, 70, 100 m/s): clean, the two zero roots
(surge and altitude, ``D(0)`` singular of rank n - 2, roots 3e-5 1/s apart by rounding,
eigenvector MAC 6e-4) were taken for one root and the later re-seeded onto the 17.5 Hz elastic
root (110.1 rad/s), which two branches then carried; all tanks full, two rigid in-vacuo modes
picked the same zero root and the re-seed landed on the 16.2 Hz elastic root (101.8 rad/s),
whose own branch was then flagged and later restarted onto another branch's root: 0.27 in g
against the direct path (benchmarks/RESULTS.md, clearance accuracy at 32 modes).
"""

import os

import jax.numpy as jnp
import numpy as np
import pytest

from jaxelastic import AeroelasticSystem, flutter

REF = os.path.join(os.path.dirname(__file__), os.pardir, "references")
SPEEDS = jnp.asarray([40.0, 70.0, 100.0])  # m/s
N_RIGID = 3
RIGID_MAX = 5.0  # rad/s: the short period is 0.8-2.0 rad/s here, the lowest elastic mode 44 rad/s


def _system(name: str) -> AeroelasticSystem:
    d = np.load(os.path.join(REF, name))
    return AeroelasticSystem.create(d["M"], d["K"], d["k"], d["Q"], float(d["b_ref"]), float(d["rho"]))


@pytest.mark.parametrize("name, rigid_flagged", [("fighter_rigid_roots_clean.npz", False),
                                                 ("fighter_rigid_roots_tanks.npz", True)])
def test_rigid_branches_stay_rigid_and_elastic_roots_are_carried_once(name, rigid_flagged):
    system = _system(name)
    r = flutter.solve(system, SPEEDS)
    s, ok = np.asarray(r.s), np.asarray(r.converged)
    # every rigid-body branch stays on a rigid-body root (short period or zero roots)
    assert np.abs(s[:N_RIGID]).max() < RIGID_MAX, s[:N_RIGID]
    # every elastic branch converged, on a root of its own
    assert ok[N_RIGID:].all()
    el = s[N_RIGID:]
    gap = np.abs(el[:, None, :] - el[None, :, :]) + np.where(np.eye(len(el), dtype=bool)[..., None], np.inf, 0)
    assert gap.min() > 1e-3
    # each elastic branch at the first speed is the root of its own in-vacuo mode (MAC)
    omega0 = np.sqrt(np.maximum(np.linalg.eigvalsh(np.asarray(system.K)), 0.0))
    assert np.abs(np.abs(el[:, 0].imag) - omega0[N_RIGID:]).max() < 0.02 * omega0[N_RIGID:].max()
    if not rigid_flagged:  # clean: the two zero roots are two roots, neither flagged
        assert ok[:N_RIGID].all()


def test_same_root_with_independent_eigenvectors_is_not_a_duplicate():
    """``_duplicates`` with eigenvectors: one root with two independent null vectors (a
    semisimple double root) is two roots; with the same vector it is a duplicate."""
    from jaxelastic.flutter.pk import _duplicates
    s = jnp.asarray([1e-5j, 3e-5j, 5.0 + 2.0j])
    x = jnp.asarray([[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]], dtype=complex)
    scale = jnp.asarray(1000.0)  # DUPLICATE * scale = 1e-4: the first two roots coincide
    assert _duplicates(s, scale).tolist() == [False, True, False]  # roots alone
    assert _duplicates(s, scale, x).tolist() == [False, False, False]
    assert _duplicates(s, scale, x.at[1].set(x[0] * 1j)).tolist() == [False, True, False]
