"""The control examples run in their small mode and report consistent figures."""

import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_flutter_suppression_small(tmp_path, suppression, capsys):
    """In-process (the conftest's module): its compiled solvers are those of test_servo."""
    png = tmp_path / "nyquist.png"
    assert suppression.main(["--small", "--json", "--plot", str(png)]) == 0
    out = json.loads(capsys.readouterr().out)
    for label in ("open", "closed"):
        assert abs(out[label]["difference"]) <= 5e-3          # state space = p-k within 0.5 %
    assert out["closed"]["pk"]["speed"] != out["open"]["pk"]["speed"]
    o = out["open_loop"]
    pc = o["python_control"]
    for key in ("gain_margin_db", "phase_margin_deg", "stability_margin"):
        a, b = o[key], pc[key]
        assert a == b or abs(a - b) <= 1e-6 * max(abs(b), 1), (key, a, b)  # inf == inf: no crossing
    assert png.stat().st_size > 0
    assert suppression.main(["--small"]) == 0                 # the text report
    assert "closed loop: p-k V_f" in capsys.readouterr().out


def test_fighter_csas_small(tmp_path, smoke_env):
    png = tmp_path / "envelope.png"
    proc = subprocess.run([sys.executable, os.path.join(ROOT, "examples", "fighter_csas.py"),
                           "--small", "--json", "--plot", str(png)], cwd=ROOT, capture_output=True,
                          text=True, timeout=1500, env=smoke_env)
    assert proc.returncode == 0, proc.stderr[-2000:]
    out = json.loads(proc.stdout)
    assert out["notches"] and out["envelope_margin_db"] >= 6.0
    failed_before = False
    for c in out["configurations"].values():
        failed_before |= not all(m["ok"] for m in c["modes_without_notch"])
        assert all(m["ok"] and m["margin_db"] >= 6.0 for m in c["modes_with_notch"])
    assert failed_before  # the notch was needed: seed 001's requirement fails without it
    assert png.stat().st_size > 0
