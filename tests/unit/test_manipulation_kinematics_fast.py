"""The kinematic backend's fast rotation and cross product give numpy's results bit for bit (the Table I
numbers were measured before the speed-up and must not move)."""
import numpy as np

from robot.kinematics import cross, rotation


def _numpy_rotation(axis, angle):
    x, y, z = axis
    k = np.array([[0.0, -z, y], [z, 0.0, -x], [-y, x, 0.0]])
    angle = np.asarray(angle, dtype=np.float64)[..., None, None]
    return np.eye(3) + np.sin(angle) * k + (1.0 - np.cos(angle)) * (k @ k)


def test_rotation_is_bit_identical_to_rodrigues_in_numpy():
    rng = np.random.default_rng(0)
    axes = [a / np.linalg.norm(a) for a in rng.normal(size=(20, 3))] + [np.array([0.0, 0.0, 1.0])]
    for i in range(2000):
        axis = axes[i % len(axes)]
        angle = rng.uniform(-3, 3, size=5) if i % 3 == 0 else rng.uniform(-3, 3)
        assert np.array_equal(rotation(axis, angle), _numpy_rotation(axis, angle))
    r = rotation(axes[0], 0.7)
    assert np.allclose(r @ r.T, np.eye(3)) and np.allclose(r @ axes[0], axes[0])


def test_cross_is_bit_identical_to_numpy():
    rng = np.random.default_rng(1)
    for _ in range(200):
        a, b = rng.normal(size=3), rng.normal(size=(7, 3))
        assert np.array_equal(cross(a, b), np.cross(a, b))
        assert np.array_equal(cross(b, a), np.cross(b, a))
        assert np.array_equal(cross(a, b[0]), np.cross(a, b[0]))
