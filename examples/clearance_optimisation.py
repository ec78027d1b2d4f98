"""Clearance optimisation of the fighter catalog: the smallest store changes (ballast masses,
pylon stiffness changes, per store kind or per station) that clear every configuration to
1.15 V_D, found by an active-set loop and verified by independent full sweeps.

1. The clearance sweep of the catalog (jaxelastic.sweep.run.run_sweep, DLM GAFs, Mach 0.8 and
   0.9 matched points): the baseline (or read back with --baseline FILE.h5, a store that
   run_sweep made with the same model: its fingerprint is checked).
2. The design (--design STORE:WHAT[@S1/S2],...): per item a point ballast on a body node
   (WHAT = nose, cg, tail; kg) or a change of one pylon section stiffness (WHAT =
   connector.EI_y- softens the store's pitch connector, connector.GJ+ stiffens its yaw; per
   cent), carried wherever the catalog carries that store (a tank's in each of its fuel
   states), or only at the stations after @. The default full design is the per-station
   decoupler design of docs/clearance-optimisation.md (it clears the catalog with 35 kg of
   ballast), its stiffness changes held (--hold), so that the loop lowers its two ballasts.
   Flagged configurations that carry none of the design's stores do not depend on it and
   are reported apart.
3. The active-set loop (jaxelastic.sweep.optimise.active_set_clearance): the design values are
   optimised (augmented Lagrangian on the KS-aggregated margin, implicit-rule gradient) on
   the active set: the lowest --initial configurations below the target, each design store
   represented, of a sweep of the starting design (full mode; --initial-from another store,
   or the baseline's in --small), or its lowest --initial configurations if none is below the
   target (a cleared start, whose values the loop then lowers); then
4. verification: run_sweep of the whole catalog with the optimised values (the engine's own
   path, not the differentiable wrapper), every configuration and condition counted; the
   lowest --add of the configurations still below 1.15 join the active set, and 3-4 repeat
   until a verification sweep finds none. The summary reports the mass added and every
   stiffness change.

    python examples/clearance_optimisation.py --out DIR [--baseline base.h5] [--write]
    python examples/clearance_optimisation.py --small   # CI: 6 configurations, Mach 0.9, 8 points
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time

import numpy as np

import jaxelastic  # noqa: F401  (float64)
from jaxelastic.sweep.clearance import Options, fighter_database
from jaxelastic.sweep.engine import sweep_model
from jaxelastic.sweep.optimise import (REQUIRED_MARGIN, StoreBallast, active_set_clearance,
                                       design_model, store_ballast, store_stiffness)
from jaxelastic.sweep.results import ResultStore
from jaxelastic.sweep.run import run_sweep, sweep_fingerprint

# the start of the full run: the best design of the direct lever scan (decoupler pylons,
# per-station yaw changes, small per-station ballasts on the outboard light missile and the S2
# bomb); swept in full it clears all 1,792 configurations, lowest margin 1.1537
# (docs/clearance-optimisation.md)
FULL_DESIGN = ("heavy_missile:connector.EI_y-,heavy_missile:connector.GJ+@S1/S2/S3,"
               "tank:connector.EI_y-,bomb:connector.EI_y-,light_missile:connector.EI_y-,"
               "tank:connector.GJ+@S1/S2,heavy_missile:connector.GJ-@S4,light_missile:nose@S4,"
               "bomb:tail@S2,light_missile:connector.GJ-@S4")
FULL_START = "99,300,99,99,99,100,50,10,25,50"
FULL_HOLD = "0,1,2,3,4,5,6,9"  # every stiffness change: the optimiser sets the two ballasts
SMALL_DESIGN = "heavy_missile:tail"


def sweep(model, configs, path, baseline=None):
    """Margins ``(n, n_c)`` and the unconfirmed-onset flags of a run_sweep store (made or
    reused)."""
    if baseline is not None:
        store = ResultStore.open(baseline, sweep_fingerprint(model, configs))
    else:
        store = run_sweep(model, configs, path)
    with store:
        r = store.read()
    return r["margin"], (r["found"] > 0) & (r["converged"] == 0)


def parse_design(text: str) -> list[tuple[str, str, tuple]]:
    """``"store:what@S1/S2,..."`` -> ``[(store, what, stations), ...]``: ``what`` a ballast
    position (``nose``, ``cg``, ``tail``; default tail) or a pylon stiffness change
    ``section.key-`` (softened) / ``section.key+`` (stiffened), e.g.
    ``heavy_missile:connector.EI_y-``; ``@S1/S2`` the stations where it acts (default every
    station)."""
    out = []
    for item in text.split(","):
        item, _, where = item.strip().partition("@")
        store, _, what = item.partition(":")
        out.append((store, what or "tail", tuple(where.split("/")) if where else ()))
    return out


def design_variable(catalog, store: str, what: str, stations: tuple, hard_point):
    """The variable of one ``parse_design`` item (a ballast or a stiffness change)."""
    if what[-1:] in "+-" and "." in what:
        section, _, key = what[:-1].partition(".")
        return store_stiffness(catalog, store, hard_point, section, key,
                               -1.0 if what.endswith("-") else 1.0, stations=stations)
    return store_ballast(catalog, store, hard_point, what, stations=stations)


def initial_set(low: np.ndarray, flagged: np.ndarray, carries: np.ndarray, n: int) -> list:
    """The first active set: for each design store, its lowest flagged configurations (an
    equal share of ``n``), then the lowest flagged overall up to ``n``."""
    share = max(1, n // carries.shape[1])
    order = np.argsort(low, kind="stable")
    chosen: list = []
    for s in range(carries.shape[1]):
        chosen += [int(i) for i in order if flagged[i] and carries[i, s]
                   and int(i) not in chosen][:share]
    chosen += [int(i) for i in order if flagged[i] and carries[i].any()
               and int(i) not in chosen][:max(0, n - len(chosen))]
    return chosen


def write_results(s: dict) -> None:
    """The benchmarks/RESULTS.md section of a full run's summary (result.json)."""
    sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..",
                                    "benchmarks"))
    from results_file import write_section

    design = ", ".join(f"{d['store']} {d['change']} {d['value']:.2f} {d['unit']}"
                       for d in s["design"])
    body = "\n".join([
        f"Command: `{s['command']}` (`--report DIR/result.json` wrote this section).",
        "",
        f"{s['configurations']} configurations x {s['conditions']} conditions (Mach 0.8, "
        f"0.9 matched points). Design: {design}; total {s['ballast_total_kg']:.2f} kg per "
        f"set of one of each store. Active-set loop: {len(s['rounds'])} rounds, each an "
        f"optimisation on the active set and a verification run_sweep of the whole catalog. "
        f"Still below 1.15: "
        + ", ".join(f"`{f['name']}` {min(f['margin']):.4f}" for f in s["failing_after"])
        + (" (none)." if not s["failing_after"] else "."),
        "",
        "| round | active set | design values (% of stiffness, kg of ballast, in design "
        "order) | KS (active) | verification: below 1.15 | verified min margin |",
        "|---|---|---|---|---|---|",
        *[f"| {r['round']} | {len(r['active'])} | "
          f"{', '.join(f'{m:.2f}' for m in np.atleast_1d(r['mass']))} | {r['ks']:.5f} | "
          f"{len(r['failing'])} | {r['min_margin_verified']:.4f} |" for r in s["rounds"]],
        "",
        "| quantity | baseline | final verification |",
        "|---|---|---|",
        f"| configurations below 1.15 | {s['below_before']['all']} | "
        f"{s['below_after']['all']} |",
        f"| of them carrying no design store | {s['below_before']['not_carrying']} | "
        f"{s['below_after']['not_carrying']} |",
        f"| min margin | {s['min_margin_before']['all']:.4f} | "
        f"{s['min_margin_after']['all']:.4f} |",
        f"| unconfirmed onsets (fit estimates) | {s['unconfirmed_onsets']['before']} | "
        f"{s['unconfirmed_onsets']['after']} |",
        "",
        f"Cleared: {s['cleared']}. Wall time on the shared machine: baseline "
        f"{s['seconds']['baseline']:.0f} s (0: read from --baseline), starting design's sweep "
        f"{s['seconds'].get('start_sweep', 0.0):.0f} s (0: --initial-from), optimisation "
        f"{s['seconds']['optimisation']:.0f} s, "
        f"verification sweeps {s['seconds']['verification']:.0f} s "
        f"({len(s['rounds'])} sweeps), total {s['seconds']['total']:.0f} s.",
    ])
    write_section("Clearance optimisation (examples/clearance_optimisation.py)", body)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--small", action="store_true", help="CI mode")
    ap.add_argument("--out", default=None, help="folder for the sweep stores and result.json")
    ap.add_argument("--baseline", default=None, help="reuse this baseline run_sweep store")
    ap.add_argument("--initial-from", default=None,
                    help="choose the first active set from the margins of this run_sweep "
                         "store of the same catalog (e.g. a sweep of the starting design; no "
                         "fingerprint check; the baseline is then read after the loop), or "
                         "'baseline'; default: the baseline's (--small), else a sweep of the "
                         "starting design (DIR/start.h5)")
    ap.add_argument("--design", default=None,
                    help=f"STORE:POSITION,... (default {FULL_DESIGN}; --small {SMALL_DESIGN})")
    ap.add_argument("--mass0", default=None,
                    help="starting values (ballast kg, stiffness change %%), one or one per "
                         f"design item (default {FULL_START} for the default design, else 100)")
    ap.add_argument("--initial", type=int, default=12, help="first active set size")
    ap.add_argument("--add", type=int, default=12, help="violators added per round")
    ap.add_argument("--capacity", type=int, default=48, help="largest active set")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--target", type=float, default=None,
                    help="margin the optimisation reaches on the active set (default 1.15 "
                         "x 1.002)")
    ap.add_argument("--max-step", type=float, default=0.5,
                    help="trust radius: largest change of a variable per iteration "
                         "[100 kg or 100 %%]")
    ap.add_argument("--hold", default=None,
                    help="numbers (from 0) of --design items held at --mass0, not optimised "
                         f"(default {FULL_HOLD} for the default design: its stiffness "
                         "changes, the decoupler softenings at their 99 %% bound)")
    ap.add_argument("--outer", type=int, default=3)
    ap.add_argument("--inner", type=int, default=4)
    ap.add_argument("--write", action="store_true", help="record in benchmarks/RESULTS.md")
    ap.add_argument("--report", default=None,
                    help="write the RESULTS.md section of this result.json and stop")
    a = ap.parse_args()
    if a.report is not None:
        with open(a.report) as f:
            write_results(json.load(f))
        return
    t_start = time.perf_counter()
    command = "python examples/clearance_optimisation.py " + " ".join(sys.argv[1:])
    if a.small:
        opt = Options(machs=(0.9,), n_points=8, n_modes=8, n_aircraft=48, n_store_modes=6,
                      n_states=4, g_struct=0.0)
        a.initial, a.add, a.capacity, a.rounds, a.outer, a.inner = 2, 2, 4, 3, 2, 3
    else:
        # The basis the design below was found and verified at (16 : 48 : 6 without structural
        # damping, the sweep's defaults until the mode-count study;
        # docs/clearance-optimisation.md).
        opt = Options(n_modes=16, n_aircraft=48, n_store_modes=6, g_struct=0.0)
    design_text = a.design or (SMALL_DESIGN if a.small else FULL_DESIGN)
    out = a.out or tempfile.mkdtemp(prefix="clearance-opt-")
    os.makedirs(out, exist_ok=True)
    db = fighter_database(opt.machs, n_aircraft=opt.n_aircraft, n_store_modes=opt.n_store_modes)
    conds = opt.conditions()
    model = sweep_model(db.aircraft, db.store_catalog, db.k, [db.Q[c.mach] for c in conds],
                        db.b_ref, conds, opt.n_modes, opt.n_states, opt.f_min, opt.g_struct,
                        rfa_iterations=100 if a.small else 1000)
    catalog = db.store_catalog
    hard_point = db.fighter.hard_points["S1"]  # as the store database (stores.store_database)
    design = [design_variable(db.catalog, s, p, st, hard_point)
              for s, p, st in parse_design(design_text)]
    start = a.mass0 or (None if a.small or a.design else FULL_START)
    held = a.hold or (None if a.small or a.design else FULL_HOLD)
    hold = [int(x) for x in held.split(",")] if held else []
    mass0 = (np.array([float(x) for x in start.split(",")]) if start is not None
             else np.full(len(design), 100.0))
    configs = db.configs
    if a.small:  # the first configurations with the heavy missile at S4, and two without it
        configs = configs.subset(np.r_[np.nonzero(
            ["S4=heavy_missile" in n for n in configs.names])[0][:4], [0, 2]])
    loaded = [dict(tok.split("=", 1) for tok in n.split(",")) for n in configs.names]
    carries = np.array([[any(e in d.entries and d.acts_at(st) for st, e in cfg.items())
                         for d in design] for cfg in loaded])
    def baseline():
        t0 = time.perf_counter()
        before, unconfirmed = sweep(model, configs, os.path.join(out, "baseline.h5"), a.baseline)
        return before, unconfirmed, time.perf_counter() - t0

    any_store = carries.any(axis=1)
    from_file = a.initial_from not in (None, "baseline")
    late = from_file and a.baseline is None  # the baseline sweep after the loop
    if not late:
        before, unconfirmed0, t_base = baseline()
    t_start_sweep = 0.0
    if from_file:
        with ResultStore.open(a.initial_from) as store:
            r = store.read()
        if list(r["name"]) != list(configs.names):
            sys.exit(f"--initial-from {a.initial_from}: another set of configurations")
        select = r["margin"].min(axis=1)
    elif a.small or a.initial_from == "baseline":
        select = before.min(axis=1)
    else:  # the starting design's own sweep: its failures are not the baseline's
        t0 = time.perf_counter()
        select = sweep(design_model(model, catalog, design, mass0), configs,
                       os.path.join(out, "start.h5"))[0].min(axis=1)
        t_start_sweep = time.perf_counter() - t0
    limit = max(REQUIRED_MARGIN, a.target or REQUIRED_MARGIN)  # candidates: below the target
    candidates = select < limit
    if not (candidates & carries.any(axis=1)).any():
        # a cleared start: its lowest configurations are the constraints the optimiser keeps
        # while it lowers the design's free values (the verification sweeps still see all)
        print(f"the starting design has no configuration below {limit:.4f}: the first active "
              f"set is its {a.initial} lowest", flush=True)
        candidates = np.ones(len(select), bool)
    initial = initial_set(select, candidates, carries, a.initial)
    if not initial:
        sys.exit(f"no flagged configuration carries a store of {design_text}")
    print(f"{len(configs)} configurations x {len(conds)} conditions; first active set "
          f"{len(initial)} of the {(select < REQUIRED_MARGIN).sum()} below {REQUIRED_MARGIN} "
          f"({a.initial_from or ('baseline' if a.small else 'start.h5')})", flush=True)

    seconds = dict(verification=0.0)

    def verify(mass):
        t = time.perf_counter()
        n = len([f for f in os.listdir(out) if f.startswith("verified")])
        margin, unconfirmed = sweep(design_model(model, catalog, design, mass), configs,
                                    os.path.join(out, f"verified{n}.h5"))
        verify.unconfirmed = int(unconfirmed.sum())
        seconds["verification"] += time.perf_counter() - t
        return margin

    t0 = time.perf_counter()
    res = active_set_clearance(model, catalog, design, configs.indices, verify, initial,
                               capacity=a.capacity, add=a.add, rounds=a.rounds, mass0=mass0,
                               outer=a.outer, inner=a.inner, max_step=a.max_step,
                               target=a.target, hold=hold,
                               log=lambda s: print(s, flush=True))
    t_opt = time.perf_counter() - t0 - seconds["verification"]
    if late:
        before, unconfirmed0, t_base = baseline()
    low0 = before.min(axis=1)
    flagged = low0 < REQUIRED_MARGIN
    print(f"baseline: {flagged.sum()} below {REQUIRED_MARGIN} "
          f"({(flagged & ~any_store).sum()} carrying none of {design_text})", flush=True)
    after = res.margin
    low1 = after.min(axis=1)
    fail_after = ~(low1 >= REQUIRED_MARGIN)  # a NaN margin is not a cleared one
    mass = np.atleast_1d(res.mass)
    summary = dict(
        command=command, configurations=len(configs), conditions=len(conds),
        design=[dict(store=s, position=p, stations=list(st) or "all", entries=sorted(d.entries),
                     change=d.label, value=float(m), unit=d.unit,
                     store_mass_kg=float(d.store.mass),
                     **({"ballast_kg": float(m)} if isinstance(d, StoreBallast) else {}))
                for (s, p, st), d, m in zip(parse_design(design_text), design, mass)],
        ballast_total_kg=float(sum(m for d, m in zip(design, mass)
                                   if isinstance(d, StoreBallast))),
        cleared=bool(res.cleared),
        min_margin_before=dict(all=float(low0.min()),
                               not_carrying=float(low0[~any_store].min()) if (~any_store).any()
                               else None),
        min_margin_after=dict(all=float(low1.min()),
                              not_carrying=float(low1[~any_store].min()) if (~any_store).any()
                              else None),
        below_before=dict(all=int(flagged.sum()), not_carrying=int((flagged & ~any_store).sum())),
        below_after=dict(all=int(fail_after.sum()),
                         not_carrying=int((fail_after & ~any_store).sum())),
        not_carrying_unchanged=float(np.max(np.abs(after[~any_store] - before[~any_store])))
        if (~any_store).any() else None,
        unconfirmed_onsets=dict(before=int(unconfirmed0.sum()), after=verify.unconfirmed),
        seconds=dict(baseline=t_base, start_sweep=t_start_sweep, optimisation=t_opt,
                     verification=seconds["verification"],
                     total=time.perf_counter() - t_start),
        failing_after=[dict(name=configs.names[i], margin=after[i].tolist())
                       for i in np.nonzero(fail_after)[0][:40]],
        rounds=[dict(r, active_names=[configs.names[i] for i in r["active"]])
                for r in res.rounds],
        history=res.history)
    with open(os.path.join(out, "result.json"), "w") as f:
        json.dump(summary, f, indent=1)
    print(json.dumps({k: v for k, v in summary.items() if k not in ("history", "rounds")},
                     indent=1))
    print(f"design ({'cleared' if res.cleared else 'NOT cleared'}): mass added "
          f"{summary['ballast_total_kg']:.2f} kg per set of one of each store; "
          + "; ".join(f"{d['store']} {d['change']} {d['value']:.2f} {d['unit']}"
                      for d in summary["design"]))
    if a.write and not a.small:
        write_results(summary)


if __name__ == "__main__":
    main()
