"""examples/gvt_updating.py runs in its small mode: a GVT file written, updated by the CLI."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_gvt_updating_example_small(smoke_env):
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "gvt_updating.py"),
                           "--small"], cwd=ROOT, capture_output=True, text=True, timeout=900,
                          env=smoke_env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    doc = json.loads(proc.stdout.splitlines()[-1])
    assert doc["converged"] is True
    # truth is 1.08 EI and 0.93 GJ of the Goland wing (noise-free data)
    assert abs(doc["parameters"]["EI"] / (1.08 * 9.77e6) - 1) < 1e-3
    assert abs(doc["parameters"]["GJ"] / (0.93 * 0.987e6) - 1) < 1e-3
