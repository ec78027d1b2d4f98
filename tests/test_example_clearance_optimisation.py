"""examples/clearance_optimisation.py runs end to end in its small mode: the active-set loop's
optimised ballast lifts the flagged configurations to the margin, verified by run_sweep of
every configuration (its full-run figures are in docs/clearance-optimisation.md with the
command that produced them)."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_clearance_optimisation_example_small(tmp_path, smoke_env):
    script = os.path.join(ROOT, "examples", "clearance_optimisation.py")
    proc = subprocess.run([sys.executable, script, "--small", "--out", str(tmp_path)],
                          cwd=ROOT, capture_output=True, text=True, timeout=900, env=smoke_env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    s = json.loads((tmp_path / "result.json").read_text())
    (d,) = s["design"]
    assert d["store"] == "heavy_missile" and d["ballast_kg"] > 0
    assert s["below_before"]["all"] > 0
    # the independent sweep: the configurations without the store are unchanged
    assert s["not_carrying_unchanged"] == 0.0
    assert s["min_margin_after"]["all"] >= 1.15 > s["min_margin_before"]["all"]
    assert s["cleared"] and s["below_after"]["all"] == 0  # every configuration clears
    # each round's verification swept every configuration; the last one found none below
    assert s["rounds"][-1]["failing"] == [] and len(os.listdir(tmp_path)) >= 3
