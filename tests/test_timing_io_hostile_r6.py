"""Hostile inputs to the timing API outside ``ocp.timing.jerk`` (``JerkLimit``, the keyword
limits and grids of ``parametrize`` / ``parametrize_jerk``, ``SplinePath``), the Ruckig
wrappers of ``ocp.timing.online``, ``Trajectory.save`` / ``load``, the figure paths of
``ocp.plot`` and ``ocp demo --out`` (round r6).

Each case is (call, expected toolbox error class, a regular expression the message must match,
naming the argument). Every case failed before this round: a foreign error (numpy's
``ValueError`` / ``TypeError``, ``zipfile``'s ``NotImplementedError``, ``FileExistsError``,
matplotlib's unknown format, ``AttributeError`` on a wrong object), a silently accepted value
(an empty ``JerkLimit``, ``ee_speed_max=nan`` taken as "no limit"), or a crash of the whole
process (``OnlineMotion.sample`` at a NaN time: Ruckig segfaults).
"""

from __future__ import annotations

import functools
import struct
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib
import numpy as np
import pytest
from hostile import assert_toolbox_error

from models import robots
from ocp import BatchResult, Trajectory
from ocp.cli import main as cli_main
from ocp.errors import DimensionError, InvalidInputError, NonFiniteError
from ocp.plot import plot_envelope, plot_solve_times, plot_trajectory
from ocp.plot.timing import plot_limits, plot_phase_plane, plot_tracking
from ocp.timing import (
    JerkLimit,
    JointTorqueLimit,
    LinePath,
    SplinePath,
    ToolJerkLimit,
    parametrize,
    parametrize_jerk,
    time_optimal_nlp,
)
from ocp.timing.controllers import JointPD
from ocp.timing.online import online_motion, through_waypoints

matplotlib.use("Agg")
NAN, INF = float("nan"), float("inf")
LINE = LinePath(np.zeros(2), [1.0, 0.5])


@functools.cache
def _motion() -> Any:
    """A Ruckig rest-to-rest motion of one joint, 0 -> 1 rad (limits 1 rad/s, rad/s², rad/s³)."""
    return online_motion([0.0], [1.0], qd_max=1.0, qdd_max=1.0, qddd_max=1.0)


@functools.cache
def _timing() -> Any:
    return parametrize(LINE, qd_max=1.0, qdd_max=2.0, grid=20)


def _batch() -> BatchResult:
    return BatchResult([{"a": 1.0, "success": True, "objective": 2.0}], ["a"])


def _traj() -> Trajectory:
    return Trajectory(np.linspace(0.0, 1.0, 4), np.zeros((4, 2)), np.zeros((3, 1)))


def _a_file(d: Path) -> Path:
    path = d / "a_file"
    path.write_text("not a folder")
    return path


def _zip_field(d: Path, offset: int, fmt: str, value: int) -> Path:
    """A saved trajectory with one field of its first central-directory entry overwritten
    (``offset`` bytes after the ``PK\\x01\\x02`` signature): a damaged file that ``zipfile``
    refuses with ``NotImplementedError``, not with ``BadZipFile``."""
    raw = bytearray(Path(_traj().save(d / "good.npz")).read_bytes())
    at = raw.index(b"PK\x01\x02") + offset
    struct.pack_into(fmt, raw, at, value)
    bad = d / "damaged.npz"
    bad.write_bytes(bytes(raw))
    return bad


Case = tuple[str, Callable[[Path], Any], type[Exception], str]

