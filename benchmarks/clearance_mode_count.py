"""Clearance: what the mode count of the coupled basis changes and costs (issue 6).

Runs ``jaxelastic clearance --json`` (the default job: built-in fighter, default catalog, Mach
0.8 and 0.9 matched points, steps 1-7) once per basis ``n_modes:n_aircraft:n_store_modes``,
one run at a time, each in a fresh process under ``/usr/bin/time -v`` after a separate process
has built the basis's GAF tables (disk cache), and compares the report folders
(``summary.csv``) against the last basis given, the reference:

* cost: wall clock, user + system CPU and peak resident memory of each job;
* the flagged sets (step 4, :func:`jaxelastic.sweep.clearance.flag`): configurations flagged
  at the reference but not at a screening basis are the dangerous ones (a screen at that basis
  misses them), with their margins at both bases;
* margins: the difference ``m_screen - m_ref`` of every (configuration, condition) with a
  confirmed onset at both bases (largest, smallest, median);
* the least-stable damping: at every grid point of a path the largest damping of its judged
  roots (``sweep.h5``'s ``g_curve``), and per path the largest ``|g_screen - g_ref|`` of it
  over the points up to the required margin (1.15 V_ref) where both bases judge a root: the
  measure of the accuracy item (0.005; beyond the margin a branch is already unstable),
  free of the ill-conditioning of a shallow crossing's margin, which a small change of damping
  moves far (seed 000, Table 2); with the largest margin change and that path's damping change;
* the screening margin that makes the screen safe on this catalog: ``T*`` = the largest
  screening-basis margin (lowest over conditions) of a reference-flagged configuration the
  screen does not flag, so ``margin < T`` with any ``T > T*`` at the screening basis catches
  every reference failure; and how many configurations that threshold flags (the step-6 or
  converged-basis re-run's work).

Run:  python benchmarks/clearance_mode_count.py [--bases 16:48:6 24:72:9 32:96:12 40:120:15 48:144:18]
          [--limit N] [--g-struct G] [--out DIR] [--reuse] [--write]
      python benchmarks/clearance_mode_count.py --small [--out DIR]
      python benchmarks/clearance_mode_count.py --compare DIR1 DIR2 ... [--write]
          (report folders of earlier runs, the last the reference)

Each full-mode job is the whole default job at its basis (1.3 to 10 minutes for 16 to 48
coupled modes on the 2-core machine unloaded; the default bases take about 27 minutes).
``--limit N`` passes ``--limit N`` to every job (the first N configurations). ``--small`` runs
the same code path (GAF process, timed job, comparison) end to end at small bases
(``6:18:3 8:24:4``: the GAF process of each takes about 15 s from an empty cache), on the first
16 configurations at Mach 0.8 only and without the store-aerodynamics repeat (step 6 with
increments): a check that the script works, not a result, so its report folders go to a new
temporary folder unless ``--out`` is given and ``--small --write`` is refused. Each job still
compiles its whole pipeline (most of its minute), so the small mode takes about 2 minutes.
tests/sweep/test_mode_count.py tests the comparison on constructed report folders and runs the
small mode.
"""

from __future__ import annotations

import argparse
import csv
import json
import os
import re
import subprocess
import sys
import tempfile
from typing import Sequence

import numpy as np

from jaxelastic.flutter.result import G_REAL
from jaxelastic.sweep.clearance import Options
from jaxelastic.sweep.envelope import speed_grid

DAMPING_TOL = 0.005   # the accuracy item's tolerance on g (docs/clearance-accuracy.md)
TITLE = "Clearance: mode count of the coupled basis (benchmarks/clearance_mode_count.py)"
DEFAULT_BASES = ("16:48:6", "24:72:9", "32:96:12", "40:120:15", "48:144:18")
SMALL_BASES = ("6:18:3", "8:24:4")
SMALL_LIMIT = 16
# one condition and no store-aerodynamics repeat: each costs every job its own compilations
SMALL_EXTRA = ("--mach", "0.8", "--store-aero", "none")


def parse_basis(text: str) -> tuple[int, int, int]:
    """``"16:48:6"`` -> ``(16, 48, 6)`` (coupled, aircraft, store modes); ValueError naming
    ``--bases`` otherwise."""
    parts = text.split(":")
    try:
        b = tuple(int(p) for p in parts)
    except ValueError:
        b = ()
    if len(b) != 3 or min(b) < 1 or b[0] > b[1]:
        raise ValueError(f"--bases: expected n_modes:n_aircraft:n_store_modes with "
                         f"1 <= n_modes <= n_aircraft, got {text!r}")
    return b  # type: ignore[return-value]


