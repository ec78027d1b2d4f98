"""benchmarks/clearance_mode_count.py: comparison of clearance report folders of two bases
(constructed folders), the exit-status rule of its jobs, and its small mode end to end."""

import csv
import json
import os
import re
import sys

import numpy as np
import pytest

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "..", "benchmarks"))

import clearance_mode_count as mc  # noqa: E402

FIELDS = ["name", "condition", "mach", "found", "converged", "speed_m_s", "eas_m_s",
          "density_kg_m3", "frequency_hz", "margin", "g_envelope", "unstable_start", "status",
          "flagged"]


def write_folder(folder, n_modes, rows):
    """rows: name -> ((found, converged, margin) at M0.8, same at M0.9, flagged)."""
    os.makedirs(folder)
    with open(os.path.join(folder, "summary.csv"), "w", newline="") as f:
        w = csv.DictWriter(f, FIELDS)
        w.writeheader()
        for name, (a, b, flagged) in rows.items():
            for lab, (found, conv, m) in (("M0.80", a), ("M0.90", b)):
                w.writerow(dict(name=name, condition=lab, mach=lab[1:], found=found,
                                converged=conv, speed_m_s=300, eas_m_s=300, density_kg_m3=1,
                                frequency_hz=5, margin=m, g_envelope=-1, unstable_start=0,
                                status="onset", flagged=int(flagged)))
    with open(os.path.join(folder, "summary.json"), "w") as f:
        json.dump(dict(n_modes=n_modes, aircraft_modes=3 * n_modes, store_modes=n_modes // 2,
                       margin_required=1.15), f)
    return folder


@pytest.fixture
def two_bases(tmp_path):
    screen = write_folder(tmp_path / "s", 16, {
        "a": ((1, 1, 1.10), (1, 1, 1.20), True),    # flagged at both
        "b": ((1, 1, 1.16), (1, 1, 1.19), False),   # missed by the screen, margin 1.16
        "c": ((0, 0, 1.30), (1, 1, 1.25), False),   # missed, found only at the reference
        "d": ((1, 1, 1.14), (0, 0, 1.30), True),    # flagged only by the screen
        "e": ((1, 1, 1.27), (1, 1, 1.28), False)})  # cleared at both
    ref = write_folder(tmp_path / "r", 32, {
        "a": ((1, 1, 1.05), (1, 1, 1.18), True),
        "b": ((1, 1, 1.12), (1, 1, 1.21), True),
        "c": ((1, 1, 1.20), (1, 1, 1.10), True),
        "d": ((1, 1, 1.16), (0, 0, 1.30), False),
        "e": ((1, 1, 1.26), (1, 1, 1.27), False)})
    return str(screen), str(ref)


def test_compare_finds_the_missed_configurations_and_the_safe_threshold(two_bases):
    s, r = (mc.read_summary(f) for f in two_bases)
    c = mc.compare(s, r)
    assert c["both"] == 1 and c["screen_only"] == 1
    assert [m[0] for m in c["missed"]] == ["b", "c"]
    assert c["missed"][1][1:] == pytest.approx((1.25, 1.10))
    assert c["t_star"] == pytest.approx(1.25)   # c's lowest screen margin
    assert c["n_at_t_star"] == 4                 # a, b, c, d; not e (1.27)
    # confirmed at both: a (2), b (2), c (M0.9), d (M0.8), e (2)
    assert c["d_margin"]["n"] == 8 and c["found_differs"] == 1
    assert c["d_margin"]["max"] == pytest.approx(0.15)     # c at M0.9
    assert c["d_margin"]["min"] == pytest.approx(-0.02)    # d at M0.8
    # b: a confirmed onset below 1.15 at the reference (1.12); c: the same (1.10)
    assert c["reasons"] == {"onset": 2, "unstable at start": 0, "unconfirmed": 0, "damping": 0}
    assert [m[0] for m in c["missed_onsets"]] == ["b", "c"] and c["cleared_at_screen"] == 0
    assert c["t_star_onsets"] == pytest.approx(1.25)
    same = mc.compare(r, r)
    assert same["missed"] == [] and same["t_star"] == 1.15 and same["d_margin"]["max"] == 0


def test_markdown_and_time_parsing(two_bases, tmp_path):
    text = ("\tUser time (seconds): 166.5\n\tSystem time (seconds): 7.25\n"
            "\tElapsed (wall clock) time (h:mm:ss or m:ss): 2:11.40\n"
            "\tMaximum resident set size (kbytes): 1384120\n")
    t = mc.time_v(text)
    assert t == pytest.approx(dict(wall_s=131.4, user_s=166.5, system_s=7.25,
                                   peak_mib=1384120 / 1024))
    assert mc.time_v(text.replace("2:11.40", "1:02:03"))["wall_s"] == pytest.approx(3723)
    with pytest.raises(ValueError, match="no .Elapsed"):
        mc.time_v("nothing")
    md = mc.markdown(two_bases, [t, None], "cmd")
    assert "| 16 : 48 : 8 | 131 | 166 + 7 | 1352 | 2 | 1 | 2 | 1.1000 |" in md
    assert "| 32 : 96 : 16 | - | - | - | 3 | 0 | 0 | 1.0500 |" in md
    assert "c 1.2500 / 1.1000; b 1.1600 / 1.1200." in md
    assert "| 16 | 8 | -0.0200 / +0.0150 / +0.1500 | 0.0400 | 1 | 2 / 0 / 0 / 0 | 0 | " \
           "1.2500 / 1.2500 | 4 |" in md