CASES: list[Case] = [
    # ------------------------------------------------ limits and grids (not ocp.timing.jerk)
    ("JerkLimit n negative (was: numpy ValueError)", lambda d: JerkLimit(1.0, -1),
     InvalidInputError, r"n \(joints\): expected an integer >= 1, got -1"),
    ("JerkLimit n text (was: numpy TypeError)", lambda d: JerkLimit(1.0, "2"),
     InvalidInputError, r"n \(joints\)"),
    ("JerkLimit n zero (was: an empty limit)", lambda d: JerkLimit(1.0, 0),
     InvalidInputError, r"n \(joints\)"),
    ("torque limit without a chain (was: AttributeError)",
     lambda d: JointTorqueLimit("puma"), InvalidInputError,
     r"chain: a torque limit needs a chain .*got str"),
    ("joint controller of 'two' joints (was: int() ValueError)",
     lambda d: JointPD("two", 1.0, 1.0), InvalidInputError,
     r"n \(joints\): expected an integer >= 1, got 'two'"),
    ("tool jerk norm text (was: truthy)",
     lambda d: ToolJerkLimit(robots.puma560(), 1.0, norm="no"), InvalidInputError,
     r"norm: expected True or False, got 'no'"),
    ("grid text (was: float() ValueError)",
     lambda d: parametrize_jerk(LINE, qd_max=1.0, qddd_max=1.0, grid="fine"),
     InvalidInputError, r"grid: .*'fine'"),
    ("ee_speed_max NaN (was: no limit)",
     lambda d: parametrize(LINE, qd_max=1.0, ee_speed_max=NAN), NonFiniteError,
     "ee_speed_max"),
    ("ee_speed_max text (was: numpy TypeError)",
     lambda d: parametrize(LINE, qd_max=1.0, ee_speed_max="fast"), InvalidInputError,
     r"ee_speed_max: .*'fast'"),
    ("friction text (was: truthy)",
     lambda d: parametrize(LINE, qd_max=1.0, friction="no"), InvalidInputError,
     r"friction: expected True or False, got 'no'"),
    ("grid of 10⁹ points (was: out of memory)",
     lambda d: parametrize_jerk(LINE, qd_max=1.0, qddd_max=1.0, grid=10**9), InvalidInputError,
     r"grid: expected 3 to 1000000 points, got 1000000000"),
    ("subpoints text (was: TypeError)",
     lambda d: parametrize(LINE, qd_max=1.0, grid=20, subpoints="a"), InvalidInputError,
     r"subpoints: expected an integer >= 1, got 'a'"),
    ("sd_start NaN (was: accepted)", lambda d: parametrize(LINE, qd_max=1.0, sd_start=NAN),
     NonFiniteError, "sd_start"),
    ("tol NaN (was: accepted)", lambda d: parametrize(LINE, qd_max=1.0, tol=NAN),
     NonFiniteError, "tol"),
    ("max_refine 1.5 (was: accepted)", lambda d: parametrize(LINE, qd_max=1.0, max_refine=1.5),
     InvalidInputError, r"max_refine: expected an integer >= 0"),
    ("timed trajectory samples text (was: TypeError)",
     lambda d: _timing().trajectory("many"), InvalidInputError,
     r"samples_per_interval: expected an integer >= 1, got 'many'"),
    ("timing result at text times (was: float() ValueError)",
     lambda d: _timing().joints("now"), InvalidInputError, r"t \(s\): .*'now'"),
    ("velocity limit curve at text (was: float() ValueError)",
     lambda d: _timing().velocity_limit_curve("all"), InvalidInputError, r"s: .*'all'"),
    ("timing check of 'many' points (was: numpy TypeError)",
     lambda d: _timing().check("many"), InvalidInputError, r"n_points: expected an integer"),
    ("path at text coordinates (was: float() ValueError)", lambda d: LINE.q("start"),
     InvalidInputError, r"s: .*'start'"),
    ("NLP cross-check options a string (was: AttributeError)",
     lambda d: time_optimal_nlp(LINE, qd_max=1.0, grid=20, solver_options="fast"),
     InvalidInputError, r"solver_options: expected a mapping"),
    ("spline waypoints text (was: float() ValueError)",
     lambda d: SplinePath.from_waypoints("abc"), InvalidInputError, r"waypoints: .*'abc'"),
    # ------------------------------------------------ Ruckig wrappers
    ("sample at NaN (was: segmentation fault)", lambda d: _motion().sample([0.5, NAN]),
     NonFiniteError, r"t \(s\): expected finite times, bad at indices \[1\]"),
    ("sample at inf", lambda d: _motion().sample(INF), NonFiniteError, r"t \(s\)"),
    ("sample on a 2-D grid (was: flattened)", lambda d: _motion().sample([[0.0, 1.0]]),
     DimensionError, r"t \(s\): expected a scalar or shape \(M,\), got \(1, 2\)"),
    ("sample at text", lambda d: _motion().sample("now"), InvalidInputError,
     r"t \(s\): .*'now'"),
    ("trajectory samples text (was: TypeError)", lambda d: _motion().trajectory("many"),
     InvalidInputError, r"n_samples: expected an integer >= 2, got 'many'"),
    ("trajectory samples 2.5 (was: truncated)", lambda d: _motion().trajectory(2.5),
     InvalidInputError, "n_samples"),
    ("trajectory of 10⁹ samples (was: out of memory)", lambda d: _motion().trajectory(10**9),
     InvalidInputError, r"n_samples: expected at most 1000000"),
    ("through_waypoints text (was: float() ValueError)",
     lambda d: through_waypoints("abc", qd_max=1.0, qdd_max=1.0, qddd_max=1.0),
     InvalidInputError, r"waypoints: .*'abc'"),
    # ------------------------------------------------ Trajectory.save / load
    ("save below a file (was: FileExistsError)", lambda d: _traj().save(_a_file(d) / "t.npz"),
     InvalidInputError, r"save: cannot write"),
    ("save with a NUL byte (was: zipfile ValueError)", lambda d: _traj().save(f"{d}/a\0b.npz"),
     InvalidInputError, r"save: cannot write"),
    ("save a name too long (was: OSError)", lambda d: _traj().save(d / ("x" * 300 + ".npz")),
     InvalidInputError, r"save: cannot write"),
    ("load a zip of an unknown version (was: NotImplementedError)",
     lambda d: Trajectory.load(_zip_field(d, 6, "<B", 210)), InvalidInputError,
     r"load: .*not a readable \.npz file"),
    ("load an unknown compression (was: NotImplementedError)",
     lambda d: Trajectory.load(_zip_field(d, 10, "<H", 99)), InvalidInputError,
     r"load: .*truncated or corrupt"),
    # ------------------------------------------------ BatchResult
    ("batch column of a list (was: unhashable)", lambda d: _batch().column(["a"]),
     InvalidInputError, r"column: expected a column name"),
    ("success rate at 150 % confidence (was: scipy ValueError)",
     lambda d: _batch().success_rate(1.5), InvalidInputError,
     r"confidence: expected a level in \(0, 1\), got 1.5"),
    ("success rate at text confidence (was: scipy TypeError)",
     lambda d: _batch().success_rate("high"), InvalidInputError, r"confidence: .*'high'"),
    ("to_csv of a number (was: pathlib TypeError)", lambda d: _batch().to_csv(3),
     InvalidInputError, r"path: expected a file path"),
    ("to_csv onto a folder (was: IsADirectoryError)", lambda d: _batch().to_csv(d),
     InvalidInputError, r"to_csv: cannot write"),
    # ------------------------------------------------ figures
    ("figure path a number (was: pathlib TypeError)",
     lambda d: plot_trajectory(_traj(), path=3), InvalidInputError,
     r"path: expected a file path .*got 3"),
    ("figure below a file (was: FileExistsError)",
     lambda d: plot_trajectory(_traj(), path=_a_file(d) / "f.png"), InvalidInputError,
     r"path: cannot write the figure"),
    ("timing figure of an unknown format (was: matplotlib ValueError)",
     lambda d: plot_limits(_timing(), d / "limits.xyz"), InvalidInputError,
     r"path: cannot write the figure .*limits\.xyz"),
    ("timing figure n_points text", lambda d: plot_limits(_timing(), n_points="many"),
     InvalidInputError, r"n_points: expected an integer >= 2"),
    ("phase plane of a string (was: AttributeError)", lambda d: plot_phase_plane("result"),
     InvalidInputError, r"result: expected an ocp.timing TimingResult, got str"),
    ("limits of a string (was: AttributeError)", lambda d: plot_limits("result"),
     InvalidInputError, "result: expected"),
    ("tracking of a timing result (was: AttributeError)",
     lambda d: plot_tracking(_timing()), InvalidInputError,
     r"report: expected an ocp.timing.tracking TrackingReport, got TimingResult"),
    ("envelope of a string (was: AttributeError)", lambda d: plot_envelope("runs"),
     InvalidInputError, r"result: expected an ocp.BatchResult, got str"),
    ("solve times of a list (was: AttributeError)", lambda d: plot_solve_times([1.0, 2.0]),
     InvalidInputError, r"result: expected an ocp.BatchResult, got list"),
]


