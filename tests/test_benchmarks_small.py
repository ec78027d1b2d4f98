"""Every benchmark and example runs end to end in its small mode (figures are not checked
here: the benchmarks record them in benchmarks/RESULTS.md)."""

import os
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))

SMALL = [
    ("benchmarks/bench_flutter.py", "--quick"),
    ("benchmarks/bench_rfa.py", "--quick"),
    ("benchmarks/bench_dlm.py", "--small"),
    ("benchmarks/bench_coupling.py", "--small"),
    ("benchmarks/bench_statespace.py", "--small"),
    ("benchmarks/bench_sensitivity.py", "--small"),
    # also checks the NumPy loop of the engine's steps against the engine (exits non-zero)
    ("benchmarks/bench_clearance.py", "--small"),
    # the three flutter methods and the uniform-fit variant, interleaved, with step 6
    ("benchmarks/clearance_methods.py", "--small"),
    ("examples/store_coupling.py", "--small"),
]


@pytest.mark.parametrize("script, flag", SMALL, ids=[s for s, _ in SMALL])
def test_small_mode_runs(script, flag, smoke_env):
    proc = subprocess.run([sys.executable, os.path.join(ROOT, script), flag], cwd=ROOT,
                          capture_output=True, text=True, timeout=900, env=smoke_env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    assert proc.stdout.strip()
