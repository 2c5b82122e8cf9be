"""Hostile inputs to the newest solver surface (round r6): ``OCPSolver(...,
solver="riccati-sqp")`` and its options, ``NLPSolver``'s options through ``OCPSolver``, the
guesses and parameters of ``OCPSolver.solve``, ``MPC(qp_solver="riccati")`` with
``MPC.export_c``, ``solvers.riccati.RiccatiQP``, and the public constructors and functions
that a generic sweep (each called with a string, NaN, None and a ragged list) found raising
foreign errors (``FreeTime``, ``MultiPhaseOCP``, ``monte_carlo``, ``SerialChain``,
``solve_ik``, ``solve_hqp``, ``NLPSolver``, ``compile_function``, ...).

Each case is (call, expected toolbox error class, a regular expression the message must match:
the argument's name, and the given value where it helps). Every case failed before this round
with a foreign error (ValueError / TypeError from ``float()``, ``int()``, ``pathlib``, CasADi's
``Function::call``, IPOPT's option parser) or was silently accepted (``tol=inf`` "converged"
at the guess, ``jit="yes"``, a C export whose plant cannot be compiled, a Riccati QP with NaN
data reported as solved).
"""

from __future__ import annotations

import functools
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
import pytest
from hostile import assert_toolbox_error

from models.chain import SerialChain
from models.lie import StateLayout
from models.model import Model
from models.transforms import trans_x, trans_z
from ocp import (
    EKF,
    MPC,
    OCP,
    FreeTime,
    Measurement,
    MultiPhaseOCP,
    OCPSolver,
    Trajectory,
    closed_loop,
    grid,
    monte_carlo,
)
from ocp.batch import classify_failure
from ocp.errors import (
    DimensionError,
    InvalidInputError,
    NonFiniteError,
    UnknownNameError,
)
from ocp.ik import solve_ik
from ocp.transcription import MultipleShooting
from solvers.hqp import nullspace_projection, solve_hqp, weighted_pseudo_inverse
from solvers.jit import compile_function, jit_options
from solvers.nlp import NLPSolver
from solvers.riccati import RiccatiQP

NAN, INF = float("nan"), float("inf")
RK4 = MultipleShooting("rk4")


def _model() -> Model:
    x, u = ca.SX.sym("x", 2), ca.SX.sym("u")
    return Model.from_expressions("double_integrator", x, u, ca.vertcat(x[1], u),
                                  u_lb=-1.0, u_ub=1.0)


def _ocp() -> OCP:
    """Drive a double integrator from (1, 0) towards rest: ∫ u² + x₁² dt, N = 10, T = 1 s."""
    prob = OCP(_model(), N=10, T=1.0, name="di")
    weight = prob.parameter("w", 1)
    prob.running_cost(weight[0] * prob.u[0] ** 2 + prob.x[0] ** 2)
    prob.initial_state([1.0, 0.0])
    return prob


def _sqp(**options: Any) -> OCPSolver:
    return OCPSolver(_ocp(), RK4, solver="riccati-sqp", **options)


@functools.cache
def _ipopt() -> OCPSolver:
    return OCPSolver(_ocp(), RK4)


def _guess(nx: int, nu: int | None) -> Trajectory:
    t = np.linspace(0.0, 1.0, 5)
    return Trajectory(t, np.zeros((5, nx)), None if nu is None else np.zeros((4, nu)))


def _mpc_ocp() -> OCP:
    prob = OCP(_model(), N=10, T=1.0, name="di_mpc")
    ref = prob.parameter("x_ref", 2)
    prob.running_cost(prob.u[0] ** 2 + ca.sumsqr(prob.x - ref))
    prob.control_bounds([-1.0], [1.0])
    return prob


def _new_mpc(**options: Any) -> MPC:
    return MPC(_mpc_ocp(), reference="x_ref", **options)


def _new_mpc_ref(reference: Any) -> MPC:
    return MPC(_mpc_ocp(), reference=reference)


@functools.cache
def _mpc() -> MPC:
    return _new_mpc(qp_solver="riccati", qp_fallback=None)


def _a_file(d: Path) -> Path:
    path = d / "a_file"
    path.write_text("not a folder")
    return path