@pytest.mark.parametrize("name, call, error, pattern", CASES, ids=[c[0] for c in CASES])
def test_hostile_input_gets_the_toolboxs_error(tmp_path: Path, name: str,
                                               call: Callable[[Path], Any],
                                               error: type[Exception], pattern: str) -> None:
    assert_toolbox_error(lambda: call(tmp_path), error, pattern)


def test_demo_out_on_a_file_is_an_error_exit(tmp_path: Path, capsys: Any) -> None:
    # the folder is made before any section runs: nothing is run, exit 1, the reason on stderr
    # (before: a FileExistsError traceback)
    assert cli_main(["demo", "--out", str(_a_file(tmp_path)), "--only", "ik"]) == 1
    captured = capsys.readouterr()
    assert "--out: cannot make the folder" in captured.err and "==" not in captured.out


def test_demo_only_without_a_section_is_a_usage_error(capsys: Any) -> None:
    # "--only" with no name used to run every section (minutes); now argparse's usage error
    with pytest.raises(SystemExit) as info:
        cli_main(["demo", "--only"])
    assert info.value.code == 2 and "--only" in capsys.readouterr().err


def test_sampling_still_clips_to_the_motion() -> None:
    # finite times outside [0, T] are clipped (documented), at rest at 0 and 1 rad. The 1 rad
    # rest-to-rest move under v, a, j <= 1 saturates neither v nor a: the time-optimal jerk is
    # bang-bang +j, -j, -j, +j for τ each, covering 2 j τ³ = d (peak a = j τ = 0.79, peak
    # v = j τ² = 0.63), so T = 4 τ = 4 (d / 2j)^(1/3) = 3.1748 s (closed form)
    m = _motion()
    q, qd, _, _ = m.sample([-1.0, 0.0, m.duration, m.duration + 5.0])
    assert m.duration == pytest.approx(4.0 * 0.5 ** (1.0 / 3.0), rel=1e-9)
    assert np.allclose(q[:, 0], [0.0, 0.0, 1.0, 1.0], atol=1e-12)
    assert np.allclose(qd[:, 0], 0.0, atol=1e-12)
