"""examples/fighter_flutter.py runs end to end in its small mode (its figures are in
docs/aerodynamics.md with the command that produced them)."""

import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def test_fighter_flutter_example_small(tmp_path, smoke_env):
    env = dict(smoke_env, JAXELASTIC_CACHE=str(tmp_path))
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "fighter_flutter.py"), "--small"],
                          cwd=ROOT, capture_output=True, text=True, timeout=900, env=env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    rows = [line for line in proc.stdout.splitlines() if line.startswith("| ") and "m/s" in line]
    assert len(rows) == 2, proc.stdout  # clean, and stores with their aerodynamics neglected
    assert list(tmp_path.glob("gaf-*.npz"))  # the tables went to the cache
