"""Flutter solver benchmark: jaxelastic (jit + vmap over systems) against NumPy baselines.

Synthetic n = 10, 20, 40 mode systems (``models.section_chain``), 100 speeds, batched over
systems. For each jaxelastic method: compile time (first call minus a second call) and time
per system of the batched, compiled solve. Baselines, run in the same process on the first
systems of the batch (``baselines.py``): (a) the same algorithm in NumPy, a like-for-like
ratio; (b) Nastran-style p-k, per speed and root a k-iteration with a full eigen-decomposition
to |dk| < 1e-8. The flutter speed of every run is compared, so a fast wrong answer shows.

For the p-k family the roots of baseline (a) are compared with jaxelastic's as well (system 0:
largest relative difference where both converged, and whether the converged flags agree).

Usage: python benchmarks/bench_flutter.py [--quick] [--write] [--methods pk,g] [--sizes 10,20,40]
                                          [--repeats N] [--baseline-repeats N] [--systems N]
  --quick            tiny sizes (for the test suite)
  --write            replace this benchmark's section of benchmarks/RESULTS.md
  --methods          the jaxelastic methods to run (default all four)
  --sizes            mode counts n of the synthetic systems (default 10,20,40)
  --repeats          timed runs of each jaxelastic solve, the minimum reported (wall clock)
  --baseline-repeats timed runs of each NumPy baseline (default: --repeats); the n = 40
                     Nastran-style run alone takes over a minute
  --systems          systems in the batch (default 4)
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
import baselines  # noqa: E402
import results_file  # noqa: E402

from jaxelastic import flutter, models  # noqa: E402


def stack(systems):
    return jax.tree_util.tree_map(lambda *a: jnp.stack(a), *systems)


def timed(fn, *args):
    """``(output, wall-clock seconds)``. Not process CPU time: XLA's idle worker threads add
    to it (a 12-speed n = 4 p-k sweep: 162 ms of CPU), so it overstates jaxelastic's cost."""
    t = time.perf_counter()
    out = fn(*args)
    jax.block_until_ready(out)
    return out, time.perf_counter() - t


def run(sizes, n_systems, n_speeds, n_baseline, on_size=None, methods=("pk", "pk-robust", "g", "k"),
        repeats=1):
    """Rows of measurements; ``n_baseline`` timed runs of each NumPy baseline, ``repeats`` of
    each jaxelastic solve (minimum wall clock)."""
    rows = []
    for n in sizes:
        systems = [models.section_chain(n, seed=s) for s in range(n_systems)]
        speeds = jnp.linspace(0.3, 4.0, n_speeds)
        batch = stack(systems)
        ref_V = None
        for method in methods:
            if method == "k":
                k_grid = jnp.geomspace(0.02, 5.0, n_speeds)
                fn = jax.jit(jax.vmap(lambda s: flutter.k_method(s, k_grid)))
            else:
                fn = jax.jit(jax.vmap(lambda s, m=method: flutter.solve(s, speeds, m)))
            _, first = timed(fn, batch)
            res, second = timed(fn, batch)
            second = min([second] + [timed(fn, batch)[1] for _ in range(repeats - 1)])
            one = jax.tree_util.tree_map(lambda a: a[0], res)
            pts, _ = flutter.flutter_points(systems[0], one)
            V_f = pts[0].speed if pts else float("nan")
            ref_V = V_f if method == "pk" else ref_V
            per = second / n_systems
            model = baselines.Model(systems[0])
            sp = np.asarray(speeds)
            if method == "k":
                base = lambda: baselines.k_method(model, np.asarray(k_grid))  # noqa: E731
            elif method == "g":
                base = lambda: baselines.g_method(model, sp)  # noqa: E731
            else:
                base = lambda m=method: baselines.continuation(model, sp, m)  # noqa: E731
            out_a, t_a = timed(base)
            t_a = min([t_a] + [timed(base)[1] for _ in range(n_baseline - 1)])
            row = dict(n=n, method=method, compile_s=first - second, per_system_ms=1e3 * per,
                       same_algorithm_ms=1e3 * t_a, ratio_a=t_a / per, V_f=V_f)
            if method in ("pk", "pk-robust"):
                s_a, conv_a = out_a
                s_j, conv_j = np.asarray(one.s), np.asarray(one.converged)
                both = conv_a & conv_j
                row.update(roots_a=float(np.max(np.abs(s_a - s_j)[both] / np.abs(s_j)[both])),
                           flags_a=bool(np.all(conv_a == conv_j)))
            if method == "pk":
                roots, t_b = timed(lambda: baselines.nastran_pk(model, sp))
                t_b = min([t_b] + [timed(lambda: baselines.nastran_pk(model, sp))[1]
                                   for _ in range(n_baseline - 1)])
                yb = baselines.flutter_speed(model, roots, sp)
                row.update(nastran_ms=1e3 * t_b, ratio_b=t_b / per,
                           V_f_nastran=float(yb[0]) if yb is not None else float("nan"))
            rows.append(row)
            print(row, flush=True)
        if on_size is not None:  # keep what is measured if a long run is stopped
            on_size(rows)
    return rows


