"""Clearance sweep: error of the aircraft-table fit projected on the low coupled modes.

The sweep (jaxelastic.sweep.engine) fits the GAF table of the 48 fictitious-mass aircraft
modes once per Mach number (minimum state, 8 states) and projects the fit on each
configuration's coupled modes. This script measures, for named configurations of the built-in
fighter (doublet-lattice tables, Mach 0.8 and 0.9 matched points, the default job's settings),
the largest relative error over ``0 < k <= k_max`` of the projected fit against the projected
table, ``||X_A^T (Q~ - Q) X_A||_F / ||X_A^T Q X_A||_F`` on the 6 lowest elastic coupled modes
(above 1 Hz, the block that carries store flutter), for the fit weightings of
:data:`jaxelastic.sweep.engine.FIT_WEIGHTS` ("physical": Karpel-style weights of the aircraft
modes at each path's reference point, the default; "uniform").

Run:  python benchmarks/clearance_fit_error.py [--k-max 0.2 0.5] [--write]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402

import jax  # noqa: E402
import jax.numpy as jnp  # noqa: E402
import numpy as np  # noqa: E402

from jaxelastic.structure.coupling import couple_table, coupled_modes  # noqa: E402
from jaxelastic.sweep.clearance import Options, fighter_database  # noqa: E402
from jaxelastic.sweep.engine import FIT_WEIGHTS, project_on_modes, sweep_model  # noqa: E402

CONFIGURATIONS = ("S1=-,S2=-,S3=-,S4=-", "S1=-,S2=-,S3=-,S4=heavy_missile",
                  "S1=tank_full,S2=tank_full,S3=-,S4=heavy_missile",
                  "S1=tank_full,S2=tank_full,S3=heavy_missile,S4=-",
                  "S1=tank_full,S2=heavy_missile,S3=light_missile,S4=-")


def low_mode_error(model, c: int, XA, omega2, k_max: float, n_low: int = 6) -> float:
    """The error measure of the module docstring for condition ``c`` of ``model``."""
    k = np.asarray(model.k)
    Qr, fit_r = project_on_modes(XA, model.Q[c], jax.tree.map(lambda a: a[c], model.fit))
    el = np.nonzero(np.sqrt(np.maximum(np.asarray(omega2), 0)) / (2 * np.pi) > 1.0)[0][:n_low]
    sel = (k > 0) & (k <= k_max)
    A = np.asarray(Qr)[sel][:, el][:, :, el]
    B = np.asarray(fit_r.tabulate(k))[sel][:, el][:, :, el]
    return float(np.max(np.linalg.norm(B - A, axis=(1, 2)) / np.linalg.norm(A, axis=(1, 2))))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--k-max", type=float, nargs="+", default=[0.2, 0.5])
    ap.add_argument("--write", action="store_true", help="record in benchmarks/RESULTS.md")
    a = ap.parse_args()
    # the basis of the recorded figures (16 : 48 : 6 without structural damping, the defaults
    # until the mode-count study)
    opt = Options(n_modes=16, n_aircraft=48, n_store_modes=6, g_struct=0.0)
    db = fighter_database(opt.machs, n_aircraft=opt.n_aircraft, n_store_modes=opt.n_store_modes)
    conds = opt.conditions()
    models = {w: sweep_model(db.aircraft, db.store_catalog, db.k, [db.Q[c.mach] for c in conds],
                             db.b_ref, conds, opt.n_modes, opt.n_states, opt.f_min,
                             opt.g_struct, weights=w) for w in FIT_WEIGHTS}
    head = " | ".join(f"{w}, k <= {km:g}" for km in a.k_max for w in FIT_WEIGHTS)
    lines = [f"Command: `python benchmarks/clearance_fit_error.py --k-max "
             f"{' '.join(f'{km:g}' for km in a.k_max)} --write`", "",
             f"Built-in fighter, doublet-lattice tables of {db.aircraft.n_modes} fictitious-mass "
             f"modes, {opt.n_states}-state minimum-state fit per Mach, {opt.n_modes} coupled "
             "modes; largest relative error of the projected fit on the 6 lowest elastic "
             "coupled modes over 0 < k <= k_max (module docstring).", "",
             f"| configuration | condition | {head} |",
             "|---|---|" + "---|" * (len(a.k_max) * len(FIT_WEIGHTS))]
    for name in CONFIGURATIONS:
        i = list(db.configs.names).index(name)
        cs = couple_table(models["physical"].table, jnp.asarray(db.configs.indices[i]))
        cm = coupled_modes(cs, opt.n_modes)
        XA = cm.vectors[:cs.n_aircraft]
        for c, cond in enumerate(conds):
            errs = [low_mode_error(models[w], c, XA, cm.omega2, km)
                    for km in a.k_max for w in FIT_WEIGHTS]
            lines.append(f"| {name} | {cond.label} | "
                         + " | ".join(f"{100 * e:.2f} %" for e in errs) + " |")
            print(lines[-1], flush=True)
    body = "\n".join(lines)
    print(body)
    if a.write:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from results_file import write_section

        write_section("Clearance: sweep fit error on the low coupled modes "
                      "(benchmarks/clearance_fit_error.py)", body)


if __name__ == "__main__":
    main()
