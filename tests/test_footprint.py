"""``ocp.footprint.Footprint``: the discs cover the rectangle (sampled points), numbers and
CasADi symbols agree, distances are plain Euclidean geometry, bad input is refused."""

import casadi as ca
import numpy as np
import pytest

from ocp.errors import DimensionError, InvalidInputError
from ocp.footprint import Footprint


def test_discs_cover_the_rectangle():
    body = Footprint(rear=0.10, front=0.45, width=0.30)
    # three cells of 0.18333 m x 0.30 m: radius = half their diagonal
    assert body.radius == pytest.approx(np.hypot(0.55 / 6, 0.15), rel=1e-15)
    np.testing.assert_allclose(body.offsets, [-0.1 + 0.55 / 6, 0.175, 0.45 - 0.55 / 6])
    rng = np.random.default_rng(0)
    pose = (1.0, -0.5, 0.7)
    c, s = np.cos(pose[2]), np.sin(pose[2])
    centres = np.array(body.discs(*pose))
    for _ in range(2000):   # every point of the rectangle lies in some covering disc
        a, b = rng.uniform(-0.10, 0.45), rng.uniform(-0.15, 0.15)
        p = np.array(pose[:2]) + a * np.array([c, s]) + b * np.array([-s, c])
        assert np.min(np.linalg.norm(centres - p, axis=1)) <= body.radius + 1e-12
    outline = body.outline(*pose)
    assert outline.shape == (5, 2)
    np.testing.assert_allclose(outline[0], outline[-1])
    np.testing.assert_allclose(np.linalg.norm(outline[1] - outline[0]), 0.55)   # the length


def test_clearances_numbers_and_symbols_agree():
    body = Footprint(rear=0.5, front=1.5, width=1.0, n=4)
    obstacles = np.array([[3.0, 1.0], [-2.0, 0.5]])
    value = body.clearances(0.2, 0.1, 0.3, obstacles, 0.2)
    x = ca.SX.sym("x", 3)
    fn = ca.Function("g", [x], [body.clearances(x[0], x[1], x[2], obstacles, 0.2)])
    np.testing.assert_allclose(np.array(fn([0.2, 0.1, 0.3])).ravel(), value, rtol=1e-14)
    # disc-major order: disc i against every obstacle, distance minus both radii
    centres = np.array(body.discs(0.2, 0.1, 0.3))
    expected = [np.hypot(*(cd - ob)) - body.radius - 0.2 for cd in centres for ob in obstacles]
    np.testing.assert_allclose(value, expected, rtol=1e-14)


def test_bad_input_is_refused():
    with pytest.raises(InvalidInputError, match="width"):
        Footprint(rear=0.1, front=0.4, width=0.0)
    with pytest.raises(InvalidInputError, match="discs"):
        Footprint(rear=0.1, front=0.4, width=0.3, n=0)
    body = Footprint(rear=0.1, front=0.4, width=0.3)
    with pytest.raises(DimensionError, match="obstacles"):
        body.clearances(0.0, 0.0, 0.0, [1.0, 2.0, 3.0], 0.1)
    with pytest.raises(InvalidInputError, match="obstacle_radius"):
        body.clearances(0.0, 0.0, 0.0, [[1.0, 2.0]], -0.1)
