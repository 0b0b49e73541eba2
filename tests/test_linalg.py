"""Closed-form small determinants and inverses agree with numpy's LU ones."""

import numpy as np
import pytest

from ndmesh.errors import NdmeshError
from ndmesh.linalg import det, inv


@pytest.mark.parametrize("d", [1, 2, 3, 4, 5])
def test_det_matches_numpy(d):
    A = np.random.default_rng(d).normal(size=(2000, d, d))
    bound = np.prod(np.linalg.norm(A, axis=2), axis=1)  # Hadamard: |det| <= this
    assert np.abs(det(A) - np.linalg.det(A)).max() <= 1e-13 * bound.max()


@pytest.mark.parametrize("d", [2, 3, 4, 5])
def test_inverse_matches_numpy(d):
    A = np.random.default_rng(10 + d).normal(size=(2000, d, d))
    A = A[np.linalg.cond(A) < 1e3]
    assert len(A) > 1000
    B = inv(A)
    scale = np.abs(np.linalg.inv(A)).max(axis=(1, 2))[:, None, None]
    assert (np.abs(B - np.linalg.inv(A)) <= 1e-11 * scale).all()
    assert np.abs(B @ A - np.eye(d)).max() < 1e-10


def test_known_values_and_batch_shapes():
    A = np.array([[2.0, 1.0, 0.0], [1.0, 3.0, 1.0], [0.0, 1.0, 4.0]])  # det = 18
    assert det(A) == pytest.approx(18.0)
    assert np.allclose(inv(A) @ A, np.eye(3))
    stacked = np.broadcast_to(A, (2, 5, 3, 3))
    assert det(stacked).shape == (2, 5) and inv(stacked).shape == (2, 5, 3, 3)
    swapped = A[[1, 0, 2]]  # one row swap flips the sign
    assert det(swapped) == pytest.approx(-18.0)
    perm = np.eye(4)[[1, 0, 3, 2]]  # two swaps: det = 1, its own inverse
    assert det(perm) == pytest.approx(1.0) and np.array_equal(inv(perm), perm)


def test_not_square_refused():
    with pytest.raises(NdmeshError, match="square"):
        det(np.zeros((4, 2, 3)))
    with pytest.raises(NdmeshError, match="square"):
        inv(np.zeros(3))
