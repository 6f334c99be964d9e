"""The chirp search: the finite-time path through a salience map, against its time-reversed control."""
import numpy as np
import pytest

from pipeline.analysis.chirp import CHIRP_RATIO, _search

STEPS = 120.0   # candidates per octave (10 cents)


def salience(rng, *, ridge, n=0.5, t0=9.0, a=200.0, start=1.0, stop=8.0):
    """A standardized salience map of white noise with a ridge of height ``ridge`` along
    f = a (t0 - t)^-n from ``start`` to ``stop`` s; candidates from 20 Hz."""
    t = np.arange(0.0, 9.5, 0.02)
    z = rng.standard_normal((800, t.size))
    on = (t >= start) & (t <= stop)
    index = np.round(STEPS * np.log2(a * (t0 - t[on]) ** -n / 20.0)).astype(int)
    z[index, np.flatnonzero(on)] += ridge
    return z, t


def test_the_search_finds_the_path_and_its_stretch():
    z, t = salience(np.random.default_rng(0), ridge=2.0)
    score, t0, n, shift, start, stop = _search(z, t, STEPS)
    assert t0 == pytest.approx(9.0, abs=0.1) and n == pytest.approx(0.5, abs=0.03)   # a guide for pass 2, not the fit
    assert 20.0 * 2 ** (shift / STEPS) * (9.0 - 4.0) ** 0.5 / (t0 - 4.0) ** n == pytest.approx(200.0, rel=0.01)  # f(4 s)
    assert t[start] == pytest.approx(1.0, abs=0.1) and 7.0 <= t[stop] <= 8.05   # its fast end is the hardest to hold
    control = _search(np.ascontiguousarray(z[:, ::-1]), t, STEPS)[0]
    assert score > CHIRP_RATIO * control


@pytest.mark.parametrize("seed", range(2))
def test_noise_alone_stays_below_the_ratio(seed):
    z, t = salience(np.random.default_rng(seed), ridge=0.0)
    score = _search(z, t, STEPS)[0]
    control = _search(np.ascontiguousarray(z[:, ::-1]), t, STEPS)[0]
    assert score < CHIRP_RATIO * control
