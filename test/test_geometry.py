"""The shared line geometry (dh_kinematics.geometry) against hand-derived points."""

import numpy as np

from dh_kinematics.geometry import closest_parameters, meeting_point


def test_closest_points_of_two_skew_lines_by_hand():
    """The x axis through (-2, 0, 0) and the y direction through (0, 3, 1): the closest
    points are the origin (t1 = 2) and (0, 0, 1) (t2 = -3); a direction of length 2 halves
    t1; with unit directions the simplified form gives the same parameters.
    """
    p1, p2 = np.array([-2.0, 0.0, 0.0]), np.array([0.0, 3.0, 1.0])
    x, y = np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0])
    assert closest_parameters(p1, x, p2, y) == (2.0, -3.0)
    assert closest_parameters(p1, x, p2, y, unit=True) == (2.0, -3.0)
    assert closest_parameters(p1, 2 * x, p2, y) == (1.0, -3.0)
    np.testing.assert_array_equal(meeting_point(p1, x, p2, y), [0.0, 0.0, 0.5])


def test_unit_form_agrees_with_the_general_one_on_random_lines():
    rng = np.random.default_rng(7)
    for _ in range(200):
        p1, p2 = rng.normal(size=3), rng.normal(size=3)
        u1, u2 = rng.normal(size=3), rng.normal(size=3)
        u1, u2 = u1 / np.linalg.norm(u1), u2 / np.linalg.norm(u2)
        t1, t2 = closest_parameters(p1, u1, p2, u2, unit=True)
        # the connecting segment is normal to both lines
        w = p1 + t1 * u1 - (p2 + t2 * u2)
        assert abs(w @ u1) < 1e-9 and abs(w @ u2) < 1e-9
        np.testing.assert_allclose((t1, t2), closest_parameters(p1, u1, p2, u2), atol=1e-9)
