"""Many solves at once: parameter sweeps of OCPs and Monte Carlo closed-loop runs.

    def make_problem():                      # module-level: it travels to the workers by name
        ocp = OCP(cartpole(), N=100, T=2.0)
        umax = ocp.parameter("u_max", 1, 20.0)
        ...
        return ocp

    table = solve_many(make_problem, grid(m2=[0.2, 0.3, 0.4], u_max=[15, 20]),
                       executor="process", path="sweep.jsonl")
    table.column("objective"); table.plot("m2", "objective")

Problems are built once per worker process by calling the factory, then re-solved with each
parameter set: names are problem parameters (``OCP.parameter``) or model parameters (by the
model's names). The parameter sets are ordered so that neighbours follow each other
(serpentine order through a grid), cut into chunks of ``chunk_size`` and every chunk is solved
by one worker, each solve warm-started from the previous one of its chunk (primal and dual).
The chunks do not depend on the executor, so the serial, process-pool and Dask runs give the
same table. Each finished row is appended to ``path`` (JSON lines); a run given the same path
skips the rows already there, so an interrupted sweep resumes where it stopped. A failed or
infeasible solve is a row with ``status`` and ``success=False``, never an exception.

Honesty (``ocp.batch.diagnose``, ``ocp.batch.pool``, ``ocp.batch.records``): a reported
infeasibility is re-checked from extra starts before a row says "infeasible" (else "local
failure"); ``loosens=`` flags objectives that a tighter bound beats; a worker that dies gives
failed rows and no worker outlives the sweep; resume skips unreadable lines of the results
file and never glues a new record to a cut one.
"""

from ocp.batch.diagnose import classify_failure, flag_monotonicity
from ocp.batch.montecarlo import (
    ScenarioFactory,
    closed_loop_chunk,
    closed_loop_many,
    monte_carlo,
)
from ocp.batch.pool import EXECUTORS, run_chunks
from ocp.batch.results import BatchResult
from ocp.batch.sweep import IPOPT_WARM_START, ProblemFactory, grid, solve_chunk, solve_many

__all__ = ["EXECUTORS", "IPOPT_WARM_START", "BatchResult", "ProblemFactory", "ScenarioFactory",
           "classify_failure", "closed_loop_chunk", "closed_loop_many", "flag_monotonicity",
           "grid", "monte_carlo", "run_chunks", "solve_chunk", "solve_many"]
