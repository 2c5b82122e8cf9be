"""The problem library (tests/problems/): every published problem solved with the DEFAULT
settings of ``ocp.solve`` (default transcription, solver, validation and refinement).

Each must reach its published optimum and validate, or the toolbox must say that it did
not (``traj.ok`` False or ``traj.refinement.ok`` False, with advice): a quietly wrong answer
fails. The tolerance is the larger of what the source supports and what the default claims:
the refinement's cost check resolves the cost to ``cost_rtol`` = 1e-3 (relative), so an
optimum resolved to that and missed by more is a defect of the claim.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

sys.path.insert(0, str(Path(__file__).parent))
from problems import PROBLEMS, Problem  # noqa: E402

from ocp.errors import SolverError  # noqa: E402
from ocp.solve import solve  # noqa: E402

DEFAULT_COST_RTOL = 1e-3   # ocp.refine: the cost resolution solve() claims by default


def test_the_library_has_at_least_40_published_problems() -> None:
    assert len(PROBLEMS) >= 40
    assert len({p.name for p in PROBLEMS}) == len(PROBLEMS)
    assert all(p.source and p.rtol > 0 for p in PROBLEMS)


@pytest.mark.parametrize("problem", PROBLEMS, ids=[p.name for p in PROBLEMS])
def test_published_problem_with_default_settings(problem: Problem) -> None:
    try:
        traj = solve(problem.build())
    except SolverError as exc:          # a failure is said, with the solver's status
        pytest.fail(f"{problem.name}: the default solve failed: {exc}")
    value = problem.objective(traj)
    tol = max(problem.rtol, DEFAULT_COST_RTOL) * max(1.0, abs(problem.optimum))
    report = traj.refinement
    claims_ok = traj.ok and report is not None and report.ok
    if claims_ok:
        # the toolbox says: validated and the cost resolved: it must be right
        assert abs(value - problem.optimum) <= tol, (
            f"{problem.name}: {value} vs published {problem.optimum} "
            f"(tolerance {tol:.2e}) but reported ok\n{report.summary()}")
    else:
        # not ok: it must say why, and what it needs
        assert report is not None and report.advice, report
