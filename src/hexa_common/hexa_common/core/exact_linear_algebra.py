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
from operator import mul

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


def _cholesky(matrix: Sequence[Sequence[float]]) -> list[list[float]]:
    """The lower Cholesky factor of a symmetric positive definite matrix; ValueError if it is not one."""
    size = len(matrix)
    factor = [[0.0] * size for _ in range(size)]
    for i in range(size):
        for j in range(i + 1):
            value = matrix[i][j] - sum(factor[i][k] * factor[j][k] for k in range(j))
            if i == j:
                if not value > 0.0:
                    raise ValueError('the matrix is not positive definite')
                factor[i][i] = math.sqrt(value)
            else:
                factor[i][j] = value / factor[j][j]
    return factor


def _cholesky_solve(factor: Sequence[Sequence[float]], rhs: Sequence[float],
                    columns: Sequence[Sequence[float]]) -> list[float]:
    """x of L Lᵀ x = rhs, L = factor; `columns` is Lᵀ by rows (L's columns), which the caller keeps with L.

    The sums are `sum(map(mul, ...))` over the same terms in the same order as a written-out loop
    (the same bits), at a third of a generator expression's cost: a controller solves this every period.
    """
    size = len(factor)
    y: list[float] = []
    for i, (row, value) in enumerate(zip(factor, rhs)):
        y.append((value - sum(map(mul, row, y))) / row[i])
    x = [0.0] * size
    for i in reversed(range(size)):
        x[i] = (y[i] - sum(map(mul, columns[i][i + 1:], x[i + 1:]))) / factor[i][i]
    return x


class BoxLeastSquares:
    """min ||M x - b||² over 0 <= x <= upper, for one full-column-rank M and many b: a primal active set.

    The Gram matrix MᵀM is formed once and each free set's Cholesky factor is kept, so a solve is
    a few small triangular solves; each starts from the last solution, which for a controller's
    consecutive periods is usually already the right active set (one iteration). The problem is
    strictly convex, so the answer is scipy's `lsq_linear` one up to round-off, in plain floats.
    """

    def __init__(self, rows: Sequence[Sequence[float]], upper: float) -> None:
        self._rows = [[float(v) for v in row] for row in rows]
        n = len(self._rows[0])
        self._n, self._upper = n, float(upper)
        self._gram = [[math.fsum(row[i] * row[j] for row in self._rows) for j in range(n)] for i in range(n)]
        _cholesky(self._gram)  # refuses a rank-deficient M now, not mid-flight
        self._columns = [[row[j] for row in self._rows] for j in range(n)]  # M by columns, for Mᵀ b
        # each free set's Cholesky factor L, and Lᵀ by rows
        self._factors: dict[tuple[int, ...], tuple[list[list[float]], list[list[float]]]] = {}
        self._last = [0.0] * n

    def solve(self, target: Sequence[float]) -> tuple[float, ...]:
        n, upper, gram = self._n, self._upper, self._gram
        # Mᵀ b. A zero b adds only ±0.0 to a sum that starts from int 0, which leaves it as it was: the terms
        # need not be skipped to give the same bits. `map` stops at b's end (the even-share rows aim at 0).
        c = [sum(map(mul, column, target)) for column in self._columns]
        x = list(self._last)
        # -1 at the lower bound, +1 at the upper one, 0 free
        status = [-1 if v <= 0.0 else (1 if v >= upper else 0) for v in x]
        for _ in range(8 * n + 8):  # every iteration fixes or frees one variable; a few suffice
            free = tuple([i for i in range(n) if not status[i]])
            bound = [j for j in range(n) if status[j]]
            if free:
                factors = self._factors.get(free)
                if factors is None:
                    factor = _cholesky([[gram[i][j] for j in free] for i in free])
                    factors = self._factors[free] = (factor, [list(column) for column in zip(*factor)])
                if bound:
                    rhs = [c[i] - sum(gram[i][j] * x[j] for j in bound) for i in free]
                else:  # c - 0, as the sum over no bound variable would give: the same bits
                    rhs = [c[i] for i in free]
                wanted = _cholesky_solve(factors[0], rhs, factors[1])
                step, blocking = 1.0, None
                for i, value in zip(free, wanted):
                    change = value - x[i]
                    if value < 0.0 and change < 0.0 and -x[i] / change < step:
                        step, blocking = -x[i] / change, (i, -1)
                    elif value > upper and change > 0.0 and (upper - x[i]) / change < step:
                        step, blocking = (upper - x[i]) / change, (i, 1)
                if blocking is None:
                    # A full step lands on the free set's minimum itself: the answer then depends only on
                    # the final active set, not on the path (x + (v - x) need not be v in floats).
                    for i, value in zip(free, wanted):
                        x[i] = value
                else:
                    for i, value in zip(free, wanted):
                        x[i] = x[i] + step * (value - x[i])
                    index, side = blocking
                    x[index], status[index] = (0.0 if side < 0 else upper), side
                    continue
            if not bound:  # nothing at a bound to release: the free set's minimum is the answer
                break
            released, worst = None, 1e-12 * max([1.0, *map(abs, c)])
            for i in bound:
                # At the lower bound the gradient must not point inwards (< 0), at the upper not outwards (> 0):
                # gradient * status > 0 is how much the objective falls per unit that x_i leaves its bound.
                # Only a bound variable's gradient is looked at, so only theirs is formed.
                falls = (sum(map(mul, gram[i], x)) - c[i]) * status[i]
                if falls > worst:
                    released, worst = i, falls
            if released is None:
                break
            status[released] = 0
        self._last = x
        return tuple(x)