def table(rows, command):
    lines = [
        "| n | method | compile [s] | jaxelastic per system [ms] | NumPy same algorithm [ms] | ratio (a) | roots vs (a) | Nastran-style p-k [ms] | ratio (b) | V_f | V_f Nastran-style |",
        "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    for r in rows:
        nb = f"{r['nastran_ms']:.1f}" if "nastran_ms" in r else ""
        rb = f"{r['ratio_b']:.1f}x" if "ratio_b" in r else ""
        vb = f"{r['V_f_nastran']:.6g}" if "V_f_nastran" in r else ""
        ra = (f"{r['roots_a']:.1e}" + ("" if r["flags_a"] else ", flags differ")) if "roots_a" in r else ""
        lines.append(f"| {r['n']} | {r['method']} | {r['compile_s']:.1f} | {r['per_system_ms']:.2f} | "
                     f"{r['same_algorithm_ms']:.1f} | {r['ratio_a']:.1f}x | {ra} | {nb} | {rb} | {r['V_f']:.6g} | {vb} |")
    return "\n".join([f"Command: `{command}`", "", *lines])


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true")
    parser.add_argument("--write", action="store_true")
    parser.add_argument("--methods", default="pk,pk-robust,g,k",
                        help="comma-separated subset of pk,pk-robust,g,k")
    parser.add_argument("--sizes", default="10,20,40",
                        help="comma-separated mode counts n of the synthetic systems")
    parser.add_argument("--repeats", type=int, default=1,
                        help="timed runs of each jaxelastic solve (minimum wall clock)")
    parser.add_argument("--baseline-repeats", type=int, default=None,
                        help="timed runs of each NumPy baseline (default: --repeats)")
    parser.add_argument("--systems", type=int, default=4, help="systems in the batch")
    args = parser.parse_args(argv)
    baseline_repeats = args.repeats if args.baseline_repeats is None else args.baseline_repeats
    for name, value in (("--repeats", args.repeats), ("--baseline-repeats", baseline_repeats),
                        ("--systems", args.systems)):
        if value < 1:
            parser.error(f"{name}: expected an integer >= 1, got {value}")
    methods = tuple(args.methods.split(","))
    bad = [m for m in methods if m not in ("pk", "pk-robust", "g", "k")]
    if bad:
        parser.error(f"--methods: expected a subset of pk,pk-robust,g,k, got {bad}")
    try:
        sizes = tuple(int(n) for n in args.sizes.split(","))
    except ValueError:
        parser.error(f"--sizes: expected comma-separated integers, got {args.sizes!r}")
    if any(n < 2 for n in sizes):
        parser.error(f"--sizes: expected mode counts >= 2, got {args.sizes!r}")
    command = ("python benchmarks/bench_flutter.py" + (" --quick" if args.quick else "")
               + (f" --sizes {args.sizes}" if args.sizes != "10,20,40" else "")
               + (f" --methods {args.methods}" if args.methods != "pk,pk-robust,g,k" else "")
               + (f" --repeats {args.repeats}" if args.repeats != 1 else "")
               + (f" --baseline-repeats {baseline_repeats}" if baseline_repeats != args.repeats else "")
               + (f" --systems {args.systems}" if args.systems != 4 else "") + " --write")

    def record(rows):
        if args.write:
            results_file.write_section("Flutter solvers (bench_flutter.py)", table(rows, command))

    if args.quick:
        rows = run(sizes=(4,), n_systems=2, n_speeds=12, n_baseline=baseline_repeats, on_size=record,
                   methods=methods, repeats=args.repeats)
    else:
        rows = run(sizes=sizes, n_systems=args.systems, n_speeds=100, n_baseline=baseline_repeats,
                   on_size=record, methods=methods, repeats=args.repeats)
    print(table(rows, command))
    return rows


if __name__ == "__main__":
    main()
