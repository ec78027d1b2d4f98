"""Session settings of the test suite: float64 everywhere, ``load_example``, ``smoke_env``
for the scripts' small-mode runs in child processes, and a bound on the compiled programs a
worker keeps (``bounded_compiled_programs``).

No persistent compilation cache: with it (every executable cached, two xdist workers) a worker
aborted inside JAX's cache write (``compilation_cache.put_executable_and_time``, Fatal Python
error: Aborted) during a clean-clone run of the suite, so it was taken out again. That abort
has the signature of the mapping limit ``bounded_compiled_programs`` now guards; the cache
was not tried again in a full run (it saved 12 % on tests/flutter, docs/testing.md).
"""

import gc
import importlib.util
import os
import pathlib
import subprocess
import sys

import jax
import pytest

jax.config.update("jax_enable_x64", True)


def _mapped_regions() -> int:
    """Memory mappings of this process (Linux; 0 where /proc is not available)."""
    try:
        with open("/proc/self/maps") as f:
            return sum(1 for _ in f)
    except OSError:
        return 0


def _map_limit() -> int:
    try:
        with open("/proc/sys/vm/max_map_count") as f:
            return int(f.read())
    except (OSError, ValueError):
        return 0


MAP_LIMIT = _map_limit()


@pytest.fixture(autouse=True, scope="module")
def bounded_compiled_programs():
    """After each test module, drop JAX's compiled programs if this process holds more than
    half of the kernel's limit on memory mappings (``vm.max_map_count``, 65,530 by default).

    Every XLA:CPU executable holds about 23 mappings for as long as a ``jit`` cache keeps it,
    and a worker of this suite compiles thousands. At the limit LLVM's code allocation fails
    ("LLVM compilation error: Cannot allocate memory") and the process dies (segmentation
    fault; the same two messages from a script that only compiles small functions, about 2,600
    of them, docs/testing.md): the worker crashes seen in clean-clone runs. ``jax.clear_caches``
    frees them; a later test that needs one compiles it again."""
    yield
    if MAP_LIMIT and _mapped_regions() > MAP_LIMIT // 2:
        jax.clear_caches()
        gc.collect()

EXAMPLES = pathlib.Path(__file__).resolve().parents[1] / "examples"


@pytest.fixture(scope="session")
def load_example():
    """``load_example(name)``: ``examples/<name>.py`` imported as a module, so that a test runs
    the script's entry point in the test process (sharing its compiled functions) instead of
    in a new interpreter."""

    def load(name: str):
        spec = importlib.util.spec_from_file_location(f"example_{name}", EXAMPLES / f"{name}.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module

    return load


#: XLA's fast-compile settings (LLVM optimisation level 0, the loop emitters instead of the
#: fusion emitters): compilation about 35 % shorter, rounding not that of the default compiler
#: (docs/testing.md, "XLA compiler options").
FAST_COMPILE = "--xla_backend_optimization_level=0 --xla_cpu_use_fusion_emitters=false"


@pytest.fixture(scope="session")
def fast_compile_flags() -> str:
    """``FAST_COMPILE`` if this jaxlib accepts it (XLA aborts on an unknown flag), else ``""``."""
    env = dict(os.environ, XLA_FLAGS=FAST_COMPILE)
    probe = subprocess.run([sys.executable, "-c", "import jax; jax.devices()"], env=env,
                           capture_output=True, timeout=120)
    return FAST_COMPILE if probe.returncode == 0 else ""


@pytest.fixture
def smoke_env(monkeypatch, fast_compile_flags) -> dict:
    """The environment of a script's small-mode run in a child process (also set in
    ``os.environ`` for the test's duration, for scripts that start their own children): XLA's
    fast-compile settings added to ``XLA_FLAGS``. Only for runs that check that a script works
    end to end and what it reports, never a figure against a reference or a bitwise equality
    with an in-process result: those compile with the default settings, which users run.

    This process's backend is created first: XLA reads ``XLA_FLAGS`` once, when the backend
    is created, and this worker's later tests must not compile with the smoke settings."""
    jax.devices()
    flags = " ".join(f for f in (os.environ.get("XLA_FLAGS", ""), fast_compile_flags) if f)
    monkeypatch.setenv("XLA_FLAGS", flags)
    return dict(os.environ)


def _module_fixture_names(item) -> set[str]:
    info = getattr(item, "_fixtureinfo", None)
    if info is None:
        return set()
    return {name for name, defs in info.name2fixturedefs.items()
            if name != "bounded_compiled_programs" and any(d.scope == "module" for d in defs)}


def pytest_collection_modifyitems(config, items):
    """Order for pytest-xdist's work stealing on two workers: each worker's initial half of the
    tests ends with tests of modules without a module-scoped fixture, each module's tests kept
    together in their order.

    Work stealing hands an idle worker the *end* of the other worker's queue. A module there
    with a module-scoped fixture is split between both workers and builds its fixture in each
    (tests/test_fighter_sensitivity.py's build, about a minute, was built twice in two
    clean-clone runs). So the modules with such fixtures are cut into two groups at a module
    boundary, and each worker's half (the first len // 2 tests, then the rest) is one group
    followed by fixture-free tests, which cost nothing to split."""
    def module(item):
        return getattr(getattr(item, "module", None), "__name__", "")

    fixtures = {module(item) for item in items if _module_fixture_names(item)}
    with_f = [item for item in items if module(item) in fixtures]
    without = [item for item in items if module(item) not in fixtures]
    starts = [i for i in range(1, len(with_f)) if module(with_f[i]) != module(with_f[i - 1])]
    cut = min(starts, key=lambda i: abs(i - len(with_f) / 2), default=len(with_f))
    n_first = len(items) // 2 - cut
    if 0 <= n_first <= len(without):
        items[:] = with_f[:cut] + without[:n_first] + with_f[cut:] + without[n_first:]