N_QP, NX_QP, NU_QP = 3, 2, 1


def _qp_data(**changes: Any) -> dict[str, Any]:
    """A well-posed stage QP (N = 3, nx = 2, nu = 1): identity costs, x⁺ = x + [1, 1] u."""
    nw = NX_QP + NU_QP
    data = {"H": np.tile(np.eye(nw), (N_QP, 1, 1)), "g": np.zeros((N_QP, nw)),
            "A": np.tile(np.eye(NX_QP), (N_QP, 1, 1)), "B": np.ones((N_QP, NX_QP, NU_QP)),
            "c": np.zeros((N_QP, NX_QP)), "x0": np.ones(NX_QP), "HN": np.eye(NX_QP),
            "gN": np.zeros(NX_QP)}
    data.update(changes)
    return data


@functools.cache
def _qp() -> RiccatiQP:
    return RiccatiQP(N_QP, NX_QP, NU_QP, implementation="casadi")


Case = tuple[str, Callable[[Path], Any], type[Exception], str]

CASES: list[Case] = [
    # ------------------------------------------------ riccati-sqp options (were float()/int())
    ("sqp tol text", lambda d: _sqp(tol="abc"), InvalidInputError, r"tol: .*'abc'"),
    ("sqp tol NaN", lambda d: _sqp(tol=NAN), NonFiniteError, "tol"),
    ("sqp tol negative", lambda d: _sqp(tol=-1.0), InvalidInputError, r"tol: .*> 0"),
    ("sqp tol inf (was: converged at the guess)", lambda d: _sqp(tol=INF), NonFiniteError,
     "tol"),
    ("sqp max_iter text", lambda d: _sqp(max_iter="abc"), InvalidInputError,
     r"max_iter: expected an integer >= 1, got 'abc'"),
    ("sqp max_iter 0 (was: 0 iterations)", lambda d: _sqp(max_iter=0), InvalidInputError,
     "max_iter"),
    ("sqp max_iter 2.5 (was: truncated)", lambda d: _sqp(max_iter=2.5), InvalidInputError,
     "max_iter"),
    ("sqp max_iter True", lambda d: _sqp(max_iter=True), InvalidInputError, "max_iter"),
    ("sqp verbose text (was: printing)", lambda d: _sqp(verbose="no"), InvalidInputError,
     r"verbose: expected True or False, got 'no'"),
    ("sqp jit text", lambda d: _sqp(jit="yes"), InvalidInputError, r"jit: .*'yes'"),
    ("sqp qp_tol text", lambda d: _sqp(qp_tol="x"), InvalidInputError, r"qp_tol: .*'x'"),
    ("sqp qp_tol zero (was: named 'RiccatiQP tol')", lambda d: _sqp(qp_tol=0.0),
     InvalidInputError, "qp_tol"),
    ("sqp implicit integrator with stage variables",
     lambda d: OCPSolver(_ocp(), MultipleShooting("gauss4"), solver="riccati-sqp"),
     InvalidInputError, r"riccati-sqp.*gauss4.*newton_iterations"),
    ("sqp cvodes", lambda d: OCPSolver(_ocp(), MultipleShooting("cvodes"),
                                       solver="riccati-sqp"), InvalidInputError,
     r"riccati-sqp.*integrator='cvodes'"),
    # ------------------------------------------------ NLPSolver options (IPOPT's parser)
    ("ipopt tol text", lambda d: OCPSolver(_ocp(), RK4, tol="abc"), InvalidInputError,
     r"tol: .*'abc'"),
    ("ipopt tol NaN (was: solved)", lambda d: OCPSolver(_ocp(), RK4, tol=NAN),
     NonFiniteError, "tol"),
    ("ipopt verbose text", lambda d: OCPSolver(_ocp(), RK4, verbose="x"), InvalidInputError,
     r"verbose: .*'x'"),
    ("ipopt jit text", lambda d: OCPSolver(_ocp(), RK4, jit="x"), InvalidInputError,
     r"jit: .*'x'"),
    ("ipopt expand text", lambda d: OCPSolver(_ocp(), RK4, expand="x"), InvalidInputError,
     r"expand: .*'x'"),
    # ------------------------------------------------ OCPSolver.solve arguments
    ("guess of another state size (was: CasADi Function::call)",
     lambda d: _ipopt().solve(guess=_guess(3, 1)), DimensionError,
     r"guess: expected a Trajectory of 2 states and 1 controls, got 3 states"),
    ("guess of another control size", lambda d: _ipopt().solve(guess=_guess(2, 2)),
     DimensionError, r"guess: .*1 controls, got 2 states and 2 controls"),
    ("guess without controls (was: numpy broadcast)",
     lambda d: _ipopt().solve(guess=_guess(2, None)), DimensionError, r"guess: .*0 controls"),
    ("params a list (was: dict() TypeError)", lambda d: _ipopt().solve(params=[1.0]),
     InvalidInputError, r"params: expected a mapping"),
    ("p text", lambda d: _ipopt().solve(p="a", params={"w": 1.0}), InvalidInputError,
     r"p: .*'a'"),
    ("warm_start text (was: truthy)", lambda d: _ipopt().solve(warm_start="yes"),
     InvalidInputError, r"warm_start: expected True or False"),
    ("best_iterate text", lambda d: _ipopt().solve(best_iterate="yes"), InvalidInputError,
     "best_iterate"),
    ("check text", lambda d: _ipopt().solve(check="no"), InvalidInputError, "check"),
    # ------------------------------------------------ OCP builder and OCPSolver.indices
    ("running cost a ragged list (was: numpy ValueError)",
     lambda d: _ocp().running_cost([[1.0, 2.0], [3.0]]), InvalidInputError, "running_cost"),
    ("rate cost weight a ragged list", lambda d: _ocp().rate_cost([[1.0, 2.0], [3.0]]),
     InvalidInputError, "rate_cost weight"),
    ("param name a list (was: unhashable)", lambda d: _ocp().param(["w"]), InvalidInputError,
     r"param: expected a parameter name"),
    ("parameter name NaN (was: CasADi NotImplementedError)",
     lambda d: _ocp().parameter(NAN), InvalidInputError, r"parameter: expected a non-empty"),
    ("parameter size -1 (was: CasADi NotImplementedError)",
     lambda d: _ocp().parameter("v", -1), InvalidInputError, r"parameter 'v': n"),
    ("param_values of a string (was: dict() ValueError)",
     lambda d: _ocp().param_values("w"), InvalidInputError, r"params: expected a mapping"),
    ("indices of phase text (was: TypeError)", lambda d: _ipopt().indices("x"),
     InvalidInputError, r"phase: expected an integer >= 0, got 'x'"),
    ("indices of phase 5 of 1 (was: IndexError)", lambda d: _ipopt().indices(5),
     InvalidInputError, r"phase: expected 0 to 0, got 5"),
    ("OCP name an array (was: ambiguous truth value)",
     lambda d: OCP(_model(), N=10, T=1.0, name=np.zeros(3)), InvalidInputError,
     r"name: expected a string or None"),
    ("OCPSolver solver a list (was: ambiguous truth value)",
     lambda d: OCPSolver(_ocp(), RK4, solver=["ipopt"]), UnknownNameError,
     r"solver: expected a solver name \(str\)"),
    ("grid axis text (was: float() ValueError)", lambda d: grid(mass="heavy"),
     InvalidInputError, r"grid axis 'mass': .*'heavy'"),
    # ------------------------------------------------ constructors found by a generic sweep
    ("FreeTime guess text (was: numpy TypeError)", lambda d: FreeTime("long"),
     InvalidInputError, r"FreeTime.guess: .*'long'"),
    ("FreeTime bound NaN (was: accepted)", lambda d: FreeTime(1.0, lb=NAN), NonFiniteError,
     "FreeTime.lb"),
    ("MultiPhaseOCP of a number (was: TypeError)", lambda d: MultiPhaseOCP(3.0),
     InvalidInputError, r"phases: expected a non-empty list of ocp.OCP, got float"),
    ("monte_carlo n text (was: TypeError)", lambda d: monte_carlo("many"), InvalidInputError,
     r"n \(runs\): expected an integer >= 1, got 'many'"),
    ("monte_carlo n NaN (was: islice ValueError)", lambda d: monte_carlo(NAN),
     InvalidInputError, r"n \(runs\)"),
    ("monte_carlo distribution not callable (was: TypeError)",
     lambda d: monte_carlo(3, mass=1.0), InvalidInputError, r"mass: expected a callable"),
    ("SerialChain of nothing (was: TypeError)", lambda d: SerialChain(None),
     InvalidInputError, r"SerialChain: expected a list of Body, got NoneType"),
    ("classify_failure of a number (was: TypeError)", lambda d: classify_failure(NAN),
     InvalidInputError, r"outcomes: expected a sequence"),
    ("solve_ik of a string (was: AttributeError)", lambda d: solve_ik("panda", np.zeros(7)),
     InvalidInputError, r"stack: expected an ocp.ik TaskStack, got str"),
    ("solve_hqp of a string (was: AttributeError)", lambda d: solve_hqp("levels"),
     InvalidInputError, r"levels: expected a list of Level objects, got str"),
    ("solve_hqp of numbers (was: AttributeError)", lambda d: solve_hqp([1.0]),
     InvalidInputError, r"levels: expected Level objects, got \['float'\]"),
    ("weighted_pseudo_inverse of None (was: TypeError)",
     lambda d: weighted_pseudo_inverse(None), InvalidInputError,
     r"tasks: expected a list of \(J, w\) pairs"),
    ("nullspace_projection of a lone matrix (was: unpacking ValueError)",
     lambda d: nullspace_projection([np.eye(2)]), InvalidInputError, r"tasks\[0\]: expected"),
    ("Model.symbols of a string (was: AttributeError)", lambda d: _model().symbols("SX"),
     InvalidInputError, r"kind: expected casadi.SX or casadi.MX, got 'SX'"),
    ("trans_x of text (was: float() ValueError)", lambda d: trans_x("far"), InvalidInputError,
     r"d \(translation\): expected a number, got 'far'"),
    ("trans_z of NaN (was: a NaN transform)", lambda d: trans_z(NAN), NonFiniteError,
     r"d \(translation\)"),
    ("StateLayout of None (was: TypeError)", lambda d: StateLayout(None), InvalidInputError,
     r"layout: expected \(kind, count\) pairs, got None"),
    ("NLPSolver of None (was: TypeError)", lambda d: NLPSolver(None), InvalidInputError,
     r"nlp: expected a mapping .*got NoneType"),
    ("compile_function of a string (was: AttributeError)",
     lambda d: compile_function("f"), InvalidInputError,
     r"fn: expected a casadi.Function, got str"),
    ("jit_options flags a number (was: TypeError)", lambda d: jit_options(3),
     InvalidInputError, r"flags: expected a list of compiler flags"),
    # ------------------------------------------------ MPC options
    ("MPC qp_options a string (was: dict() ValueError)",
     lambda d: _new_mpc(qp_solver="riccati", qp_options="tight"), InvalidInputError,
     r"qp_options: expected a mapping of options or None, got 'tight'"),
    ("MPC nlp_options a list", lambda d: _new_mpc(scheme="nlp", nlp_options=[1]),
     InvalidInputError, r"nlp_options: expected a mapping"),
    ("MPC reference a list (was: unhashable)", lambda d: _new_mpc_ref(["x_ref"]),
     UnknownNameError, r"reference \['x_ref'\] is not a problem parameter"),
    ("MPC first_step_iterations None (was: int() TypeError)",
     lambda d: _new_mpc(first_step_iterations=None), InvalidInputError,
     r"first_step_iterations: expected an integer >= 1, got None"),
    ("MPC qp_solver an array (was: ambiguous truth value)",
     lambda d: _new_mpc(qp_solver=np.zeros(2)), UnknownNameError, "qp_solver"),
    ("MPC scheme a list (was: ambiguous truth value)",
     lambda d: _new_mpc(scheme=["rti"]), UnknownNameError, "scheme"),
    ("MPC riccati condensing text (was: 'got condensing=True')",
     lambda d: _new_mpc(qp_solver="riccati", condensing="no"), InvalidInputError,
     r"condensing: expected True or False, got 'no'"),
    ("MPC condensing text (was: truthy)", lambda d: _new_mpc(condensing="no"),
     InvalidInputError, r"condensing: expected True or False, got 'no'"),
    # ------------------------------------------------ closed loop and estimation
    ("closed_loop plant a string (was: AttributeError)",
     lambda d: closed_loop("plant", _mpc(), [1.0, 0.0], 0.3), InvalidInputError,
     r"plant: expected a models.Model, got str"),
    ("closed_loop x0 text (was: float() ValueError)",
     lambda d: closed_loop(_model(), _mpc(), "start", 0.3), InvalidInputError, r"x0: .*'start'"),
    ("closed_loop duration inf (was: OverflowError)",
     lambda d: closed_loop(_model(), _mpc(), [1.0, 0.0], INF), NonFiniteError,
     r"duration \(s\)"),
    ("closed_loop duration text (was: TypeError)",
     lambda d: closed_loop(_model(), _mpc(), [1.0, 0.0], "long"), InvalidInputError,
     r"duration \(s\): .*'long'"),
    ("closed_loop policy period text (was: TypeError)",
     lambda d: closed_loop(_model(), lambda t, x: [0.0], [1.0, 0.0], 0.3, dt="fast"),
     InvalidInputError, r"dt \(s\): .*'fast'"),
    ("closed_loop integrator a list (was: unhashable)",
     lambda d: closed_loop(_model(), _mpc(), [1.0, 0.0], 0.3, integrator=["rk4"]),
     InvalidInputError, r"integrator: expected an integrator name"),
    ("discretize method a list (was: unhashable)",
     lambda d: _model().discretize(0.1, ["rk4"]), UnknownNameError,
     r"method: expected an integrator name"),
    ("Measurement R text (was: float() ValueError)",
     lambda d: Measurement(_model(), R="small"), InvalidInputError, r"R.*'small'"),
    ("EKF dt None (was: CasADi Function::call)",
     lambda d: EKF(_model(), Measurement(_model(), R=0.01), 1e-3, None, [0.0, 0.0], 1.0),
     InvalidInputError, r"dt \(s\): expected a number, got None"),
    # ------------------------------------------------ MPC.export_c (were pathlib / OSError)
    ("export folder is a file", lambda d: _mpc().export_c(_a_file(d)), InvalidInputError,
     r"folder: expected a folder, got the existing file"),
    ("export folder below a file", lambda d: _mpc().export_c(_a_file(d) / "sub"),
     InvalidInputError, r"folder: cannot create"),
    ("export folder a number", lambda d: _mpc().export_c(3), InvalidInputError,
     r"folder: expected a non-empty folder path .*got 3"),
    ("export folder empty (was: the working directory)", lambda d: _mpc().export_c(""),
     InvalidInputError, "folder"),
    ("export folder with a NUL byte", lambda d: _mpc().export_c(f"{d}/a\0b"),
     InvalidInputError, "folder"),
    ("export name a number (was: accepted)", lambda d: _mpc().export_c(d / "c", name=3),
     InvalidInputError, r"name: expected a non-empty string"),
    ("export name empty (was: 'f')", lambda d: _mpc().export_c(d / "c", name=" "),
     InvalidInputError, "name"),
    ("export name too long for a file (was: OSError)",
     lambda d: _mpc().export_c(d / "c", name="x" * 300), InvalidInputError,
     r"name: expected at most 200 characters"),
    ("export implicit plant (was: C that cannot compile)",
     lambda d: _mpc().export_c(d / "c", plant_integrator="gauss4"), UnknownNameError,
     r"plant_integrator: .*got 'gauss4'"),
    ("export plant_substeps zero (was: named 'substeps')",
     lambda d: _mpc().export_c(d / "c", plant_substeps=0), InvalidInputError,
     r"plant_substeps: expected an integer >= 1"),
    ("export unknown option (was: TypeError)", lambda d: _mpc().export_c(d / "c", speed=1),
     UnknownNameError, r"export_c: unknown options \['speed'\]"),
    # ------------------------------------------------ RiccatiQP
    ("RiccatiQP N text (was: TypeError)", lambda d: RiccatiQP("a", 2, 1), InvalidInputError,
     r"RiccatiQP N: expected an integer >= 1, got 'a'"),
    ("RiccatiQP N 2.5 (was: accepted)", lambda d: RiccatiQP(2.5, 2, 1), InvalidInputError,
     "RiccatiQP N"),
    ("RiccatiQP ng 1.5", lambda d: RiccatiQP(3, 2, 1, 1.5), InvalidInputError, "RiccatiQP ng"),
    ("RiccatiQP jit text", lambda d: RiccatiQP(3, 2, 1, jit="x"), InvalidInputError,
     "RiccatiQP jit"),
    ("RiccatiQP H NaN (was: success with NaN)",
     lambda d: _qp().solve(**_qp_data(H=np.full((N_QP, 3, 3), NAN))), NonFiniteError,
     r"RiccatiQP.solve: H: expected finite"),
    ("RiccatiQP x0 NaN (was: success with NaN)",
     lambda d: _qp().solve(**_qp_data(x0=[NAN, 0.0])), NonFiniteError, r"x0: .*\[0\]"),
    ("RiccatiQP g text (was: ValueError)", lambda d: _qp().solve(**_qp_data(g="abc")),
     InvalidInputError, r"RiccatiQP.solve: g: .*'abc'"),
    ("RiccatiQP bounds NaN", lambda d: _qp().solve(**_qp_data(), lb=np.full((N_QP, 3), NAN)),
     NonFiniteError, r"lb: expected non-NaN"),
    ("RiccatiQP lam0 NaN", lambda d: _qp().solve(**_qp_data(), lam0=np.full(22, NAN)),
     NonFiniteError, "lam0"),
]