def read_summary(folder: str) -> dict:
    """A report folder's ``summary.csv`` as arrays over (configuration, condition).

    Returns:
        ``names`` (n,), ``conditions`` (c,), ``margin``, ``found``, ``converged``,
        ``unstable_start``, ``frequency_hz``, ``g_envelope`` (n, c) and ``flagged`` (n,) booleans, and the
        ``summary.json`` document as ``doc``.
    """
    with open(os.path.join(folder, "summary.csv"), newline="") as f:
        rows = list(csv.DictReader(f))
    names = list(dict.fromkeys(r["name"] for r in rows))
    conds = list(dict.fromkeys(r["condition"] for r in rows))
    i = {n: j for j, n in enumerate(names)}
    c = {n: j for j, n in enumerate(conds)}
    out = {q: np.zeros((len(names), len(conds))) for q in
           ("margin", "found", "converged", "unstable_start", "frequency_hz", "g_envelope")}
    flagged = np.zeros(len(names), bool)
    for r in rows:
        a, b = i[r["name"]], c[r["condition"]]
        for q in out:
            out[q][a, b] = float(r[q])
        flagged[a] = r["flagged"] == "1"
    with open(os.path.join(folder, "summary.json")) as f:
        doc = json.load(f)
    return dict(out, names=np.array(names), conditions=conds, flagged=flagged, doc=doc,
                g_least=least_stable(folder, names))


def least_stable(folder: str, names: Sequence[str]) -> np.ndarray | None:
    """The largest damping of the judged roots at every grid point, ``(n, c, n_points)`` in
    the order of ``names`` (NaN where no root is judged), from the folder's ``sweep.h5``;
    None without one."""
    path = os.path.join(folder, "sweep.h5")
    if not os.path.exists(path):
        return None
    import h5py

    with h5py.File(path, "r") as f:
        stored = [n.decode() if isinstance(n, bytes) else str(n) for n in f["name"][:]]
        g = f["g_curve"][:]
    g = np.where(g <= -G_REAL, -np.inf, g).max(axis=-1)
    row = {n: j for j, n in enumerate(stored)}
    return np.where(np.isfinite(g), g, np.nan)[[row[n] for n in names]]


