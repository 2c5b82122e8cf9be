"""URDF limits that mean "no limit": continuous joints, absent <limit>, lower = upper = 0,
velocity/effort 0 come through as ±inf, with one warning per robot naming every joint and
what was interpreted. Real limits are read as given (values written in the URDF strings
below, the outside reference)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest

from models.urdf import URDFError, URDFLimitWarning, load_urdf, parse_urdf

LINK = ('<link name="{0}"><inertial><mass value="1"/><origin xyz="0 0 0.1"/>'
        '<inertia ixx="0.01" ixy="0" ixz="0" iyy="0.01" iyz="0" izz="0.01"/></inertial></link>')


def _urdf(*joints: str) -> str:
    """A chain base -> l1 -> l2 -> ... with the given <joint> bodies (type and limit)."""
    links = "".join(LINK.format(f"l{i}") for i in range(len(joints) + 1))
    body = "".join(
        f'<joint name="j{i + 1}" {spec.split("|")[0]}><parent link="l{i}"/>'
        f'<child link="l{i + 1}"/><origin xyz="0 0 0.2"/><axis xyz="0 0 1"/>'
        f'{spec.split("|")[1] if "|" in spec else ""}</joint>'
        for i, spec in enumerate(joints))
    return f'<robot name="probe">{links}{body}</robot>'


FULL = '<limit lower="-1.5" upper="2.0" velocity="3.0" effort="40"/>'


def test_real_limits_read_as_given_without_warning() -> None:
    xml = _urdf(f'type="revolute"|{FULL}', 'type="prismatic"|<limit lower="0" upper="0.3" '
                'velocity="0.5" effort="100"/>')
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        tree = load_urdf(xml)
    np.testing.assert_array_equal(tree.q_min, [-1.5, 0.0])
    np.testing.assert_array_equal(tree.q_max, [2.0, 0.3])
    np.testing.assert_array_equal(tree.qd_max, [3.0, 0.5])
    np.testing.assert_array_equal(tree.tau_max, [40.0, 100.0])


def test_placeholders_become_unbounded_with_one_warning_naming_the_joints() -> None:
    xml = _urdf(
        'type="revolute"|<limit lower="0" upper="0" velocity="0" effort="0"/>',   # j1
        'type="continuous"|<limit velocity="2" effort="5"/>',                       # j2
        'type="revolute"',                                                          # j3
        f'type="revolute"|{FULL}',                                                  # j4
        'type="prismatic"|<limit velocity="1" effort="10"/>')                       # j5
    with pytest.warns(URDFLimitWarning) as record:
        tree = load_urdf(xml)
    assert len(record) == 1
    message = str(record[0].message)
    assert "4 joint(s)" in message
    for expected in ("j1: position (lower = upper = 0), velocity (0), effort (0)",
                     "j2: position (continuous joint)",
                     "j3: position (no <limit>), velocity (no <limit>), effort (no <limit>)",
                     "j5: position (no lower, upper)"):
        assert expected in message
    assert "j4" not in message
    inf = np.inf
    np.testing.assert_array_equal(tree.q_min, [-inf, -inf, -inf, -1.5, -inf])
    np.testing.assert_array_equal(tree.q_max, [inf, inf, inf, 2.0, inf])
    np.testing.assert_array_equal(tree.qd_max, [inf, 2.0, inf, 3.0, 1.0])
    np.testing.assert_array_equal(tree.tau_max, [inf, 5.0, inf, 40.0, 10.0])


def test_parsed_joints_record_what_was_interpreted() -> None:
    xml = _urdf('type="revolute"|<limit lower="0" upper="0" velocity="1.5" effort="0"/>',
                f'type="revolute"|{FULL}')
    with pytest.warns(URDFLimitWarning):
        robot = parse_urdf(xml)
    j1, j2 = robot.joints
    assert j1.unbounded == ("position (lower = upper = 0)", "effort (0)")
    assert (j1.lower, j1.upper, j1.velocity, j1.effort) == (-np.inf, np.inf, 1.5, np.inf)
    assert j2.unbounded == ()


def test_the_unbounded_model_has_free_bounds() -> None:
    xml = _urdf('type="continuous"', f'type="revolute"|{FULL}')
    with pytest.warns(URDFLimitWarning, match="j1: position"):
        model = load_urdf(xml).model()
    # x = (q, qd): the continuous joint free in q and qd, the revolute one at its limits
    np.testing.assert_array_equal(model.x_lb, [-np.inf, -1.5, -np.inf, -3.0])
    np.testing.assert_array_equal(model.x_ub, [np.inf, 2.0, np.inf, 3.0])


def test_inverted_limits_still_refused() -> None:
    xml = _urdf('type="revolute"|<limit lower="1" upper="-1" velocity="1" effort="1"/>')
    with pytest.raises(URDFError, match="lower 1.0 > upper -1.0"):
        parse_urdf(xml)
