"""``jaxelastic clearance`` argument checks (the full job runs in the benchmark and by hand)."""

import pytest

from jaxelastic.cli import main


@pytest.mark.parametrize("argv, field", [
    (["--mach", "0.8,x"], "--mach"),
    (["--margin", "1.5"], "margin"),
    (["--workers", "2", "--scheduler", "tcp://x:1"], "--workers"),
    (["--limit", "0"], "--limit"),
    (["--resume", "--out", "/nonexistent/folder"], "--resume"),
    (["--sweep-method", "p-k"], "--sweep-method"),
    (["--repeat-method", "k"], "--repeat-method"),
    (["--modes", "0"], "--modes"),
    (["--aircraft-modes", "-3"], "--aircraft-modes"),
    (["--store-modes", "0"], "--store-modes"),
    (["--modes", "32", "--aircraft-modes", "24"], "--modes"),
    (["--g-struct", "-0.01"], "--g-struct"),
    (["--g-struct", "nan"], "--g-struct"),
])
def test_bad_arguments_exit_2_naming_the_field(argv, field, capsys):
    assert main(["clearance"] + argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("jaxelastic: error: ") and field in err


def test_basis_fields_of_the_options_are_checked_by_name():
    from jaxelastic.sweep.clearance import Options, fighter_database
    from jaxelastic.system import InputError

    Options(n_modes=32, n_aircraft=96, n_store_modes=12).check()
    for kw, field in ((dict(n_store_modes=0), "n_store_modes"), (dict(n_aircraft=2.5), "n_aircraft"),
                      (dict(n_modes=97), "n_modes")):
        with pytest.raises(InputError, match=f"^{field}: "):
            Options(**kw).check()
    with pytest.raises(InputError, match="^n_store_modes: "):
        fighter_database((0.8,), n_store_modes=0)
    with pytest.raises(InputError, match="^g_struct: "):
        Options(g_struct=1.0).check()
    assert Options().g_struct == 0.02   # seed 001's structural damping


def test_damping_threshold_default_and_check():
    """Step 4's damping flag: by default a damping within the onset rule's tolerance of
    neutral (rounding on a store mode that moves no lifting surface) is not flagged."""
    import numpy as np

    from jaxelastic.flutter.crossing import DETECTION_TOL
    from jaxelastic.sweep.clearance import Options, flag
    from jaxelastic.system import InputError

    assert Options().g_threshold == DETECTION_TOL
    res = dict(margin=np.full((3, 1), 1.3), found=np.zeros((3, 1)), converged=np.ones((3, 1)),
               unstable_start=np.zeros((3, 1)), g_envelope=np.array([[1.6e-15], [9e-7], [2e-6]]))
    assert flag(res, 1.15, Options().g_threshold).tolist() == [False, False, True]
    for bad in (-1e-3, float("nan")):
        with pytest.raises(InputError, match="^g_threshold: "):
            Options(g_threshold=bad).check()