def compare(screen: dict, ref: dict, required: float = 1.15) -> dict:
    """Screening basis against the reference basis (same configurations and conditions).

    Returns a dict: ``both``, ``screen_only``, ``missed`` (flagged at the reference, not at
    the screen: list of (name, screen margin, reference margin), lowest over conditions),
    ``d_margin`` statistics of ``m_screen - m_ref`` over onsets both confirmed, ``t_star``
    (the smallest screening threshold below which every missed configuration's screen margin
    lies: any ``T > t_star`` catches them all; ``required`` when none is missed) and
    ``n_at_t_star`` (configurations the screen flags with ``margin <= t_star`` added);
    ``reasons``: the missed configurations counted by why the reference flags them (the first
    of: a confirmed onset below ``required``, unstable at start, an unconfirmed onset, damping
    in the envelope); ``missed_onsets``, ``t_star_onsets``: the same for the first reason only
    (real flutter below the margin at the reference), ``cleared_at_screen`` of them with no
    onset below the path's end (margin 1.3) at the screen; ``damping`` (None unless both
    folders hold ``sweep.h5``): the per-path largest ``|g_screen - g_ref|`` of the least-stable
    damping up to ``required`` V_ref, its ``median``, ``p99`` and ``max``, the number of paths ``above``
    :data:`DAMPING_TOL` of ``paths``, and ``worst_margin``: (name, condition, screen margin,
    reference margin, that path's damping change) of the largest margin change among onsets
    both confirmed.
    """
    if list(screen["names"]) != list(ref["names"]) or screen["conditions"] != ref["conditions"]:
        raise ValueError("compare: the two report folders hold other configurations or "
                         "conditions")
    fs, fr = screen["flagged"], ref["flagged"]
    ms, mr = screen["margin"].min(axis=1), ref["margin"].min(axis=1)
    missed = np.nonzero(fr & ~fs)[0]
    conf = ((screen["found"] > 0) & (screen["converged"] > 0) & (ref["found"] > 0)
            & (ref["converged"] > 0))
    d = (screen["margin"] - ref["margin"])[conf]
    t_star = float(ms[missed].max()) if missed.size else float(required)
    # why the reference flags each missed configuration (the first that applies)
    onset = ((ref["found"] > 0) & (ref["converged"] > 0) & (ref["margin"] < required)).any(1)
    start = (ref["unstable_start"] > 0).any(1)
    unconf = ((ref["found"] > 0) & (ref["converged"] == 0)).any(1)
    reason = np.where(onset, "onset", np.where(start, "unstable at start",
                                               np.where(unconf, "unconfirmed", "damping")))
    real = missed[onset[missed]]
    reasons = {k: int((reason[missed] == k).sum()) for k in
               ("onset", "unstable at start", "unconfirmed", "damping")}
    stats = dict(n=int(d.size))
    if d.size:
        stats.update(max=float(d.max()), min=float(d.min()), median=float(np.median(d)),
                     mean_abs=float(np.mean(np.abs(d))))
    found_diff = int(((screen["found"] > 0) != (ref["found"] > 0)).sum())
    damping = None
    if screen.get("g_least") is not None and ref.get("g_least") is not None:
        dg = np.abs(screen["g_least"] - ref["g_least"])
        # the job's grid (its default top, as many points as stored): the points up to the margin
        judged = speed_grid(1.0, Options.top, dg.shape[-1]) <= required * (1 + 1e-12)
        per_path = np.where(np.isnan(dg) | ~judged, 0.0, dg).max(axis=-1)     # (n, c)
        dm = np.where(conf, np.abs(screen["margin"] - ref["margin"]), -1.0)
        j, c = np.unravel_index(np.argmax(dm), dm.shape)
        damping = dict(median=float(np.median(per_path)),
                       p99=float(np.quantile(per_path, 0.99)), max=float(per_path.max()),
                       above=int((per_path > DAMPING_TOL).sum()), paths=int(per_path.size),
                       worst_margin=(str(ref["names"][j]), ref["conditions"][c],
                                     float(screen["margin"][j, c]), float(ref["margin"][j, c]),
                                     float(per_path[j, c])) if dm.max() >= 0 else None)
    return dict(damping=damping, both=int((fs & fr).sum()), screen_only=int((fs & ~fr).sum()),
                missed=[(str(screen["names"][j]), float(ms[j]), float(mr[j])) for j in missed],
                reasons=reasons,
                missed_onsets=[(str(screen["names"][j]), float(ms[j]), float(mr[j]))
                               for j in real],
                t_star_onsets=float(ms[real].max()) if real.size else float(required),
                cleared_at_screen=int((ms[real] >= 1.3 - 1e-12).sum()) if real.size else 0,
                d_margin=stats, found_differs=found_diff, t_star=t_star,
                n_at_t_star=int((fs | (ms <= t_star)).sum()))


def time_v(text: str) -> dict:
    """Wall clock [s], user and system CPU [s] and peak RSS [MiB] from ``/usr/bin/time -v``."""
    def grab(key):
        m = re.search(rf"{re.escape(key)}: (.+)", text)
        if not m:
            raise ValueError(f"time -v output: no {key!r} line")
        return m.group(1).strip()

    wall = [float(x) for x in grab("Elapsed (wall clock) time (h:mm:ss or m:ss)").split(":")]
    return dict(wall_s=sum(w * 60 ** (len(wall) - 1 - j) for j, w in enumerate(wall)),
                user_s=float(grab("User time (seconds)")),
                system_s=float(grab("System time (seconds)")),
                peak_mib=float(grab("Maximum resident set size (kbytes)")) / 1024)


def run_job(basis: tuple[int, int, int], folder: str, extra: Sequence[str] = ()) -> dict:
    """Build the basis's GAF cache in one process, then time the clearance job in another
    (``extra``: more ``jaxelastic clearance`` options, ``--mach`` also read here); returns
    :func:`time_v` of the job.

    ``time.txt`` (the job's ``time -v`` report, which ``--reuse`` takes as "finished") is
    written only for a complete job: exit status 0, or 1 with the job's JSON document on stdout
    naming a critical case whose onset did not converge (the command's documented exit 1).
    Anything else, an uncaught exception's exit 1 included, raises RuntimeError with the tail
    of the job's stderr.
    """
    n, na, ns = basis
    machs = extra[list(extra).index("--mach") + 1] if "--mach" in extra else "0.8,0.9"
    # the GAF tables are the only disk-cached part of the job's database (the store modes are
    # recomputed by the job), so this process builds only them
    subprocess.run([sys.executable, "-c",
                    "from jaxelastic.models.fighter_system import aircraft_database as a\n"
                    f"for m in ({machs},): a(m, n_aircraft={na})"], check=True)
    cmd = ["/usr/bin/time", "-v", sys.executable, "-c",
           "import sys; from jaxelastic.cli import main; sys.exit(main(sys.argv[1:]))",
           "clearance", "--json",
           "--out", folder, "--modes", str(n), "--aircraft-modes", str(na), "--store-modes",
           str(ns), *extra]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode not in (0, 1) or (p.returncode == 1 and not unconverged(p.stdout)):
        raise RuntimeError(f"{' '.join(cmd)} exited {p.returncode}:\n{p.stderr[-2000:]}")
    with open(os.path.join(folder, "time.txt"), "w") as f:
        f.write(p.stderr)
    return time_v(p.stderr)


