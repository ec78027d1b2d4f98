"""Throughput of the clearance sweep (seed 000 step 3): against two NumPy/SciPy baselines, and
against the number of configurations.

Built-in fighter, default catalog (1,792 configurations), doublet-lattice GAFs at Mach 0.8 and
0.9 (matched points), 16 coupled modes of 48 aircraft and 6 store modes, 8 aerodynamic states,
24 points per path: the default job's sweep before the mode-count study made 32 : 96 : 12 the
default, kept here as the basis of the recorded figures. One configuration is evaluated at
both conditions everywhere below.

1. Ratios, in one process, interleaved repeats (the machine is shared): the engine's chunk
   function (:func:`jaxelastic.sweep.run.compute_chunk`, one chunk of ``chunk_size_for``
   configurations spread over the catalog) against (b) the plain NumPy/SciPy loop of the
   engine's own steps on the first ``--loop-configs`` of them and (a) the direct path (full
   FE model, eigsh, DLM GAF by splines with the AICs formed once, own fit, same flutter
   evaluation) on the first ``--direct-configs`` (``clearance_baselines.py``). (b) is checked
   against the engine: same ``found``/``converged``/``unstable_start`` flags, confirmed
   flutter speeds and frequencies to 1e-8 relative (both refine to 1e-12 on the same tabulated equation; what is
   left is the rounding of two eigensolvers and two splines), the bisected onsets of
   unconfirmed cases to 1e-6 (2^-30 of a grid interval, plus rounding of ``g_max`` near 0).
   (a) is reported beside the engine (its modes are the full FE model's, its GAF fit its
   own, so its onsets differ by the coupling's truncation and by the fit).
2. Time and peak memory against the number of configurations: for each size a fresh
   subprocess loads the sweep model (built once here), compiles the chunk function and runs
   :func:`~jaxelastic.sweep.run.run_sweep` into an HDF5 store; peak resident memory is the
   subprocess's ``ru_maxrss``. Sizes above 1,792 repeat the catalog cyclically (the same
   configurations again, so the same work per row).

Run:  python benchmarks/bench_clearance.py [--sizes 100 1000 10000] [--loop-configs 16]
          [--direct-configs 10] [--repeats 3] [--write] [--small]
      python benchmarks/bench_clearance.py --render FILE.json --write   (re-render saved figures)
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import pickle  # noqa: E402
import resource  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import tempfile  # noqa: E402
import time  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import jaxelastic  # noqa: E402,F401
from jaxelastic.sweep.clearance import Options, fighter_database  # noqa: E402
from jaxelastic.sweep.engine import sweep_model  # noqa: E402
from jaxelastic.sweep.run import chunk_size_for, compute_chunk, run_sweep  # noqa: E402

TITLE = "Clearance sweep (bench_clearance.py)"
SPEED_RTOL = 1e-8   # confirmed onsets, engine vs loop (b)
ONSET_RTOL = 1e-6   # unconfirmed (bisected) onsets
ASSEMBLY_RTOL = 1e-14  # direct FE assembly vs physical_matrices (sums in another order)
SMALL = dict(options=Options(machs=(0.8,), n_points=8, n_modes=8, n_aircraft=48,
                             n_store_modes=6, n_states=4, g_struct=0.0),
             rfa_iterations=50, sizes=[16], loop=2, direct=1, repeats=1, chunk=8,
             first="S1=-,S2=-,S3=-,S4=heavy_missile")  # flutters (docs/clearance.md)


def build(opt: Options, rfa_iterations: int = 1000):
    """Steps 1-2 and the sweep model: ``(database, model, seconds)``."""
    t0 = time.perf_counter()
    db = fighter_database(opt.machs, n_aircraft=opt.n_aircraft, n_store_modes=opt.n_store_modes)
    conds = opt.conditions()
    model = sweep_model(db.aircraft, db.store_catalog, db.k, [db.Q[c.mach] for c in conds],
                        db.b_ref, conds, opt.n_modes, opt.n_states, opt.f_min, opt.g_struct,
                        rfa_iterations=rfa_iterations)
    return db, model, time.perf_counter() - t0


def child(model_file: str, n: int, chunk: int) -> dict:
    """One size of part 2 in this (fresh) process: load, compile, sweep; the figures."""
    t0 = time.perf_counter()
    with open(model_file, "rb") as f:
        model, configs = pickle.load(f)
    t_load = time.perf_counter() - t0
    t0 = time.perf_counter()
    compute_chunk(model, configs.indices[:chunk])
    t_compile = time.perf_counter() - t0
    rss_compiled = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    rows = configs.subset(np.arange(n) % len(configs))
    cpu = lambda: sum(resource.getrusage(resource.RUSAGE_SELF)[:2])  # noqa: E731 user + system
    with tempfile.TemporaryDirectory() as tmp:
        t0, c0 = time.perf_counter(), cpu()
        run_sweep(model, rows, os.path.join(tmp, "s.h5"), chunk).close()
        dt, dc = time.perf_counter() - t0, cpu() - c0
    rss = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
    return dict(n=n, load_s=t_load, compile_s=t_compile, sweep_s=dt, sweep_cpu_s=dc,
                rss_compiled_mib=rss_compiled, rss_mib=rss, cpu_s=cpu())


def sizes_study(model, configs, chunk: int, sizes: list[int], out: list, save,
                fresh: bool = True) -> None:
    """Part 2: one fresh subprocess per size (:func:`child`), results appended to ``out``;
    ``fresh=False`` (the small mode) runs :func:`child` in this process instead (the chunk
    function is then already compiled, and the peak memory is this process's)."""
    with tempfile.TemporaryDirectory() as tmp:
        model_file = os.path.join(tmp, "model.pkl")
        with open(model_file, "wb") as f:
            pickle.dump((model, configs), f)
        for n in sizes:
            if fresh:
                proc = subprocess.run([sys.executable, os.path.abspath(__file__), "--child",
                                       str(n), "--model-file", model_file, "--chunk",
                                       str(chunk)], capture_output=True, text=True)
                if proc.returncode != 0:
                    raise RuntimeError(f"size {n}: child failed\n{proc.stderr[-3000:]}")
                out.append(json.loads(proc.stdout.strip().splitlines()[-1]))
            else:
                out.append(child(model_file, n, chunk))
            print(f"size {n}: {out[-1]}", flush=True)
            save()


def compare(engine: dict, rows: list[list[dict]]) -> dict:
    """Agreement of a baseline's results ``rows`` (per configuration, per condition) with the
    engine's chunk output on the same configurations."""
    m = len(rows)
    get = lambda q: np.array([[r[c][q] for c in range(len(r))] for r in rows], float)  # noqa: E731
    found, conv = get("found") > 0, get("converged") > 0
    e_found, e_conv = engine["found"][:m] > 0, engine["converged"][:m] > 0
    start, e_start = get("unstable_start") > 0, engine["unstable_start"][:m] > 0
    same_flags = bool(np.all(found == e_found) & np.all(conv == e_conv)
                      & np.all(start == e_start))
    both = found & e_found
    rel = lambda q, mask: (float(np.max(np.abs(get(q)[mask] - engine[q][:m][mask])  # noqa: E731
                                        / np.abs(engine[q][:m][mask]))) if mask.any() else 0.0)
    confirmed = both & conv & e_conv
    return dict(configs=m, onsets=int(both.sum()), confirmed=int(confirmed.sum()),
                found_only_one=int((found ^ e_found).sum()), same_flags=same_flags,
                speed_confirmed=rel("speed", confirmed),
                frequency_confirmed=rel("frequency_hz", confirmed),
                speed_unconfirmed=rel("speed", both & ~(conv & e_conv)),
                margin=float(np.max(np.abs(get("margin") - engine["margin"][:m]))),
                g_envelope=float(np.max(np.abs(get("g_envelope") - engine["g_envelope"][:m]))))


def ratio_study(db, model, opt: Options, chunk: int, n_loop: int, n_direct: int,
                repeats: int, rfa_iterations: int, first: str | None = None) -> dict:
    """Part 1 (module doc): per-configuration times of the engine, (b) and (a), interleaved,
    and the agreement of (b) and (a) with the engine."""
    import clearance_baselines as cb

    idx = db.configs.indices
    rows = idx[np.linspace(0, len(idx) - 1, chunk).astype(int)]
    if first is not None:  # a configuration put first (the small mode's known flutter case)
        rows[0] = idx[db.configs.names.index(first)]
    s = cb.settings(model)
    t0 = time.perf_counter()
    dm = cb.direct_model(db, s, opt.n_states, rfa_iterations, configurations=rows[:n_direct])
    t_direct_model = time.perf_counter() - t0
    t0 = time.perf_counter()
    compute_chunk(model, rows)
    t_compile = time.perf_counter() - t0
    times = dict(engine=[], loop=[], direct=[])
    stages: dict = {}
    for _ in range(repeats):
        t0 = time.perf_counter()
        engine = compute_chunk(model, rows)
        times["engine"].append((time.perf_counter() - t0) / chunk)
        t0 = time.perf_counter()
        loop = [cb.engine_loop(s, r) for r in rows[:n_loop]]
        times["loop"].append((time.perf_counter() - t0) / n_loop)
        t0 = time.perf_counter()
        stages = {}
        direct = [cb.direct_configuration(s, dm, r, stages) for r in rows[:n_direct]]
        times["direct"].append((time.perf_counter() - t0) / n_direct)
    med = {k: float(np.median(v)) for k, v in times.items()}
    assembly = max(cb.assembly_error(db, dm, r) for r in rows[:n_direct])
    return dict(chunk=chunk, loop_configs=n_loop, direct_configs=n_direct, repeats=repeats,
                compile_s=t_compile, direct_model_s=t_direct_model, per_config_s=med,
                all_s=times, ratio_loop=med["loop"] / med["engine"],
                ratio_direct=med["direct"] / med["engine"],
                direct_stages_s={k: v / n_direct for k, v in stages.items()},
                assembly_error=assembly,
                check_loop=compare(engine, loop), check_direct=compare(engine, direct))


def check(res: dict) -> None:
    """The loop (b) must reproduce the engine (module doc); raises with the figures."""
    c = res["ratios"]["check_loop"]
    if res["ratios"].get("assembly_error", 0.0) > ASSEMBLY_RTOL:
        raise SystemExit(f"direct FE assembly differs from physical_matrices by "
                         f"{res['ratios']['assembly_error']:.1e} of the largest entry")
    if not (c["same_flags"] and c["onsets"] > 0 and c["speed_confirmed"] <= SPEED_RTOL
            and c["frequency_confirmed"] <= SPEED_RTOL and c["speed_unconfirmed"] <= ONSET_RTOL):
        raise SystemExit(f"NumPy loop (b) disagrees with the engine: {c}")


def render(res: dict) -> str:
    r, cmd = res["ratios"], res["command"]
    pc = r["per_config_s"]
    cl, cd = r["check_loop"], r["check_direct"]
    st = r["direct_stages_s"]
    each = lambda k: [b / e for b, e in zip(r["all_s"][k], r["all_s"]["engine"])]  # noqa: E731
    has_cpu = all("sweep_cpu_s" in s for s in res["sizes"])  # (older runs did not record it)
    size_rows = [f"| {s['n']} | {s['sweep_s']:.1f} | {s['n'] / s['sweep_s']:.2f} | "
                 f"{1e3 * s['sweep_s'] / s['n']:.1f} | "
                 + (f"{s['sweep_cpu_s']:.1f} | " if has_cpu else "")
                 + f"{s['cpu_s']:.1f} | {s['compile_s']:.1f} | "
                 f"{s['rss_compiled_mib']:.0f} | {s['rss_mib']:.0f} |" for s in res["sizes"]]
    lines = [
        f"Command: `{cmd}`" + (f" (load average {res['load']:.1f} at the start: a shared, "
                               "busy machine)" if "load" in res else ""),
        "",
        f"Databases (fighter modes, DLM tables from the disk cache, coupling table, "
        f"{len(res['machs'])} minimum-state fits): {res['build_s']:.1f} s. Sweep over Mach "
        f"{' and '.join(f'{m:g}' for m in res['machs'])} matched points ({res['n_points']} "
        f"points per path, {res['n_modes']} coupled modes, {res['n_states']} aerodynamic "
        "states); a configuration is evaluated at every condition.",
        "",
        "**Against NumPy/SciPy baselines** (one process, "
        f"{r['repeats']} interleaved repeats, medians; per configuration):",
        "",
        "| path | configurations timed | s / configuration | configurations / s | "
        "sweep speed-up |",
        "|---|---|---|---|---|",
        f"| sweep engine (`compute_chunk`, chunk of {r['chunk']}) | {r['chunk']} | "
        f"{pc['engine']:.4f} | {1 / pc['engine']:.2f} | 1 |",
        f"| (b) NumPy/SciPy loop of the engine's steps | {r['loop_configs']} | "
        f"{pc['loop']:.4f} | {1 / pc['loop']:.2f} | {r['ratio_loop']:.2f} |",
        f"| (a) direct: FE model + eigsh + DLM GAF + own fit + same evaluation | "
        f"{r['direct_configs']} | {pc['direct']:.3f} | {1 / pc['direct']:.3f} | "
        f"{r['ratio_direct']:.1f} |",
        "",
        "Ratio in each repeat: (b) " + ", ".join(f"{x:.2f}" for x in each("loop"))
        + "; (a) " + ", ".join(f"{x:.1f}" for x in each("direct")) + ".",
        "",
        f"Compilation of the chunk function {r['compile_s']:.1f} s (once per sweep); the "
        f"direct path's once-only work (AIC matrices at {len(res['machs'])} Mach x "
        f"{res['n_k']} reduced frequencies, store FE models) {r['direct_model_s']:.1f} s, "
        "neither in the figures above. Direct path per configuration: "
        + ", ".join(f"{k} {v:.3f} s" for k, v in st.items()) + "."
        + (f" Its FE assembly equals `physical_matrices` to {r['assembly_error']:.1e} of the "
           "largest entry on the timed configurations." if "assembly_error" in r else ""),
        "",
        f"(b) against the engine on {cl['configs']} configurations: same found/confirmed/"
        f"unstable-at-start flags ({'yes' if cl['same_flags'] else 'NO'}), {cl['onsets']} "
        "onsets of which "
        f"{cl['confirmed']} confirmed: flutter speed to {cl['speed_confirmed']:.1e} and "
        f"frequency to {cl['frequency_confirmed']:.1e} relative (asserted <= {SPEED_RTOL:g}), "
        f"unconfirmed onsets to {cl['speed_unconfirmed']:.1e} (<= {ONSET_RTOL:g}), margins to "
        f"{cl['margin']:.1e}, envelope damping to {cl['g_envelope']:.1e}. "
        f"(a) against the engine on {cd['configs']} configurations: {cd['onsets']} onsets "
        f"found by both, {cd['found_only_one']} (configuration, condition) pairs with an onset "
        f"in only one of them; confirmed flutter speeds differ by up to "
        f"{100 * cd['speed_confirmed']:.2f} % (full FE modes and a fit of their own GAF "
        "against 48 fictitious-mass modes and the projected aircraft fit).",
        "",
        "**Against the number of configurations** (a fresh process per size: load the sweep "
        "model, compile, `run_sweep` into HDF5; sizes above 1,792 repeat the catalog "
        "cyclically):",
        "",
        "| configurations | sweep [s] | configurations / s | ms / configuration | "
        + ("sweep CPU [s] | " if has_cpu else "")
        + "process CPU [s] | compile [s] | peak RSS after compile [MiB] | peak RSS [MiB] |",
        "|---|---|---|---|" + ("---|" if has_cpu else "") + "---|---|---|---|",
        *size_rows,
    ]
    sz = res["sizes"]
    if len(sz) > 1:
        step = lambda q, a, b: 1e3 * (b[q] - a[q]) / (b["n"] - a["n"])  # noqa: E731
        pairs = list(zip(sz[:-1], sz[1:]))
        lines += ["", "Cost of each further configuration between successive sizes (a "
                  "constant is linear time): process CPU "
                  + ", ".join(f"{step('cpu_s', a, b):.1f} ms ({a['n']} to {b['n']})"
                              for a, b in pairs)
                  + "; wall clock " + ", ".join(f"{step('sweep_s', a, b):.1f} ms"
                                                for a, b in pairs)
                  + f". Peak RSS from {sz[0]['rss_mib']:.0f} to {sz[-1]['rss_mib']:.0f} MiB "
                  f"over a {sz[-1]['n'] // sz[0]['n']}-fold number of configurations."]
    if "job" in res:
        lines += ["", res["job"]]
    return "\n".join(lines)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[100, 1000, 10000])
    ap.add_argument("--loop-configs", type=int, default=16)
    ap.add_argument("--direct-configs", type=int, default=10)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--write", action="store_true", help="record in benchmarks/RESULTS.md")
    ap.add_argument("--small", action="store_true",
                    help="CI mode: one Mach, 8 points, 8 modes, 16 configurations")
    ap.add_argument("--save", default=None, help="JSON file of the measured figures")
    ap.add_argument("--render", default=None, help="render a saved JSON file instead")
    ap.add_argument("--job", default=None, help="text of the default-job measurement to append")
    ap.add_argument("--child", type=int, default=None, help=argparse.SUPPRESS)
    ap.add_argument("--model-file", default=None, help=argparse.SUPPRESS)
    ap.add_argument("--chunk", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.child is not None:
        print(json.dumps(child(a.model_file, a.child, a.chunk)))
        return
    if a.render:
        with open(a.render) as f:
            res = json.load(f)
    else:
        res = measure(a)
    if a.job:
        res["job"] = a.job
    body = render(res)
    print(body)
    check(res)
    if a.write:
        from results_file import write_section

        write_section(TITLE, body)


def measure(a: argparse.Namespace) -> dict:
    small = SMALL if a.small else None
    # full runs at the basis of the recorded figures (16 : 48 : 6 without structural damping,
    # the defaults until the mode-count study, docs/clearance.md)
    opt = small["options"] if small else Options(n_modes=16, n_aircraft=48, n_store_modes=6,
                                                  g_struct=0.0)
    rfa_iterations = small["rfa_iterations"] if small else 1000
    argv = " ".join(sys.argv[1:])
    res: dict = dict(command=f"python benchmarks/bench_clearance.py {argv}".strip(),
                     load=os.getloadavg()[0], machs=list(opt.machs), n_points=opt.n_points,
                     n_modes=opt.n_modes, n_states=opt.n_states)

    def save():
        if a.save:
            with open(a.save, "w") as f:
                json.dump(res, f, indent=1)

    db, model, res["build_s"] = build(opt, rfa_iterations)
    res["n_k"] = int(len(db.k))
    chunk = small["chunk"] if small else chunk_size_for(model)
    print(f"databases {res['build_s']:.1f} s, chunk {chunk}", flush=True)
    res["ratios"] = ratio_study(db, model, opt, chunk,
                                small["loop"] if small else a.loop_configs,
                                small["direct"] if small else a.direct_configs,
                                small["repeats"] if small else a.repeats, rfa_iterations,
                                small["first"] if small else None)
    print(f"ratios: {res['ratios']}", flush=True)
    save()
    res["sizes"] = []
    sizes_study(model, db.configs, chunk, small["sizes"] if small else a.sizes, res["sizes"],
                save, fresh=not small)
    return res


if __name__ == "__main__":
    main()
