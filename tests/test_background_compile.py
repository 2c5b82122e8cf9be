"""Compiling into the disk cache in a detached process (``solvers.background_compile``) and the
automatic JIT of ``solver="fddp"`` that uses it."""

from __future__ import annotations

from pathlib import Path

import casadi as ca
import numpy as np
import pytest

import ocp.fddp
from ocp import OCPSolver
from solvers import background_compile, jit
from tests.test_fddp import pendulum_problem

pytestmark = pytest.mark.skipif(jit.find_compiler() is None, reason="needs a C compiler")


def test_a_missing_library_is_compiled_once_in_the_background(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    x = ca.SX.sym("x", 3)
    fn = ca.Function("bg_test", [x], [ca.sin(x) * ca.sumsqr(x)])
    background_compile.wait(120)         # earlier tests' compiles (a clean count)
    assert background_compile.compiled_or_later([fn], ("-O0",)) == [None]
    assert background_compile.compiled_or_later([fn], ("-O0",)) == [None]   # marker: no 2nd
    assert len(background_compile.STARTED) == 1
    background_compile.wait(120)
    compiled = background_compile.compiled_or_later([fn], ("-O0",))[0]
    assert compiled is not None and not background_compile.STARTED
    point = np.array([0.3, -1.2, 2.0])
    np.testing.assert_allclose(np.asarray(compiled(point)).ravel(),
                               np.sin(point) * (point @ point), rtol=1e-14)
    assert not list(tmp_path.rglob("*.pending*"))               # the markers are gone


def test_no_compiler_means_the_vm(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(background_compile, "jit_available", lambda: False)
    x = ca.SX.sym("x")
    assert background_compile.compiled_or_later([ca.Function("f", [x], [x])], ("-O0",)) == [None]


def test_fddp_runs_in_the_vm_until_its_library_is_cached(
        monkeypatch: pytest.MonkeyPatch, tmp_path: Path) -> None:
    monkeypatch.setenv("OCP_CACHE_DIR", str(tmp_path))
    monkeypatch.setattr(ocp.fddp, "JIT_MIN_WORK", 0)        # this small problem qualifies
    background_compile.wait(120)         # earlier tests' compiles (a clean count)
    solver = OCPSolver(pendulum_problem(), solver="fddp")
    first = solver.solve()
    assert first.stats["raw"]["jit"].startswith("VM (compiling")
    background_compile.wait(120)
    again = solver.solve()                 # the same solver swaps in the compiled copies
    assert again.stats["raw"]["jit"] == "compiled"
    assert again.cost == pytest.approx(first.cost, rel=1e-10)
    second = OCPSolver(pendulum_problem(), solver="fddp").solve()
    assert second.stats["raw"]["jit"] == "compiled"
    assert second.stats["iterations"] == first.stats["iterations"]
    assert second.cost == pytest.approx(first.cost, rel=1e-10)
    forced = OCPSolver(pendulum_problem(), solver="fddp", jit=False).solve()
    assert forced.stats["raw"]["jit"] == "VM"
