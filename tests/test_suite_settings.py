"""The suite's own settings (tests/conftest.py): the collection order for work stealing, the
bound on compiled programs per worker, and the smoke environment of the small-mode runs."""

import os
import pathlib
import subprocess
import sys

import jax
import jax.numpy as jnp
import pytest

CONFTEST = str(pathlib.Path(__file__).with_name("conftest.py"))


@pytest.fixture
def suite(request):
    """tests/conftest.py as pytest loaded it (``import conftest`` would find whichever
    conftest.py comes first on sys.path, tests/sweep's in a full run)."""
    return next(p for p in request.config.pluginmanager.get_plugins()
                if getattr(p, "__file__", None) == CONFTEST)


def module(item):
    return item.module.__name__


def test_each_half_ends_with_fixture_free_tests_and_modules_stay_together(request, suite):
    items = request.session.items
    if len(items) < 100:
        pytest.skip("only meaningful for the whole suite's collection")
    has_fixture = {module(i) for i in items if suite._module_fixture_names(i)}
    half = len(items) // 2
    for part in (items[:half], items[half:]):
        flags = [module(i) in has_fixture for i in part]
        # fixture modules first, then fixture-free ones: one change at most
        assert sum(a != b for a, b in zip(flags, flags[1:])) <= 1 and flags[0]
        assert not flags[-1]
    # a module with a module-scoped fixture is contiguous
    seen, last = set(), None
    for i in items:
        m = module(i)
        if m != last:
            assert m not in seen or m not in has_fixture, m
            seen.add(m)
            last = m


def test_compiled_programs_hold_mappings_until_the_caches_are_cleared(suite):
    """The mechanism behind ``bounded_compiled_programs``: each executable holds mappings
    while a jit cache keeps it; ``jax.clear_caches`` releases them."""
    if not os.path.exists("/proc/self/maps"):
        pytest.skip("Linux /proc only")
    # the program of the measurement in docs/testing.md (about 23 mappings each); the first
    # one also loads what stays (LAPACK's kernels, thread pools), so it is not counted
    fs = [jax.jit(lambda x, i=i: jnp.sin(x) * i + jnp.linalg.solve(x, x).sum())
          for i in range(41)]
    fs.pop()(jnp.eye(3)).block_until_ready()
    jax.clear_caches()
    before = suite._mapped_regions()
    for f in fs:
        f(jnp.eye(3)).block_until_ready()
    held = suite._mapped_regions()
    jax.clear_caches()
    assert held - before > 40 * 15
    assert suite._mapped_regions() - before < 40        # released with the wrappers still alive
    assert all(f(jnp.eye(3)).shape == (3, 3) for f in fs[:2])   # and they compile again


def test_smoke_env_reaches_the_child(smoke_env, fast_compile_flags, suite):
    """What reaches a child process. That this process's backend keeps the default settings
    rests on ``smoke_env`` creating it first; XLA exposes no flag values to check it by."""
    assert smoke_env["XLA_FLAGS"].endswith(fast_compile_flags)
    assert os.environ["XLA_FLAGS"] == smoke_env["XLA_FLAGS"]
    out = subprocess.run([sys.executable, "-c", "import os; print(os.environ['XLA_FLAGS'])"],
                         env=smoke_env, capture_output=True, text=True, check=True).stdout
    assert suite.FAST_COMPILE in out or not fast_compile_flags