def _solve_square(matrix: Sequence[Sequence[float]], rhs: Sequence[float]) -> list[float] | None:
    """x of matrix x = rhs by Gaussian elimination with partial pivoting; None when it is singular."""
    size = len(matrix)
    rows = [[*map(float, row), float(b)] for row, b in zip(matrix, rhs)]
    scale = max((abs(v) for row in rows for v in row[:size]), default=0.0)
    for column in range(size):
        pivot = max(range(column, size), key=lambda r: abs(rows[r][column]))
        if not abs(rows[pivot][column]) > 1e-12 * scale:
            return None
        rows[column], rows[pivot] = rows[pivot], rows[column]
        for r in range(column + 1, size):
            factor = rows[r][column] / rows[column][column]
            rows[r] = [a - factor * b for a, b in zip(rows[r], rows[column])]
    x = [0.0] * size
    for i in reversed(range(size)):
        x[i] = (rows[i][size] - sum(rows[i][k] * x[k] for k in range(i + 1, size))) / rows[i][i]
    return x


def box_linear_program_range(objective: Sequence[float], equalities: Sequence[Sequence[float]],
                             targets: Sequence[float], upper: float) -> tuple[float, float] | None:
    """The least and the most of objective · x over 0 <= x <= upper with equalities x = targets, or None
    when no such x exists.

    A linear objective over this bounded polytope is extreme at a vertex, where all but as many
    variables as there are equalities sit at a bound: every such choice is tried (for six rotors and
    three equalities, 160 small solves), which for the allocation's few rotors is exact and cheap.
    """
    from itertools import combinations, product

    n, m = len(objective), len(equalities)
    if n < m:
        return None  # fewer variables than equalities: taken as no solution (two rotors cannot hover level)
    tolerance = 1e-9 * max(1.0, upper)
    best: tuple[float, float] | None = None
    for basic in combinations(range(n), m):
        others = [j for j in range(n) if j not in basic]
        square = [[row[j] for j in basic] for row in equalities]
        for bounds in product((0.0, upper), repeat=len(others)):
            rhs = [t - sum(row[j] * b for j, b in zip(others, bounds)) for row, t in zip(equalities, targets)]
            solved = _solve_square(square, rhs)
            if solved is None or not all(-tolerance <= v <= upper + tolerance for v in solved):
                continue
            x = [0.0] * n
            for j, v in zip(basic, solved):
                x[j] = min(upper, max(0.0, v))
            for j, b in zip(others, bounds):
                x[j] = b
            if any(abs(sum(row[j] * x[j] for j in range(n)) - t) > tolerance * max(1.0, abs(t))
                   for row, t in zip(equalities, targets)):
                continue
            value = sum(c * v for c, v in zip(objective, x))
            best = (value, value) if best is None else (min(best[0], value), max(best[1], value))
    return best
