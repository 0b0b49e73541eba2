"""Batched determinants and inverses of small matrices.

For 2×2, 3×3 and 4×4 matrices the closed cofactor (adjugate) formulas,
vectorised over the batch, are several times faster than ``np.linalg.det``
and ``np.linalg.inv``, whose per-matrix LU overhead dominates at these sizes.
Other sizes use numpy.
"""

import numpy as np

from .errors import NdmeshError

__all__ = ["det", "inv", "inv_entrywise"]


def _entries(A):
    """``a[i][j]`` views ``(...)`` of the entries of ``A (..., d, d)``."""
    d = A.shape[-1]
    return [[A[..., i, j] for j in range(d)] for i in range(d)]


def _minors4(a):
    """2×2 minors of rows (0, 1) and of rows (2, 3) of a 4×4, columns in pair order."""
    pairs = ((0, 1), (0, 2), (0, 3), (1, 2), (1, 3), (2, 3))
    s = [a[0][i] * a[1][j] - a[0][j] * a[1][i] for i, j in pairs]
    c = [a[2][i] * a[3][j] - a[2][j] * a[3][i] for i, j in pairs]
    return s, c


def det(A):
    """Determinants ``(...)`` of the square matrices ``A (..., d, d)``.

    Examples
    --------
    >>> float(det(np.array([[2.0, 1.0], [1.0, 3.0]])))
    5.0
    """
    A = np.asarray(A, dtype=np.float64)
    d = A.shape[-1]
    if A.ndim < 2 or A.shape[-2] != d:
        raise NdmeshError(f"det needs square matrices (..., d, d), got shape {A.shape}")
    a = _entries(A)
    if d == 1:
        return a[0][0].copy()
    if d == 2:
        return a[0][0] * a[1][1] - a[0][1] * a[1][0]
    if d == 3:
        return (
            a[0][0] * (a[1][1] * a[2][2] - a[1][2] * a[2][1])
            - a[0][1] * (a[1][0] * a[2][2] - a[1][2] * a[2][0])
            + a[0][2] * (a[1][0] * a[2][1] - a[1][1] * a[2][0])
        )
    if d == 4:
        s, c = _minors4(a)
        return s[0] * c[5] - s[1] * c[4] + s[2] * c[3] + s[3] * c[2] - s[4] * c[1] + s[5] * c[0]
    return np.linalg.det(A)


def inv(A):
    """Inverses ``(..., d, d)`` of the non-singular matrices ``A (..., d, d)``.

    Singular matrices give inf or NaN entries (closed forms, d <= 4) or raise
    ``numpy.linalg.LinAlgError`` (larger d): callers mask them beforehand.

    Examples
    --------
    >>> inv(np.array([[2.0, 0.0], [0.0, 4.0]])).tolist() == [[0.5, 0.0], [0.0, 0.25]]
    True
    """
    A = np.asarray(A, dtype=np.float64)
    d = A.shape[-1]
    if A.ndim < 2 or A.shape[-2] != d:
        raise NdmeshError(f"inv needs square matrices (..., d, d), got shape {A.shape}")
    # The closed forms on contiguous (...) entries and back: 4×4 inverses of
    # 60k matrices 2.5 times faster than on the strided entries of A.
    T = np.ascontiguousarray(np.moveaxis(A, (-2, -1), (0, 1)))
    return np.ascontiguousarray(np.moveaxis(inv_entrywise(T), (0, 1), (-2, -1)))


def inv_entrywise(T):
    """Inverses of the matrices whose entry ``(i, j)`` is the array ``T[i, j] (...)``.

    ``T (d, d, ...)``, best with contiguous ``T[i, j]``; returns the inverses
    in the same layout. As :func:`inv`, without the copies when the caller
    holds its matrices entry by entry (one row per entry over all cells).
    """
    d = T.shape[0]
    if not 2 <= d <= 4:
        return np.moveaxis(np.linalg.inv(np.moveaxis(T, (0, 1), (-2, -1))), (-2, -1), (0, 1))
    a = [[T[i, j] for j in range(d)] for i in range(d)]
    if d == 2:
        adj = [[a[1][1], -a[0][1]], [-a[1][0], a[0][0]]]
        r = 1.0 / (a[0][0] * a[1][1] - a[0][1] * a[1][0])
    elif d == 3:
        # Cofactors C[i][j]; the inverse is C^T / det.
        C = [
            [
                a[(i + 1) % 3][(j + 1) % 3] * a[(i + 2) % 3][(j + 2) % 3]
                - a[(i + 1) % 3][(j + 2) % 3] * a[(i + 2) % 3][(j + 1) % 3]
                for j in range(3)
            ]
            for i in range(3)
        ]
        r = 1.0 / (a[0][0] * C[0][0] + a[0][1] * C[0][1] + a[0][2] * C[0][2])
        adj = [[C[j][i] for j in range(3)] for i in range(3)]
    else:
        s, c = _minors4(a)
        r = 1.0 / (s[0] * c[5] - s[1] * c[4] + s[2] * c[3] + s[3] * c[2] - s[4] * c[1] + s[5] * c[0])
        adj = [
            [
                a[1][1] * c[5] - a[1][2] * c[4] + a[1][3] * c[3],
                -a[0][1] * c[5] + a[0][2] * c[4] - a[0][3] * c[3],
                a[3][1] * s[5] - a[3][2] * s[4] + a[3][3] * s[3],
                -a[2][1] * s[5] + a[2][2] * s[4] - a[2][3] * s[3],
            ],
            [
                -a[1][0] * c[5] + a[1][2] * c[2] - a[1][3] * c[1],
                a[0][0] * c[5] - a[0][2] * c[2] + a[0][3] * c[1],
                -a[3][0] * s[5] + a[3][2] * s[2] - a[3][3] * s[1],
                a[2][0] * s[5] - a[2][2] * s[2] + a[2][3] * s[1],
            ],
            [
                a[1][0] * c[4] - a[1][1] * c[2] + a[1][3] * c[0],
                -a[0][0] * c[4] + a[0][1] * c[2] - a[0][3] * c[0],
                a[3][0] * s[4] - a[3][1] * s[2] + a[3][3] * s[0],
                -a[2][0] * s[4] + a[2][1] * s[2] - a[2][3] * s[0],
            ],
            [
                -a[1][0] * c[3] + a[1][1] * c[1] - a[1][2] * c[0],
                a[0][0] * c[3] - a[0][1] * c[1] + a[0][2] * c[0],
                -a[3][0] * s[3] + a[3][1] * s[1] - a[3][2] * s[0],
                a[2][0] * s[3] - a[2][1] * s[1] + a[2][2] * s[0],
            ],
        ]
    out = np.empty(T.shape)
    for i in range(d):
        for j in range(d):
            np.multiply(adj[i][j], r, out=out[i, j, ...])
    return out
