"""Dense LU factorization with partial pivoting, small and allocation-free, for the
Rosenbrock stages (n ~ 10: a LAPACK call per stage would cost more than the arithmetic)."""
import numba
import numpy as np


@numba.njit(cache=True)
def lu_factor(W, piv):
    """Factor ``W`` (n, n) in place as P W = L U; ``piv`` (n,) receives the row swaps.

    Returns
    -------
    bool
        False if a pivot is zero or not finite (``W`` is singular to working precision).
    """
    n = W.shape[0]
    for k in range(n):
        p = k
        big = abs(W[k, k])
        for i in range(k + 1, n):
            if abs(W[i, k]) > big:
                big = abs(W[i, k])
                p = i
        if not (big > 0.0 and np.isfinite(big)):
            return False
        piv[k] = p
        if p != k:
            for j in range(n):
                W[k, j], W[p, j] = W[p, j], W[k, j]
        inv = 1.0 / W[k, k]
        for i in range(k + 1, n):
            W[i, k] *= inv
            m = W[i, k]
            if m != 0.0:
                for j in range(k + 1, n):
                    W[i, j] -= m * W[k, j]
    return True


@numba.njit(cache=True)
def lu_solve(W, piv, b):
    """Solve ``W x = b`` in place in ``b`` with the factors of :func:`lu_factor`."""
    n = W.shape[0]
    for k in range(n):
        p = piv[k]
        if p != k:
            b[k], b[p] = b[p], b[k]
    for i in range(n):
        acc = b[i]
        for j in range(i):
            acc -= W[i, j] * b[j]
        b[i] = acc
    for i in range(n - 1, -1, -1):
        acc = b[i]
        for j in range(i + 1, n):
            acc -= W[i, j] * b[j]
        b[i] = acc / W[i, i]
