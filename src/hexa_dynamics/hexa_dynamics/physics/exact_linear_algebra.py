"""Small dense linear algebra in plain Python floats, the same bits on every x86-64 CPU.

numpy hands matrix products, `pinv` and `solve` to OpenBLAS and LAPACK, whose kernels are
chosen at run time for the CPU (Haswell, Zen, SkylakeX, ...) and round differently: the
allocation's pseudo-inverse came out a few ulps apart between machines, enough to flip the
sign of a torque that should be zero (issue #25). The matrices the suite inverts are tiny
(4 x 6), so they are done here instead, with correctly rounded sums (`math.fsum`) and only
IEEE operations, which every CPU rounds alike. No numpy here.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

Matrix = tuple[tuple[float, ...], ...]


def _dot(a: Sequence[float], b: Sequence[float]) -> float:
    return math.fsum(x * y for x, y in zip(a, b))


def pseudo_inverse(rows: Sequence[Sequence[float]]) -> Matrix:
    """The Moore-Penrose pseudo-inverse (n x m) of a full-row-rank m x n matrix (m <= n), given by rows.

    A = L Q with Q's rows orthonormal (Gram-Schmidt, twice: the second pass restores the
    orthogonality the first loses to round-off) and L lower triangular; then A⁺ = Qᵀ L⁻¹.
    Raises ValueError when the rows are (numerically) dependent.
    """
    matrix = [[float(v) for v in row] for row in rows]
    if not matrix or any(len(row) != len(matrix[0]) for row in matrix) or len(matrix) > len(matrix[0]):
        raise ValueError('pseudo_inverse takes an m x n matrix with m <= n, given by rows of equal length')
    m = len(matrix)
    basis: list[list[float]] = []
    lower = [[0.0] * m for _ in range(m)]
    for i, row in enumerate(matrix):
        vector = list(row)
        for _ in range(2):
            for j, q in enumerate(basis):
                projection = _dot(vector, q)
                lower[i][j] += projection
                vector = [v - projection * qv for v, qv in zip(vector, q)]
        norm = math.sqrt(_dot(vector, vector))
        scale = math.sqrt(_dot(row, row))
        if not norm > 1e-12 * scale:
            raise ValueError(f'pseudo_inverse: row {i} depends on the rows before it; the matrix is not full rank')
        lower[i][i] = norm
        basis.append([v / norm for v in vector])
    # L⁻¹ by forward substitution, one column of the identity at a time.
    inverse = [[0.0] * m for _ in range(m)]
    for column in range(m):
        for i in range(m):
            known = math.fsum(lower[i][k] * inverse[k][column] for k in range(i))
            inverse[i][column] = ((1.0 if i == column else 0.0) - known) / lower[i][i]
    n = len(matrix[0])
    return tuple(tuple(math.fsum(basis[k][r] * inverse[k][c] for k in range(m)) for c in range(m))
                 for r in range(n))
