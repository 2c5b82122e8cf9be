"""The sections of ``ocp demo``: which example scripts each one runs, and with what sizes.

A section names example files of the repository's ``examples/`` folder (file stems) and the
keyword arguments given to each one's ``main(outdir, **kwargs)``; the problems themselves live
in the examples, written with the public API. Sizes are chosen so that the whole demo runs in
about 40 s on a 2-core machine (the examples' defaults are the full-size runs).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any


@dataclass(frozen=True)
class Section:
    """One demo section.

    Attributes:
        title: what the section shows (one line).
        examples: (example file stem, keyword arguments of its ``main``) pairs, run in order.
        requires: an optional distribution the section needs; without it the section is
            reported as SKIPPED (empty: none).
    """

    title: str
    examples: tuple[tuple[str, dict[str, Any]], ...]
    requires: str = ""
    hint: str = field(default="", compare=False)
    """how to install what ``requires`` names (printed with the skip)."""


SECTIONS: dict[str, Section] = {
    "arm_falling": Section("PUMA 560 falling under gravity (CVODES, energy conservation)",
                           (("puma_falling", {}),)),
    "vehicles": Section("Vehicles: wheeled robots (rolling constraints) and a quadrotor flip",
                        (("unicycle_circle", {}), ("quadrotor_flip", {"dt": 0.004}))),
    "fixedwing": Section("Fixed-wing aircraft: Aerosonde trim, linear modes, elevator doublet",
                         (("fixedwing_trim", {}),)),
    "swingup": Section("Trajectory optimisation: cart-pole swing-up (Kelly 2017) and the "
                       "brachistochrone", (("cartpole_swingup", {"compare": False}),
                                           ("brachistochrone", {"compare": False}))),
    "arm_min_time": Section("Trajectory optimisation: PUMA 560 point to point in minimum time",
                            (("arm_min_time", {}),)),
    "ocp_vehicles": Section("Trajectory optimisation: car and truck-trailer parking, quadrotor "
                            "through a window",
                            (("car_parking", {"compare": False}),
                             ("truck_trailer_parking", {"compare": False}),
                             ("quadrotor_window", {"compare": False}))),
    "mpc": Section("Model predictive control: cart-pole P2, obstacle avoidance, arm tracking",
                   (("mpc_cartpole", {"schemes": ("rti",)}), ("mpc_diffdrive_obstacles", {}),
                    ("mpc_arm_tracking", {}))),
    "ik": Section("Inverse kinematics: Panda reaching poses with strict task priorities",
                  (("ik_panda", {}),)),
    "wbid": Section("Whole-body inverse dynamics: Solo12 lifts and places a foot",
                    (("quadruped_wbid", {"rate": 250.0}),), requires="example-robot-data",
                    hint="needs the Solo12 URDF of example-robot-data: "
                         "pip install example-robot-data"),
    "timing": Section("PUMA 560: IK waypoints, TOPP-RA under torque limits, computed-torque "
                      "tracking", (("puma_topp_tracking", {}),)),
    "batch": Section("Batch solves: a swing-up parameter sweep and a quadrotor MPC Monte Carlo",
                     (("batch_cartpole_grid", {"m2": (0.2, 0.3),
                                               "u_max": (0.0, 15.0, 20.0)}),
                      ("batch_quadrotor_mc", {"runs": 8}))),
    "estimation": Section("Estimation: parameter fit with intervals, EKF and MHE, robust "
                          "multi-stage MPC, offset-free MPC",
                          (("estimation_fit_friction", {"seconds": 8.0}),
                           ("estimation_mhe_pendulum", {"steps": 100}),
                           ("estimation_multistage_cart", {"steps": 40}),
                           ("estimation_offset_free_quadrotor", {"seconds": 6.0}))),
}
"""Section name -> ``Section``, run in this order."""