def unconverged(stdout: str) -> bool:
    """Whether ``stdout`` is a clearance ``--json`` document with a critical case whose onset
    did not converge: the one exit status 1 that is a complete job (a traceback exits 1 too)."""
    try:
        doc = json.loads(stdout)
    except ValueError:
        return False
    return isinstance(doc, dict) and any(not c.get("converged", True)
                                         for c in doc.get("critical", ()))


def markdown(folders: Sequence[str], costs: Sequence[dict | None], command: str,
             load: str = "") -> str:
    """The comparison of the report folders ``folders`` (the last the reference) as the
    markdown of the RESULTS section: a cost and flag table per basis, a margin table per
    screening basis and the missed onsets; ``costs`` are :func:`time_v` figures (None:
    unknown)."""
    runs = [read_summary(f) for f in folders]
    ref = runs[-1]
    lines = [f"Command: `{command}`" + (f"; load average before the runs: {load}" if load else ""),
             "", f"{len(ref['names'])} configurations x {', '.join(ref['conditions'])}; each job "
             "`jaxelastic clearance --json --modes N --aircraft-modes NA --store-modes NS` in a "
             "fresh process after its GAF tables were cached; the last basis is the reference.",
             "", "| basis (coupled : aircraft : per store) | wall [s] | user + system CPU [s] | "
             "peak RSS [MiB] | flagged | flagged, not at the reference | flagged at the "
             "reference, missed | lowest margin |", "|---|---|---|---|---|---|---|---|"]
    cmps = [compare(r, ref, float(ref["doc"].get("margin_required", 1.15))) for r in runs]
    for r, c, cost in zip(runs, cmps, costs):
        d = r["doc"]
        t = (f"{cost['wall_s']:.0f} | {cost['user_s']:.0f} + {cost['system_s']:.0f} | "
             f"{cost['peak_mib']:.0f}") if cost else "- | - | -"
        lines.append(f"| {d['n_modes']} : {d['aircraft_modes']} : {d['store_modes']} | {t} | "
                     f"{int(r['flagged'].sum())} | {c['screen_only']} | {len(c['missed'])} | "
                     f"{r['margin'].min():.4f} |")
    lines += ["", "| basis | confirmed onsets at both | margin - reference: min / median / "
              "max | mean abs | found differs (paths) | missed: onset below the margin / "
              "unstable at start / unconfirmed / damping | missed onsets cleared (1.3) at "
              "the screen | T* all missed / onsets only | flagged with margin <= T* |",
              "|---|---|---|---|---|---|---|---|---|"]
    for r, c in zip(runs[:-1], cmps[:-1]):
        s = c["d_margin"]
        dm = (f"{s['min']:+.4f} / {s['median']:+.4f} / {s['max']:+.4f} | {s['mean_abs']:.4f}"
              if s["n"] else "- | -")
        lines.append(f"| {r['doc']['n_modes']} | {s['n']} | {dm} | {c['found_differs']} | "
                     + " / ".join(str(v) for v in c["reasons"].values())
                     + f" | {c['cleared_at_screen']} | {c['t_star']:.4f} / "
                     f"{c['t_star_onsets']:.4f} | {c['n_at_t_star']} |")
    if any(c["damping"] for c in cmps[:-1]):
        lines += ["", "| basis | least-stable damping, per path max over the points up to "
                  "the margin of \\|g - g_ref\\|: median / 99th percentile / max | paths above "
                  f"{DAMPING_TOL:g} | largest margin change (onsets both confirmed): "
                  "configuration, condition, margin / reference, that path's damping change |",
                  "|---|---|---|---|"]
        for r, c in zip(runs[:-1], cmps[:-1]):
            d = c["damping"]
            if not d:
                continue
            w = d["worst_margin"]
            worst = (f"{w[0]}, {w[1]}, {w[2]:.4f} / {w[3]:.4f}, {w[4]:.1e}" if w else "-")
            lines.append(f"| {r['doc']['n_modes']} | {d['median']:.1e} / {d['p99']:.1e} / "
                         f"{d['max']:.1e} | {d['above']} of {d['paths']} | {worst} |")
    for r, c in zip(runs[:-1], cmps[:-1]):
        if c["missed_onsets"]:
            worst = sorted(c["missed_onsets"], key=lambda x: -x[1])[:8]
            lines += ["", f"Missed onsets at {r['doc']['n_modes']} modes "
                      f"({len(c['missed_onsets'])}; highest screen margins first, screen / "
                      "reference margin): "
                      + "; ".join(f"{n} {a:.4f} / {b:.4f}" for n, a, b in worst) + "."]
    return "\n".join(lines)


