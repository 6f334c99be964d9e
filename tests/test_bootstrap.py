"""The block bootstrap of the rise fit: honest where the track's frames are correlated."""
import numpy as np
import pytest

from pipeline.analysis.bootstrap import bootstrap_rise, correlation_frames
from pipeline.analysis.rise import fit_rise

T = np.linspace(2.0, 9.5, 300)
N_TRUE, T0, A, SD = 0.8, 10.0, 100.0, 0.01


def track(rng, frames):
    """A power-law track with AR(1) noise in log f of correlation ``frames`` (0: white), relative sd SD."""
    rho = np.exp(-1.0 / frames) if frames else 0.0
    noise = np.empty(T.size)
    noise[0] = rng.normal() * SD
    for i in range(1, T.size):
        noise[i] = rho * noise[i - 1] + rng.normal() * SD * np.sqrt(1 - rho ** 2)
    return A * (T0 - T) ** -N_TRUE * np.exp(noise)


@pytest.mark.parametrize("frames", [0, 8])
def test_bootstrap_error_follows_the_fits_scatter_where_the_covariance_does_not(frames):
    """Over 20 tracks, the bootstrap's median n_err lies within 0.6-1.6 of the fitted n's scatter;
    with correlated frames the covariance's falls to a third of it and the bootstrap's does not."""
    rng = np.random.default_rng(frames)
    fitted, boot, cov = [], [], []
    for k in range(20):
        f = track(rng, frames)
        fit = fit_rise(T, f, hz_err=SD * f)
        result = bootstrap_rise(T, f, fit, hz_err=SD * f, resamples=60, seed=k)
        fitted.append(fit["n"])
        boot.append(result["n_err"])
        cov.append(fit["n_fit_err"])
    scatter = np.std(fitted, ddof=1)
    assert 0.6 < np.median(boot) / scatter < 1.6
    if frames:
        assert np.median(cov) / scatter < 0.5 and np.median(boot) > 1.5 * np.median(cov)
        assert result["block_frames"] >= 2 * result["correlation_frames"] >= 4


def test_correlation_frames_of_white_and_correlated_residuals():
    rng = np.random.default_rng(1)
    assert correlation_frames(rng.normal(size=2000)) == 1
    smooth = np.convolve(rng.normal(size=2000), np.ones(20) / 20, mode="same")
    assert 8 <= correlation_frames(smooth) <= 20
