"""``jaxelastic clearance``: the store flutter clearance job and its report folder.

``jaxelastic clearance [--out DIR] [--resume] [--workers N | --scheduler ADDR] [--json] ...``
runs seed 000's process (:mod:`jaxelastic.sweep.clearance`) on the built-in fighter and the
default catalog (1,792 configurations, Mach 0.8 and 0.9, matched points) unless told
otherwise, prints the table of the most critical configurations and writes the report folder:

* ``sweep.h5``: the result store (:mod:`jaxelastic.sweep.results`), resumable;
* ``summary.csv``: one row per configuration and condition;
* ``summary.json``: the ``--json`` document plus the options and the sensitive cases;
* ``ranked.png``, ``vgf.png``, ``margin_map.png``: flutter margin of every configuration,
  ranked; V-g-f of the critical cases; station-by-store map of the lowest margin.

``--sweep-method`` (step 3) and ``--repeat-method`` (step 6) choose the flutter method that
finds the onsets, ``state-space``, ``g`` or ``pk`` (:data:`jaxelastic.sweep.engine.METHODS`;
docs/clearance.md); the sweep's method is part of the store's identity, so ``--resume`` refuses
a store written with another.

``--modes`` coupled modes (default 32) are taken from ``--aircraft-modes`` fictitious-mass
aircraft modes (96) and ``--store-modes`` clamped modes per store (12), the basis verified
against the direct path and converged in mode count with the default structural damping
(docs/clearance.md, "Mode count and structural damping").

``--g-struct G`` gives every coupled mode the hysteretic structural damping ``G`` (default
0.02, seed 001's; ``--g-struct 0`` for none: docs/clearance.md, "Mode count and structural
damping", for what that changes).

``--json`` prints ``{"configurations": N, "mach": [...], "elapsed_s": ..., "sweep_method",
"repeat_method", "n_modes", "aircraft_modes", "store_modes", "critical": [{"name", "mach",
"speed", "frequency_hz", "margin", "status"}, ...]}``; ``status`` is one of :data:`jaxelastic.sweep.clearance.STATUSES` ("unstable at start":
a root already unstable at the path's first point).
A progress bar is drawn on stderr when stdout is a terminal and ``--json`` is off. Exit codes:
0 done, 1 a critical case whose onset did not converge, 2 bad input.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import sys
import time
import numpy as np

from jaxelastic.sweep.clearance import G_STRUCT, N_AIRCRAFT, N_MODES, N_STORE_MODES
from jaxelastic.sweep.engine import DEFAULT_METHOD, METHODS
from jaxelastic.system import InputError


def add_clearance_arguments(p: argparse.ArgumentParser) -> None:
    """Options of the ``clearance`` sub-command."""
    p.add_argument("--out", help="report folder (default: a new clearance-<time> folder)")
    p.add_argument("--resume", action="store_true", help="complete the sweep stored in --out")
    p.add_argument("--workers", type=int, help="run chunks on a local Dask cluster of N workers")
    p.add_argument("--scheduler", help="run chunks on the Dask scheduler at ADDRESS")
    p.add_argument("--catalog", help="store catalog TOML (default: the fighter's)")
    p.add_argument("--mach", default="0.8,0.9", help="comma-separated Mach numbers")
    p.add_argument("--altitude", help="fixed-density sweeps at these altitudes [m] "
                                      "(comma-separated) instead of matched points")
    p.add_argument("--antisymmetric", action="store_true", help="antisymmetric boundary condition")
    p.add_argument("--select", action="append", default=[],
                   help="keep configurations with STATION=STORE (repeatable)")
    p.add_argument("--limit", type=int, help="analyse only the first N selected configurations")
    p.add_argument("--margin", type=float, default=1.15, help="required V_f / V_D (EAS)")
    p.add_argument("--store-aero", default="increments", choices=("increments", "none"),
                   help="steps 5-6: repeat the critical cases with store aerodynamics")
    p.add_argument("--sweep-method", default=DEFAULT_METHOD, metavar="|".join(METHODS),
                   help=f"flutter method of the sweep, step 3 (default {DEFAULT_METHOD})")
    p.add_argument("--repeat-method", default=DEFAULT_METHOD, metavar="|".join(METHODS),
                   help="flutter method of the repeat of the critical cases, step 6 "
                        f"(default {DEFAULT_METHOD})")
    p.add_argument("--critical", type=int, default=10, help="critical cases reported")
    p.add_argument("--chunk", type=int, help="configurations per chunk (default: by memory)")
    p.add_argument("--modes", type=int, default=N_MODES,
                   help=f"coupled modes in the flutter solution (default {N_MODES})")
    p.add_argument("--aircraft-modes", type=int, default=N_AIRCRAFT,
                   help="fictitious-mass aircraft modes of the coupled basis, step 1 "
                        f"(default {N_AIRCRAFT})")
    p.add_argument("--store-modes", type=int, default=N_STORE_MODES,
                   help=f"clamped modes per store of the coupled basis, step 2 "
                        f"(default {N_STORE_MODES})")
    p.add_argument("--g-struct", type=float, default=G_STRUCT,
                   help="hysteretic structural damping g of every coupled mode "
                        f"(default {G_STRUCT:g})")
    p.add_argument("--json", action="store_true", help="print one JSON document")


def _floats(name: str, text: str) -> tuple[float, ...]:
    try:
        return tuple(float(t) for t in text.split(","))
    except ValueError:
        raise InputError(f"{name}: expected comma-separated numbers, got {text!r}") from None


def run_clearance(args: argparse.Namespace) -> int:
    """Run the sub-command on parsed arguments (raises :class:`InputError` on bad input)."""
    from jaxelastic.sweep import clearance as cl
    from jaxelastic.sweep.engine import check_method, sweep_model
    from jaxelastic.sweep.run import run_sweep
    from jaxelastic.sweep.stores import select

    t0 = time.perf_counter()
    if args.workers is not None and args.scheduler is not None:
        raise InputError("--workers: give --workers or --scheduler, not both")
    if args.limit is not None and args.limit < 1:
        raise InputError(f"--limit: expected a positive integer, got {args.limit}")
    check_method(args.sweep_method, "--sweep-method")
    check_method(args.repeat_method, "--repeat-method")
    altitudes = _floats("--altitude", args.altitude) if args.altitude else None
    options = cl.Options(machs=_floats("--mach", args.mach),
                         kind="fixed" if altitudes else "matched", altitudes=altitudes,
                         margin=args.margin, store_aero=args.store_aero,
                         sweep_method=args.sweep_method, repeat_method=args.repeat_method,
                         n_critical=args.critical, chunk_size=args.chunk, n_modes=args.modes,
                         n_aircraft=args.aircraft_modes, n_store_modes=args.store_modes,
                         g_struct=args.g_struct)
    options.check({"n_modes": "--modes", "n_aircraft": "--aircraft-modes",
                   "n_store_modes": "--store-modes", "g_struct": "--g-struct"})
    conds = options.conditions()
    out = args.out or time.strftime("clearance-%Y%m%d-%H%M%S")
    if args.resume and not os.path.isdir(out):
        raise InputError(f"--resume: no report folder {out!r}")
    os.makedirs(out, exist_ok=True)
    db = cl.fighter_database(sorted(set(options.machs)), args.antisymmetric, args.catalog,
                             options.n_aircraft, options.n_store_modes)
    configs = db.configs
    wants = {}
    for item in args.select:
        if "=" not in item:
            raise InputError(f"--select: expected STATION=STORE, got {item!r}")
        s, x = item.split("=", 1)
        wants.setdefault(s, []).append(x)
    if wants:
        configs = select(configs, wants, catalog=db.catalog)
    if args.limit:
        configs = configs.subset(np.arange(min(args.limit, len(configs))))
    model = sweep_model(db.aircraft, db.store_catalog, db.k, [db.Q[c.mach] for c in conds],
                        db.b_ref, conds, options.n_modes, options.n_states, options.f_min,
                        options.g_struct, method=options.sweep_method)
    client = None
    if args.workers is not None or args.scheduler is not None:
        from jaxelastic.sweep.distributed import connect
        client = connect(args.scheduler, args.workers)
    show = sys.stdout.isatty() and not args.json
    try:
        with run_sweep(model, configs, os.path.join(out, "sweep.h5"), options.chunk_size,
                       args.resume, options.threads, show, client) as store:
            results = store.read()
    finally:
        if client is not None:
            client.close()
    flagged = cl.flag(results, options.margin, options.g_threshold)
    rows = np.nonzero(flagged)[0] if flagged.any() else np.arange(len(configs))
    labels = [c.label for c in conds]
    critical = cl.rank(results["name"], results, conds, rows, options.n_critical)
    if critical:
        names = list(dict.fromkeys(c["name"] for c in critical))
        row = dict(zip(names, range(len(names))))
        steps = {"confirmed": cl.repeat_with_store_aero(db, model, names, options, False)}
        if options.store_aero == "increments":
            steps["store_aero"] = cl.repeat_with_store_aero(db, model, names, options, True)
        for c in critical:
            j, k = row[c["name"]], labels.index(c["condition"])
            for step, res in steps.items():
                hit = bool(res["found"][j, k])
                c[step] = dict(margin=float(res["margin"][j, k]), found=hit,
                               converged=bool(res["converged"][j, k]),
                               status=str(cl.status(hit, res["converged"][j, k],
                                                    res["unstable_start"][j, k])),
                               speed=float(res["speed"][j, k]) if hit else None,
                               frequency_hz=float(res["frequency_hz"][j, k]) if hit else None)
        last = "store_aero" if "store_aero" in steps else "confirmed"
        for c in critical:  # the top-level figures are the final step's (step 7 ranks them)
            c["sweep"] = {q: c[q] for q in ("margin", "speed", "eas", "frequency_hz", "found",
                                            "converged", "status", "g_envelope")}
            c.update({q: c[last][q] for q in ("margin", "speed", "frequency_hz", "found",
                                              "converged", "status")})
            c.pop("eas")
            c.pop("g_envelope")
            c.pop("unstable_start")
        critical.sort(key=lambda c: c["margin"])
    elapsed = time.perf_counter() - t0
    doc = {"configurations": len(configs), "mach": list(options.machs),
           "elapsed_s": elapsed, "sweep_method": options.sweep_method,
           "repeat_method": options.repeat_method, "n_modes": options.n_modes,
           "aircraft_modes": options.n_aircraft, "store_modes": options.n_store_modes,
           "critical": critical}
    _write_report(out, results, conds, labels, flagged, doc, options, db, critical)
    if args.json:
        print(json.dumps(doc))
    else:
        print(_table(doc, labels, int(flagged.sum()), out, db.source,
                     int(np.any(results["unstable_start"] > 0, axis=1).sum())))
    return 0 if all(c["converged"] for c in critical) else 1


def _table(doc: dict, labels: list, n_flagged: int, out: str, source: str,
           n_start: int = 0) -> str:
    lines = [f"store flutter clearance: {doc['configurations']} configurations x "
             f"{len(labels)} conditions ({', '.join(labels)}), {doc['elapsed_s']:.1f} s; "
             f"aerodynamics: {source}; flutter method: sweep {doc['sweep_method']}, repeat "
             f"{doc['repeat_method']}; {doc['n_modes']} coupled modes of {doc['aircraft_modes']} "
             f"aircraft + {doc['store_modes']} per store",
             f"{n_flagged} flutter-sensitive configurations ({n_start} with a condition "
             "unstable at the path's first point); most critical:",
             "margins V_f/V_D: sweep (step 3), confirmed with the case's own fit, with store "
             "aerodynamics (step 6); V_f and f of the last",
             f"{'configuration':<58}{'Mach':>5}{'V_f m/s':>9}{'f Hz':>7}{'sweep':>8}"
             f"{'confirmed':>10}{'+store aero':>12}  status"]
    for c in doc["critical"]:
        v = "-" if c["speed"] is None else f"{c['speed']:.1f}"
        f = "-" if c["frequency_hz"] is None else f"{c['frequency_hz']:.2f}"
        cf, sa, sw = c.get("confirmed"), c.get("store_aero"), c.get("sweep", c)
        lines.append(f"{c['name']:<58}{c['mach']:>5.2f}{v:>9}{f:>7}{sw['margin']:>8.3f}"
                     + (f"{cf['margin']:>10.3f}" if cf else f"{'':>10}")
                     + (f"{sa['margin']:>12.3f}" if sa else f"{'':>12}")
                     + f"  {c.get('status', '')}")
    lines.append(f"report: {out}")
    return "\n".join(lines)


def _write_report(out, results, conds, labels, flagged, doc, options, db, critical) -> None:
    from jaxelastic.sweep import clearance as cl
    from jaxelastic.sweep import report

    with open(os.path.join(out, "summary.csv"), "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["name", "condition", "mach", "found", "converged", "speed_m_s", "eas_m_s",
                    "density_kg_m3", "frequency_hz", "margin", "g_envelope",
                    "unstable_start", "status", "flagged"])
        st = cl.status(results["found"], results["converged"], results["unstable_start"])
        for i, name in enumerate(results["name"]):
            for c, lab in enumerate(labels):
                w.writerow([name, lab, conds[c].mach, int(results["found"][i, c]),
                            int(results["converged"][i, c])] +
                           [f"{results[q][i, c]:.10g}" for q in
                            ("speed", "eas", "density", "frequency_hz", "margin", "g_envelope")]
                           + [int(results["unstable_start"][i, c]), st[i, c], int(flagged[i])])
    summary = dict(doc, conditions=labels, aerodynamics=db.source, catalog=db.catalog.source,
                   margin_required=options.margin, g_threshold=options.g_threshold,
                   g_struct=options.g_struct,
                   flagged=[str(n) for n in results["name"][flagged]],
                   unstable_at_start=[str(n) for n in results["name"][
                       np.any(results["unstable_start"] > 0, axis=1)]])
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    report.plots(out, results, labels, options.margin, critical, db.configs.stations,
                 db.catalog)

