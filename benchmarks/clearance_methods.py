"""Clearance: the flutter method of the sweep (step 3) and of the repeat (step 6) compared.

Built-in fighter, default catalog, doublet-lattice GAFs at Mach 0.8 and 0.9 (matched points),
24 points per path, 8 aerodynamic states, by default 16 coupled modes of 48 aircraft and 6 store
modes (the default job's basis before the mode-count study, that of the first recorded figures;
``--basis 32:96:12 --g-struct 0.02``, the job's defaults now, write their own RESULTS.md
section), on N
configurations spread evenly over the catalog's enumeration order. For each method of
:data:`jaxelastic.sweep.engine.METHODS` ("state-space": roots of one minimum-state fit per
Mach; "g", "pk": the tabulated GAF, point by point on the matched path), in this process:

* compilation of the chunk function;
* the sweep of the N configurations, interleaved chunk by chunk (chunk 1 by methods A, B, C,
  chunk 2 by A, B, C, ...; ``--repeats`` passes), the fastest pass per method reported
  (the machine is shared);
* agreement: per (configuration, Mach), whether an onset was found (the engine's per-branch
  rule), whether the refinement confirmed it, whether the path is unstable at its first
  point (``unstable_start``), and the relative difference of the flutter speed of onsets both methods
  confirmed; the configurations step 4 flags (:func:`jaxelastic.sweep.clearance.flag`);
* step 6 for the C lowest-margin confirmed cases (no store increments: the confirmation
  with the case's own coupled GAF, the same evaluation as with increments): time per case
  and agreement.

Besides the three methods (their fits physically weighted, the default), the variant
``state-space/uniform`` runs the state-space method with uniformly weighted fits (the engine's
fits before physical weighting), in the same interleaving, for the before/after comparison; it
does not take part in the choice of the default.

Run:  python benchmarks/clearance_methods.py [--configs 32] [--chunk 8] [--repeats 1]
      [--cases 2] [--tol 0.005] [--methods state-space,state-space/uniform,g,pk]
      [--basis 16:48:6] [--g-struct 0] [--save FILE.npz] [--write] [--small]
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import itertools  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

import jaxelastic  # noqa: E402,F401
from jaxelastic.sweep.clearance import (Options, fighter_database, flag,  # noqa: E402
                                        repeat_with_store_aero)
from jaxelastic.sweep.engine import METHODS, STATE_SPACE, sweep_model  # noqa: E402
from jaxelastic.sweep.run import compute_chunk, padded_chunks  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from clearance_mode_count import parse_basis  # noqa: E402


RECORDED_BASIS = "16:48:6"
UNIFORM = STATE_SPACE + "/uniform"  # the state-space method with uniformly weighted fits
VARIANTS = {m: (m, "physical") for m in METHODS} | {UNIFORM: (STATE_SPACE, "uniform")}


def compare(a: dict, b: dict) -> dict:
    """Agreement of two result sets of the same (configuration, condition) pairs."""
    both = (a["found"] > 0) & (b["found"] > 0) & (a["converged"] > 0) & (b["converged"] > 0)
    rel = np.abs(a["speed"] - b["speed"]) / np.where(both, b["speed"], 1.0)
    relf = np.abs(a["frequency_hz"] - b["frequency_hz"]) / np.where(both, b["frequency_hz"], 1.0)
    differs = (a["found"] > 0) != (b["found"] > 0)
    return dict(both=int(both.sum()), found_differs=int(differs.sum()),
                max_rel=float(np.max(np.where(both, rel, 0.0))),
                max_rel_f=float(np.max(np.where(both, relf, 0.0))),
                beyond=[tuple(map(int, ij)) for ij in np.argwhere(both & (rel > 1e-6))])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--configs", type=int, default=32)
    ap.add_argument("--chunk", type=int, default=8)
    ap.add_argument("--repeats", type=int, default=1)
    ap.add_argument("--cases", type=int, default=2, help="step-6 cases timed per method")
    ap.add_argument("--tol", type=float, default=0.005, help="agreement on confirmed onsets")
    ap.add_argument("--methods", default=",".join(VARIANTS),
                    help=f"comma-separated subset of {', '.join(VARIANTS)}")
    ap.add_argument("--basis", default=RECORDED_BASIS,
                    help="n_modes:n_aircraft:n_store_modes of the coupled basis (default "
                         f"{RECORDED_BASIS}, the basis of the first recorded figures)")
    ap.add_argument("--g-struct", type=float, default=0.0,
                    help="structural damping of every coupled mode (default 0, that of the "
                         "first recorded figures; the job's default is 0.02)")
    ap.add_argument("--save", help="write every variant's step-3 results to this .npz")
    ap.add_argument("--write", action="store_true", help="record in benchmarks/RESULTS.md")
    ap.add_argument("--small", action="store_true",
                    help="CI mode: 4 configurations, 8 modes, 8 points, 4 states, 1 case")
    a = ap.parse_args()
    variants = [v for v in a.methods.split(",") if v]
    bad = [v for v in variants if v not in VARIANTS]
    if bad or not variants:
        ap.error(f"--methods: expected some of {', '.join(VARIANTS)}, got {a.methods!r}")
    try:
        n_modes, n_aircraft, n_store_modes = parse_basis(a.basis)
    except ValueError as e:
        ap.error(str(e).replace("--bases", "--basis"))
    if a.small:
        opt = Options(n_points=8, n_modes=8, n_aircraft=48, n_store_modes=6, n_states=4,
                      g_struct=a.g_struct)
        a.configs, a.chunk, a.repeats, a.cases = 4, 4, 1, 1
    else:
        opt = Options(n_modes=n_modes, n_aircraft=n_aircraft, n_store_modes=n_store_modes,
                      g_struct=a.g_struct)
    db = fighter_database(opt.machs, n_aircraft=opt.n_aircraft, n_store_modes=opt.n_store_modes)
    conds = opt.conditions()
    pick = np.unique(np.linspace(0, len(db.configs) - 1, a.configs).round().astype(int))
    configs = db.configs.subset(pick)
    models = {v: sweep_model(db.aircraft, db.store_catalog, db.k, [db.Q[c.mach] for c in conds],
                             db.b_ref, conds, opt.n_modes, opt.n_states, opt.f_min,
                             opt.g_struct, method=VARIANTS[v][0], weights=VARIANTS[v][1])
              for v in variants}
    chunks = -(-len(configs) // a.chunk)
    compile_s = {}
    for m, model in models.items():
        _, rows = next(padded_chunks(configs.indices, a.chunk, [0]))
        t0 = time.perf_counter()
        compute_chunk(model, rows)
        compile_s[m] = time.perf_counter() - t0
        print(f"{m}: compile + first chunk {compile_s[m]:.1f} s", flush=True)
    # Interleaved: every chunk by every method in turn, so the methods share the machine's
    # load; a repeat beyond the first times the chunks again in the same order.
    times = {m: [0.0] * a.repeats for m in variants}
    parts = {m: [] for m in variants}
    for r in range(a.repeats):
        for c, rows in padded_chunks(configs.indices, a.chunk, range(chunks)):
            for m in variants:
                t0 = time.perf_counter()
                out = compute_chunk(models[m], rows)
                times[m][r] += time.perf_counter() - t0
                if r == 0:
                    parts[m].append(out)
            print(f"repeat {r} chunk {c}: " + ", ".join(f"{m} {times[m][r]:.1f} s"
                                                        for m in variants), flush=True)
    results = {m: {q: np.concatenate([p[q] for p in parts[m]])[:len(configs)]
                   for q in parts[m][0]} for m in variants}
    if a.save:
        np.savez(a.save, names=np.array(configs.names), conditions=[c.label for c in conds],
                 **{f"{m}:{q}": v for m, res in results.items() for q, v in res.items()})
    n = len(configs)
    pairs = {(x, y): compare(results[x], results[y]) for x, y in itertools.combinations(variants, 2)}
    flags = {m: flag(results[m], opt.margin, opt.g_threshold) for m in variants}
    for (x, y), v in pairs.items():
        print(f"{x} vs {y}: {v}", flush=True)

    # Step 6 (confirmation with each case's own GAF) for the lowest-margin cases pk confirmed
    # (or, without pk, the first variant run).
    ref = results["pk" if "pk" in variants else variants[0]]
    ok = (ref["found"] > 0) & (ref["converged"] > 0)
    order = np.argsort(np.where(ok, ref["margin"], np.inf).min(axis=1), kind="stable")
    names = [configs.names[i] for i in order[:a.cases] if ok[i].any()] or list(configs.names[:1])
    rep_t = {m: [] for m in variants}
    rep = {}

    def repeat(m, cases):
        o = Options(**{**opt.__dict__, "repeat_method": VARIANTS[m][0]})
        return repeat_with_store_aero(db, models[m], cases, o, False)

    for m in variants:  # warm-up: compile the single-case evaluation of each method
        repeat(m, names[:1])
    for r in range(max(a.repeats, 2)):
        for m in variants:
            t0 = time.perf_counter()
            rep[m] = repeat(m, names)
            rep_t[m].append(time.perf_counter() - t0)
    rep_pairs = {(x, y): compare(rep[x], rep[y]) for x, y in itertools.combinations(variants, 2)}

    # The choice of the default: among the methods with their default (physical) fits.
    candidates = [m for m in variants if m in METHODS]

    def agrees(m, table):
        return all(v["max_rel"] <= a.tol for k, v in table.items()
                   if m in k and set(k) <= set(candidates))

    best = {}
    for step, t, table in (("sweep", times, pairs), ("repeat", rep_t, rep_pairs)):
        ok_m = [m for m in candidates if agrees(m, table)]
        best[step] = min(ok_m, key=lambda m: min(t[m])) if ok_m else "none"
    lines = [
        f"Command: `python benchmarks/clearance_methods.py --configs {a.configs} --chunk "
        f"{a.chunk} --repeats {a.repeats} --cases {a.cases} --tol {a.tol:g} --methods "
        f"{','.join(variants)}" + (" --small" if a.small else "")
        + ("" if a.basis == RECORDED_BASIS else f" --basis {a.basis}")
        + (f" --g-struct {a.g_struct:g}" if a.g_struct else "") + " --write`",
        "",
        f"{n} configurations (every {len(db.configs) // max(n - 1, 1)}th of the "
        f"{len(db.configs)} in enumeration order) x Mach {', '.join(f'{m:g}' for m in opt.machs)} "
        f"matched points, {opt.n_points} points per path, {opt.n_modes} coupled modes "
        f"(of {opt.n_aircraft} aircraft and {opt.n_store_modes} store modes), "
        f"{opt.n_states} aerodynamic states, structural damping {opt.g_struct:g} (state-space; fits physically weighted, "
        f"`{UNIFORM}`: uniformly weighted), chunks of {a.chunk}; one process, "
        f"methods interleaved chunk by chunk, {a.repeats} pass(es), fastest kept.",
        "",
        "Step 3, the sweep:",
        "",
        "| method | compile + first chunk [s] | sweep [s] | per configuration [ms] | "
        "onsets found | confirmed | unstable at start | flagged (step 4) |",
        "|---|---|---|---|---|---|---|---|",
    ]
    for m in variants:
        res, t = results[m], min(times[m])
        found = res["found"] > 0
        lines.append(f"| {m} | {compile_s[m]:.1f} | {t:.2f} | {1e3 * t / n:.1f} | "
                     f"{int(found.sum())} | {int((found & (res['converged'] > 0)).sum())} | "
                     f"{int((res['unstable_start'] > 0).sum())} | {int(flags[m].sum())} |")
    lines += ["", "| methods | onsets both confirmed | max rel. diff. V_f | max rel. diff. f | "
              "found differs | pairs beyond 1e-6 (configuration, condition) |",
              "|---|---|---|---|---|---|"]
    for (x, y), v in pairs.items():
        beyond = ", ".join(f"{configs.names[i]} / {conds[c].label}" for i, c in v["beyond"])
        lines.append(f"| {x} vs {y} | {v['both']} | {v['max_rel']:.2e} | {v['max_rel_f']:.2e} | "
                     f"{v['found_differs']} | {beyond or '-'} |")
    within = {(x, y): bool(np.all(flags[y][flags[x]])) for x in variants for y in variants
              if x != y}
    same = {(x, y): bool(np.array_equal(flags[x], flags[y]))
            for x, y in itertools.combinations(variants, 2)}
    lines += ["", "Flagged configurations (step 4) of one method all flagged by another: "
              + ", ".join(f"{x} in {y}: {v}" for (x, y), v in within.items()) + "; the same "
              "set: " + ", ".join(f"{x} and {y}: {v}" for (x, y), v in same.items()) + ".", "",
              f"Step 6 (confirmation with each case's own coupled GAF, no increments; "
              f"{len(names)} cases x {len(conds)} conditions):", "",
              "| method | per case [s] |", "|---|---|"]
    for m in variants:
        lines.append(f"| {m} | {min(rep_t[m]) / max(len(names), 1):.2f} |")
    lines += ["", "| methods | onsets both confirmed | max rel. diff. V_f | found differs |",
              "|---|---|---|---|"]
    for (x, y), v in rep_pairs.items():
        lines.append(f"| {x} vs {y} | {v['both']} | {v['max_rel']:.2e} | {v['found_differs']} |")
    lines += ["", f"Fastest method (of {', '.join(candidates)}) whose confirmed onsets agree "
              f"with all the others' within {100 * a.tol:g} % on every case both confirm: "
              f"sweep {best['sweep']}, repeat {best['repeat']}."]
    body = "\n".join(lines)
    print(body)
    if a.write:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from results_file import write_section

        title = "Clearance: method per step (benchmarks/clearance_methods.py)"
        write_section(title + ("" if a.basis == RECORDED_BASIS else f", basis {a.basis}")
                      + (f", structural damping g = {a.g_struct:g}" if a.g_struct else ""), body)


if __name__ == "__main__":
    main()
