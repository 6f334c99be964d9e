"""Contact diagnostics: friction against normal force, slip onset, lift-off.

Rolling needs the friction force ``F_t = |(Fx, Fy)|``; a contact with friction
coefficient mu can give at most ``mu Fz``. Rolling is therefore consistent only
while ``F_t <= mu Fz``, and the contact only while ``Fz > 0``.
"""
import numpy as np


def friction_ratio(fx, fy, fz):
    """|F_t| / Fz, NaN where Fz <= 0.

    Parameters
    ----------
    fx, fy, fz : ndarray, shape (n,)
        Reaction force on the disk at the contact point, N.

    Returns
    -------
    ndarray, shape (n,)
        Friction coefficient rolling needs at each sample (dimensionless).
    """
    ft = np.hypot(fx, fy)
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(fz > 0, ft / np.where(fz > 0, fz, 1.0), np.nan)


def first_time(t, mask):
    """First ``t`` where ``mask`` holds, or None."""
    hits = np.flatnonzero(mask)
    return float(t[hits[0]]) if hits.size else None


def contact_diagnostics(t, fx, fy, fz, *, mu=(0.2, 0.3, 0.5)):
    """Slip onset for each friction coefficient, lift-off, and the smallest normal force.

    Parameters
    ----------
    t : ndarray, shape (n,)
        Sample times, s.
    fx, fy, fz : ndarray, shape (n,)
        Reaction force on the disk, N.
    mu : sequence of float, keyword-only
        Friction coefficients to test.

    Returns
    -------
    dict
        ``slip_onset_s``: {str(mu): first time rolling needs more friction than mu allows
        (|F_t| > mu Fz, or Fz <= 0), s, or None}; ``liftoff_s``: first time Fz <= 0 or
        None; ``min_normal_N`` and ``min_normal_t``: the smallest Fz (N) and when (s);
        ``max_friction_ratio``: largest |F_t|/Fz over the samples with Fz > 0.
    """
    t, fx, fy, fz = (np.asarray(a, dtype=float) for a in (t, fx, fy, fz))
    if t.size == 0:
        raise ValueError("t: empty trajectory; simulate a scene with t_end > 0 first")
    ft = np.hypot(fx, fy)
    lost = fz <= 0
    i_min = int(np.argmin(fz))
    ratio = friction_ratio(fx, fy, fz)
    return {
        "slip_onset_s": {f"{m:g}": first_time(t, lost | (ft > m * fz)) for m in mu},
        "liftoff_s": first_time(t, lost),
        "min_normal_N": float(fz[i_min]),
        "min_normal_t": float(t[i_min]),
        "max_friction_ratio": float(np.nanmax(ratio)) if np.any(np.isfinite(ratio)) else None,
    }