def main(argv: Sequence[str] | None = None) -> str:
    """Run (or, with ``--compare``, read) the jobs, print the comparison and return it (the
    markdown recorded by ``--write``)."""
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--bases", nargs="+",
                    help=f"default {' '.join(DEFAULT_BASES)} ({' '.join(SMALL_BASES)} with "
                         "--small)")
    ap.add_argument("--limit", type=int, help="analyse only the first N configurations "
                                              f"(default all; {SMALL_LIMIT} with --small)")
    ap.add_argument("--out", help="folder of the report folders (default clearance-mode-count; "
                                  "a new temporary folder with --small)")
    ap.add_argument("--reuse", action="store_true",
                    help="keep a basis's finished report folder (and its time.txt)")
    ap.add_argument("--g-struct", type=float,
                    help="structural damping passed to every job (default: the job's, 0.02); "
                         "--write records a run with damping in a section of its own")
    ap.add_argument("--compare", nargs="+", help="compare these report folders only")
    ap.add_argument("--write", action="store_true", help="record in benchmarks/RESULTS.md")
    ap.add_argument("--small", action="store_true",
                    help="small bases and configurations, one Mach number (module docstring)")
    a = ap.parse_args(argv)
    if a.small and a.write:
        ap.error("--small --write: the small mode's figures are not results; drop --write")
    if a.limit is not None and a.limit < 1:
        ap.error(f"--limit: expected a positive integer, got {a.limit}")
    load = open("/proc/loadavg").read().split()[:3] if os.path.exists("/proc/loadavg") else []
    if a.compare:
        folders, costs = a.compare, []
        for f in folders:
            t = os.path.join(f, "time.txt")
            costs.append(time_v(open(t).read()) if os.path.exists(t) else None)
        command = "python benchmarks/clearance_mode_count.py --compare " + " ".join(folders)
    else:
        names = a.bases or list(SMALL_BASES if a.small else DEFAULT_BASES)
        try:
            bases = [parse_basis(b) for b in names]
        except ValueError as e:
            ap.error(str(e))
        limit = a.limit if a.limit is not None else SMALL_LIMIT if a.small else None
        extra = ((["--limit", str(limit)] if limit else []) + (list(SMALL_EXTRA) if a.small else [])
                 + (["--g-struct", repr(a.g_struct)] if a.g_struct is not None else []))
        out = a.out or (tempfile.mkdtemp(prefix="clearance-mode-count-small-") if a.small
                        else "clearance-mode-count")
        folders, costs = [], []
        for b in bases:
            folder = os.path.join(out, "modes-{}-{}-{}".format(*b))
            done = os.path.exists(os.path.join(folder, "time.txt"))
            if a.reuse and done:
                costs.append(time_v(open(os.path.join(folder, "time.txt")).read()))
            else:
                costs.append(run_job(b, folder, extra))
            folders.append(folder)
            print(f"basis {b}: {costs[-1]}", flush=True)
        command = ("python benchmarks/clearance_mode_count.py" + (" --small" if a.small else "")
                   + " --bases " + " ".join(names) + (f" --limit {limit}" if limit else "")
                   + (f" --g-struct {a.g_struct!r}" if a.g_struct is not None else ""))
    body = markdown(folders, costs, command, "" if a.compare else " ".join(load))
    print(body)
    if a.write:
        sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
        from results_file import write_section

        g = read_summary(folders[-1])["doc"].get("g_struct", 0.0)
        write_section(TITLE + (f", structural damping g = {g:g}" if g else ", no structural damping"),
                      body)
    return body


if __name__ == "__main__":
    main()
