"""``MPC.export_c`` (``ocp.mpc.export``): the exported C library against the Python controller.

* the C closed loop of P2 (``examples/c_export/main.c``: the exported step and the exported
  RK4 plant, compiled by the system C compiler) against the Python closed loop of the same
  controller (``ocp.closed_loop``; the toolbox's plant), to 1e-8 relative, and both against
  P2's published closed-loop cost, for both exportable QP solvers: the structured
  ``"riccati"`` (its C source in the library) and CasADi's qrqp;
* the exported Functions, evaluated in Python as the C step calls them, against ``MPC.step``
  for the condensed QP and an input-rate limit (augmented state);
* refusals: a scheme or QP solver that cannot be exported.
"""

from __future__ import annotations

import importlib.util
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest
from examples_loader import EXAMPLES, load_example

from ocp.errors import InvalidInputError
from ocp.mpc.export_functions import (
    iteration_function,
    parameters_function,
    shift_function,
)

P2_COST = 5.1857170
"""P2's closed-loop cost found by every tool of benchmarks/PROBLEMS.md (converged NLPs)."""


def _c_export_script():
    path = EXAMPLES / "c_export" / "cartpole_export.py"
    spec = importlib.util.spec_from_file_location("cartpole_export", path)
    module = importlib.util.module_from_spec(spec)
    sys.modules["cartpole_export"] = module
    spec.loader.exec_module(module)
    return module


@pytest.mark.skipif(shutil.which("cc") is None and shutil.which("gcc") is None,
                    reason="no C compiler (cc or gcc) on PATH")
@pytest.mark.parametrize("qp_solver", ["riccati", "qrqp"])
def test_exported_c_closed_loop_matches_the_python_loop(tmp_path, qp_solver):
    script = _c_export_script()
    folder = script.export(tmp_path / "lib", qp_solver)
    names = ["cartpole.h", "cartpole.c", "cartpole_casadi.c", "cartpole_data.c", "Makefile",
             "CMakeLists.txt"] + (["cartpole_riccati.c"] if qp_solver == "riccati" else [])
    for name in names:
        assert (folder / name).is_file(), name
    assert ("cartpole_riccati.o" in (folder / "Makefile").read_text()) == \
        (qp_solver == "riccati")
    c = script.run_c(script.build(folder))
    py = script.run_python(qp_solver)
    assert c["fallbacks"] == 0 and py["fallbacks"] == 0
    # the same QPs solved by the same algorithm (generated C vs CasADi's qrqp plugin, or the
    # toolbox's C Riccati solver in both), the same RK4 plant (generated vs CasADi's VM):
    # rounding differences only, far below 1e-8
    assert c["closed_loop_cost"] == pytest.approx(py["closed_loop_cost"], rel=1e-8)
    # the same path through the solver: the same QPs answered by the warm start (the
    # previous step's active set carried in the C step's multipliers), most of them
    assert c["qp_warm_solves"] == py["qp_warm_solves"]
    if qp_solver == "riccati":
        assert c["qp_warm_solves"] >= 0.9 * c["qp_solves"]
    assert c["final_error"] == pytest.approx(py["final_error"], rel=1e-6, abs=1e-12)
    # RTI (one QP per step) against the converged NLPs of the published value: 1e-5 relative
    assert py["closed_loop_cost"] == pytest.approx(P2_COST, rel=1e-5)


def _emulated_first_step(mpc, x, ref):
    """The first C step (its iteration control) from the exported Functions, in Python."""
    st, e = mpc.st, mpc.engine
    it, sh = iteration_function(e, "it"), shift_function(e, "sh")
    pa = parameters_function(st, "pa")
    xa = np.concatenate([x, np.zeros(st.nxa - st.nx)])
    P = np.array(pa(mpc.problem.p_value, st.user_default, np.tile(ref, st.N + 1), 0.0,
                    xa)).ravel()
    X, U = np.tile(xa, st.N + 1), np.zeros(st.nu * st.N)
    lx, la = np.zeros(e.conic.args["g"].size), np.zeros(e.conic.args["lba"].size)
    for _ in range(mpc.first_step_iterations):
        X, U, lx, la, norm, ok, _ = (np.array(v).ravel() for v in it(X, U, lx, la, P, xa))
        if not ok[0] or norm[0] < e.tol:
            break
    u = np.clip(U[:st.nu], st.ua_lb, st.ua_ub)
    return (u, *(np.array(v).ravel() for v in sh(X, U, lx, la, P)))


@pytest.mark.parametrize("options", [{"condensing": True}, {"condensing": False,
                                                             "input_rate": 200.0}],
                         ids=["condensed", "sparse-input-rate"])
def test_exported_functions_reproduce_mpc_step(options):
    mpc_cartpole = load_example("mpc_cartpole")
    mpc = mpc_cartpole.controller(qp_solver="qrqp", qp_fallback=None, **options)
    x = np.array([0.1, np.pi - 0.2, 0.0, 0.3])
    u_c, X, U, lx, la = _emulated_first_step(mpc, x, mpc_cartpole.X_REF)
    u = mpc.step(x, 0.0, reference=mpc_cartpole.X_REF)
    e = mpc.engine
    # the same operations on the same numbers in another order at most: rounding, 1e-9
    np.testing.assert_allclose(u_c, u, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(X, e.Xf, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(U, e.Uf, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(lx, e.lam[0], rtol=1e-7, atol=1e-9)
    np.testing.assert_allclose(la, e.lam[1], rtol=1e-7, atol=1e-9)


def test_export_refuses_what_it_cannot_generate(tmp_path):
    mpc_cartpole = load_example("mpc_cartpole")
    with pytest.raises(InvalidInputError, match="qrqp"):
        mpc_cartpole.controller(qp_solver="daqp").export_c(tmp_path)
    with pytest.raises(InvalidInputError, match="scheme"):
        mpc_cartpole.controller(scheme="nlp").export_c(tmp_path)
    assert not any(Path(tmp_path).iterdir())
