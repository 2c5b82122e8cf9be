"""MPC stabilisation of Kelly's (2017) cart-pole from 0.2 rad off upright.

The problem is P2 of benchmarks/PROBLEMS.md.

Horizon N = 20 stages of 0.05 s, stage cost (x - x_ref)' Q (x - x_ref) + R u², Q = diag(1, 10,
0.1, 0.1), R = 0.01, terminal weight 10 Q, |F| <= 20 N, |q1| <= 2 m; 100 closed-loop steps
against a plant integrated by RK4 with 10 substeps. Every tool in benchmarks/PROBLEMS.md
reaches the closed-loop cost 5.1857170 and the final error 0.00386. Run with each scheme of
``ocp.MPC``: the real-time iteration (RTI, one Gauss-Newton QP per step), SQP to
convergence, and the full NLP with IPOPT and FATROP.

Run: .venv/bin/python examples/mpc_cartpole.py [OUTDIR]
     -> OUTDIR/mpc_cartpole.png (default examples/out/)
"""

import sys
from pathlib import Path

from ocp.demos.mpc import P2_COST, cartpole_stabilisation


def main(outdir: Path) -> int:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    outdir.mkdir(parents=True, exist_ok=True)
    runs = [cartpole_stabilisation("rti"), cartpole_stabilisation("sqp"),
            cartpole_stabilisation("nlp", solver="ipopt"),
            cartpole_stabilisation("nlp", solver="fatrop")]
    for r in runs:
        print("\n".join(r.summary()))
    print(f"reference closed-loop cost {P2_COST} (benchmarks/PROBLEMS.md, P2)")
    fig = runs[0].log.plot(outdir / "mpc_cartpole.png",
                           title="Cart-pole stabilised from 0.2 rad by RTI MPC (closed loop)")
    plt.close(fig)
    print(f"figure: {outdir / 'mpc_cartpole.png'}")
    return 0 if all(r.ok for r in runs) else 1


if __name__ == "__main__":
    default = Path(__file__).resolve().parent / "out"
    sys.exit(main(Path(sys.argv[1]) if len(sys.argv) > 1 else default))
