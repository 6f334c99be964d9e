"""Dense LU factorization with partial pivoting, small and allocation-free, for the
Rosenbrock stages (n ~ 10: a LAPACK call per stage would cost more than the arithmetic)."""
import numpy as np

from .._numba_cache import kernel


@kernel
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


@kernel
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


@kernel
def factor_shifted(J, active, shift, W, piv):
    """Factor ``shift I - J`` on the states the rates depend on, for :func:`solve_shifted`.

    Parameters
    ----------
    J : ndarray, shape (n, m)
        Jacobian columns: ``J[i, c]`` = d f_i / d y_{active[c]}; every other column of the full
        Jacobian is zero (the rates do not depend on those states).
    active : ndarray of int64, shape (m,)
        The states the columns belong to.
    shift : float
        The diagonal shift (1 / (gamma h) for a Rosenbrock stage).
    W, piv : ndarray, shapes (m, m) and (m,)
        Receive the LU factors of ``shift I - J[active, :]``.

    Returns
    -------
    bool
        False if the block is singular to working precision.

    Notes
    -----
    With the states ordered active-first, ``shift I - J`` is block lower triangular,
    ``[[shift I - J_aa, 0], [-J_pa, shift I]]``, so only the m x m block needs an LU
    (m = 7 of the disk's 11 states: a third of the work of the full factorization).
    """
    m = active.shape[0]
    for a in range(m):
        for b in range(m):
            W[a, b] = -J[active[a], b]
        W[a, a] += shift
    return lu_factor(W, piv)


@kernel
def solve_shifted(W, piv, J, active, passive, shift, b, x_active):
    """Solve ``(shift I - J) x = b`` in place in ``b`` with the factors of :func:`factor_shifted`.

    ``passive`` (int64) lists the states outside ``active``; ``x_active`` (m,) is scratch.
    The active block is solved by LU; each passive state then follows from its own row,
    ``x_p = (b_p + J[p, :] . x_active) / shift``.
    """
    m = active.shape[0]
    for a in range(m):
        x_active[a] = b[active[a]]
    lu_solve(W, piv, x_active)
    for a in range(m):
        b[active[a]] = x_active[a]
    for q in range(passive.shape[0]):
        i = passive[q]
        acc = b[i]
        for a in range(m):
            acc += J[i, a] * x_active[a]
        b[i] = acc / shift
