"""Opt-in pytest plugin: per-test wall time split into JAX tracing, lowering and XLA compilation.

Not loaded by default. Use it on the files whose time you want to understand::

    PYTHONPATH=tests python -m pytest -n 0 -p compile_profile tests/flutter/test_derivatives.py
    JAXELASTIC_COMPILE_NAMES=1 PYTHONPATH=tests python -m pytest -n 0 -p compile_profile ...

(``PYTHONPATH=tests``, not ``-p tests.compile_profile``: some installed distributions ship a
top-level ``tests`` package that shadows this directory.)

The first prints, after the run, one line per test: wall seconds (setup, call and teardown),
seconds in XLA's backend compilation, in tracing to a jaxpr and in lowering to StableHLO, and
the number of compilations (JAX's ``jax.monitoring`` duration events
``/jax/core/compile/backend_compile_duration``, ``.../jaxpr_trace_duration`` and
``.../jaxpr_to_mlir_module_duration``). With ``JAXELASTIC_COMPILE_NAMES=1`` it also lists the
largest compilations of each test by function name (``jax_log_compiles``), which shows what
compiles twice: the same function under two argument signatures (a weakly typed Python float
against a NumPy float64, a different shape) is compiled once per signature. Run it with
``-n 0``: under xdist each worker holds its own records and the controller prints none.
Docs: docs/testing.md.
"""

from __future__ import annotations

import collections
import logging
import os
import re
import time

import pytest

COMPILE = "/jax/core/compile/backend_compile_duration"
TRACE = "/jax/core/compile/jaxpr_trace_duration"
LOWER = "/jax/core/compile/jaxpr_to_mlir_module_duration"
NAMES_ENV = "JAXELASTIC_COMPILE_NAMES"
_FINISHED = re.compile(r"Finished XLA compilation of (.+) in ([0-9.eE+-]+) sec")

_seconds: collections.Counter = collections.Counter()
_counts: collections.Counter = collections.Counter()
_rows: list[tuple[float, float, float, float, int, str]] = []
_by_name: dict[str, list[tuple[float, str]]] = collections.defaultdict(list)
_current = [""]


def _on_duration(event: str, duration: float, **_: object) -> None:
    _seconds[event] += duration
    _counts[event] += 1


class _CompileLog(logging.Handler):
    """Collects JAX's "Finished XLA compilation of NAME in T sec" records per test."""

    def emit(self, record: logging.LogRecord) -> None:
        m = _FINISHED.search(record.getMessage())
        if m:
            _by_name[_current[0]].append((float(m.group(2)), m.group(1)))


def pytest_configure(config: pytest.Config) -> None:
    import jax

    jax.monitoring.register_event_duration_secs_listener(_on_duration)
    if os.environ.get(NAMES_ENV):
        jax.config.update("jax_log_compiles", True)
        for name in ("jax._src.dispatch", "jax._src.interpreters.pxla", "jax._src.compiler"):
            log = logging.getLogger(name)
            log.propagate = False  # keep the records out of the captured test output
        dispatch = logging.getLogger("jax._src.dispatch")
        dispatch.addHandler(_CompileLog())
        dispatch.setLevel(logging.DEBUG)


@pytest.hookimpl(hookwrapper=True)
def pytest_runtest_protocol(item: pytest.Item, nextitem: pytest.Item | None):
    _seconds.clear()
    _counts.clear()
    _current[0] = item.nodeid
    t0 = time.perf_counter()
    yield
    _rows.append((time.perf_counter() - t0, _seconds[COMPILE], _seconds[TRACE], _seconds[LOWER],
                  _counts[COMPILE], item.nodeid))


def pytest_terminal_summary(terminalreporter) -> None:
    write = terminalreporter.write_line
    write("== compile profile (s): wall  compile  trace  lower  compilations  test")
    for wall, comp, trace, lower, n, nodeid in sorted(_rows, reverse=True):
        write(f"{wall:8.2f} {comp:8.2f} {trace:6.2f} {lower:6.2f} {n:6d}  {nodeid}")
    for nodeid, rows in _by_name.items():
        rows.sort(reverse=True)
        write(f"== {nodeid}: {len(rows)} compilations, {sum(t for t, _ in rows):.1f} s; largest:")
        for t, name in rows[:8]:
            write(f"   {t:7.2f}  {name}")