@pytest.mark.parametrize("name, call, error, pattern", CASES, ids=[c[0] for c in CASES])
def test_hostile_input_gets_the_toolboxs_error(tmp_path: Path, name: str,
                                               call: Callable[[Path], Any],
                                               error: type[Exception], pattern: str) -> None:
    assert_toolbox_error(lambda: call(tmp_path), error, pattern)


def test_refused_export_writes_nothing(tmp_path: Path) -> None:
    # every export refusal above is found before any file is generated
    for options in ({"name": 3}, {"plant_integrator": "cvodes"}, {"plant_substeps": 2.5}):
        with pytest.raises(InvalidInputError):
            _mpc().export_c(tmp_path / "out", **options)
    assert not (tmp_path / "out").exists()


def test_numpy_option_values_are_accepted_and_solve() -> None:
    # the option checks accept numpy scalars, a size-1 array (qp_tol: was a TypeError of
    # float()) and jit=None (the default); the SQP then reaches IPOPT's optimum of the same
    # NLP (both stop at 1e-8 on the scaled KKT error: 1e-7 relative on the cost)
    sqp = _sqp(tol=np.float64(1e-8), max_iter=np.int64(50), jit=None, qp_tol=np.array([1e-9]))
    cost = sqp.solve(params={"w": 1.0}).cost
    assert cost == pytest.approx(_ipopt().solve(params={"w": 1.0}).cost, rel=1e-7)


def test_non_convex_riccati_qp_is_not_reported_solved() -> None:
    # H = -I makes the QP unbounded below: the recursion has no answer, the solution must say
    # so (before: success=True, residual 0, states NaN)
    sol = _qp().solve(**_qp_data(H=-np.tile(np.eye(3), (N_QP, 1, 1))))
    assert not sol.success and sol.residual == INF


def test_riccati_mpc_step_from_an_overflowing_state_fails_honestly() -> None:
    # x = 1e300 overflows the QP data (x² = inf): the step must report the failure and return a
    # finite control within the bounds |u| <= 1, never NaN
    mpc = _mpc()
    mpc.reset()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)      # numpy's overflow in the QP data
        u = mpc.step([1e300, 0.0], reference=[0.0, 0.0])
    assert mpc.last.health == "failed" and mpc.last.fallback
    assert np.all(np.isfinite(u)) and np.all(np.abs(u) <= 1.0)