@pytest.mark.parametrize("text", ["16:48", "0:48:6", "49:48:6", "a:b:c"])
def test_bad_basis_names_the_option(text):
    with pytest.raises(ValueError, match="--bases"):
        mc.parse_basis(text)
    assert mc.parse_basis("16:48:6") == (16, 48, 6)


def test_small_mode_runs_both_jobs_and_compares_them(tmp_path, capsys, smoke_env):
    """Structure only, not figures. Each of the two jobs spends most of its time compiling its
    pipeline, whatever its size: about 2 minutes with the default compiler settings, about one
    with the smoke settings of ``smoke_env`` (docs/testing.md)."""
    body = mc.main(["--small", "--out", str(tmp_path)])
    progress = re.findall(r"^basis \((\d+), (\d+), (\d+)\): \{'wall_s'",
                          capsys.readouterr().out, re.M)
    assert [":".join(b) for b in progress] == list(mc.SMALL_BASES)   # one line per job
    for basis in mc.SMALL_BASES:
        folder = tmp_path / ("modes-" + basis.replace(":", "-"))
        # time.txt is written only for a complete job (run_job)
        assert mc.time_v((folder / "time.txt").read_text())["wall_s"] > 0
        doc = json.loads((folder / "summary.json").read_text())
        assert doc["configurations"] == mc.SMALL_LIMIT and doc["mach"] == [0.8]
        assert [doc["n_modes"], doc["aircraft_modes"], doc["store_modes"]] == \
            [int(x) for x in basis.split(":")]
    lines = body.splitlines()
    cost = [ln for ln in lines if ln.startswith(("| 6 : 18 : 3 |", "| 8 : 24 : 4 |"))]
    assert len(cost) == 2 and all(ln.count("|") == 9 and " - |" not in ln for ln in cost)
    # the one screening basis: its rows of the margin table and of the damping table (read
    # from the jobs' sweep.h5)
    rows = [ln for ln in lines if ln.startswith("| 6 | ")]
    assert sorted(ln.count("|") for ln in rows) == [5, 10]
    assert "--small --bases 6:18:3 8:24:4 --limit 16" in body


def test_small_mode_refuses_write(capsys):
    with pytest.raises(SystemExit):
        mc.main(["--small", "--write"])
    assert "--small --write" in capsys.readouterr().err


def test_exit_1_is_a_complete_job_only_when_a_critical_onset_did_not_converge():
    assert mc.unconverged(json.dumps({"critical": [{"converged": True},
                                                   {"converged": False}]}))
    assert not mc.unconverged(json.dumps({"critical": [{"converged": True}]}))
    assert not mc.unconverged("Traceback (most recent call last):\n")


def write_sweep(folder, names, g_curve):
    import h5py

    with h5py.File(os.path.join(folder, "sweep.h5"), "w") as f:
        f["name"] = np.array(names, dtype="S")
        f["g_curve"] = np.asarray(g_curve, float)


def test_least_stable_damping_is_compared_per_path(two_bases):
    """The per-path largest change of the least-stable damping (the largest judged root's g at
    each point; -G_REAL marks a root not judged) up to the required margin, with the largest
    margin change's path. Three grid points: margins 0.3, 1.0 and 1.3 (beyond 1.15)."""
    from jaxelastic.flutter.result import G_REAL

    names = ["a", "b", "c", "d", "e"]
    g = np.full((5, 2, 3, 2), -0.01)            # (configuration, condition, point, root)
    g_ref = g.copy()
    g_ref[1, 0, 1, 1] = -0.004                  # b at M0.8: least-stable -0.004 vs -0.01
    g_ref[0, 0, 2, 0] = 0.5                     # a at M0.8: beyond the margin, not compared
    g[2, 1, 1, 0] = -G_REAL                     # c at M0.9: a root not judged at the screen
    g_ref[3, 1, :, :] = -G_REAL                 # d at M0.9: nothing judged at the reference
    g[4, 0, 0, 1] = 0.02                        # e at M0.8: 0.03 above the reference's root
    # the screen's folders are read in the order of their summary; the store's is its own
    write_sweep(two_bases[0], names[::-1], g[::-1])
    write_sweep(two_bases[1], names, g_ref)
    s, r = (mc.read_summary(f) for f in two_bases)
    assert np.isnan(r["g_least"][3, 1]).all() and s["g_least"][4, 0, 0] == 0.02
    d = mc.compare(s, r)["damping"]
    assert d["max"] == pytest.approx(0.03) and d["above"] == 2 and d["paths"] == 10
    assert d["median"] == pytest.approx(0.0)
    # c at M0.9 moves most in margin (1.25 against 1.10), its damping not at all
    assert d["worst_margin"] == ("c", "M0.90", 1.25, 1.10, 0.0)
    md = mc.markdown(two_bases, [None, None], "cmd")
    assert "| 16 | 0.0e+00 / " in md and "| 2 of 10 | c, M0.90, 1.2500 / 1.1000, 0.0e+00 |" in md
