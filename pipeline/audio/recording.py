"""Reading a recording: any file soundfile reads, mixed to mono and brought to an analysis rate,
in blocks (memory bounded by the analysis-rate signal, not by the file).

The checks that make a file unusable raise :class:`pipeline.schema.errors.SceneError` with the
field ``AUDIO`` (one line, the fix named): not a sound file, empty, shorter than the analysis
needs, silent, or clipped beyond use.
"""
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import soundfile as sf
from scipy import signal

from ..schema.errors import SceneError

#: Frames read per block.
BLOCK_FRAMES = 1 << 16
#: Below this peak (full scale 1) a file is silent: -120 dBFS, under the dither of 24-bit audio.
SILENT_PEAK = 1e-6
#: A sample is clipped where it sits at the file's peak magnitude (within 0.1 %) and equals its
#: predecessor (a flat top); beyond this share of clipped samples the file is beyond use.
CLIPPED_SHARE = 0.05
#: The anti-aliasing filter's edge, as a share of the analysis rate's Nyquist frequency.
ALIAS_EDGE = 0.8
#: The envelope's octave bands reach up to this share of the file's Nyquist frequency; each
#: band's power is divided by its own running mean over this time constant, s (an automatic gain:
#: a loud rumble or hiss band weighs no more than the band the disk's rattle rings in).
ENVELOPE_TOP, ENVELOPE_ADAPT_S = 0.9, 1.0


@dataclass(frozen=True)
class Recording:
    """A recording at its analysis rate.

    Attributes
    ----------
    x : ndarray, shape (n,)
        Mono signal (mean of the channels), full scale 1, sampled at ``sr``.
    sr : float
        Analysis rate, Hz (the file's rate divided by ``decimation``).
    file_sr : int
        The file's sample rate, Hz.
    channels, frames : int
        The file's channels and frames.
    subtype : str
        soundfile's name of the file's sample format (``PCM_16``, ``FLOAT``, ...).
    decimation : int
    envelope : ndarray, shape (n,)
        The modulation of the file's power (:class:`Envelope`) at ``sr``, mean zero: where the
        disk's sound is a rattle (impacts at the rate the pitch is heard at, ringing far above
        it, or noise the motion modulates), its spectrum holds lines at that rate that the
        signal's own spectrum does not. Zeros where no octave band fits.
    peak : float
        Largest magnitude of the mono mix, full scale 1.
    clipped_share : float
        Share of the mix's samples on a flat top at its peak.
    """

    x: np.ndarray
    sr: float
    file_sr: int
    channels: int
    frames: int
    subtype: str
    decimation: int
    envelope: np.ndarray
    peak: float
    clipped_share: float

    @property
    def duration_s(self):
        return self.frames / self.file_sr


class Envelope:
    """The modulation of a signal's power, block by block: the sum over octave bands from
    ``from_hz`` to :data:`ENVELOPE_TOP` of Nyquist of each band's power over its running mean
    (:data:`ENVELOPE_ADAPT_S`), low-passed by ``sos`` (the signal's anti-aliasing filter, to be
    decimated with it). Its filters' states carry from block to block, so memory is one block's."""

    def __init__(self, sr, *, from_hz, sos):
        edges = from_hz * 2.0 ** np.arange(0, 32)
        edges = edges[edges <= ENVELOPE_TOP * 0.5 * sr]
        self.bands = [signal.butter(4, [lo, hi], btype="band", fs=sr, output="sos") for lo, hi in zip(edges[:-1], edges[1:])]
        self.sos = sos if sos is not None else signal.butter(8, ALIAS_EDGE, output="sos")
        self.alpha = 1.0 - np.exp(-1.0 / (ENVELOPE_ADAPT_S * sr))
        self.states = None

    def __call__(self, block):
        """The envelope of the next block (its samples at the file's rate)."""
        if not self.bands:
            return np.zeros(block.size)
        if self.states is None:
            self.states = [[signal.sosfilt_zi(band) * 0.0, signal.sosfilt_zi(self.sos) * 0.0, None]
                           for band in self.bands]
        total = np.zeros(block.size)
        for band, state in zip(self.bands, self.states):
            power, state[0] = signal.sosfilt(band, block, zi=state[0])
            power *= power
            if state[2] is None:  # the running mean starts at the first block's mean
                state[2] = np.array([(1.0 - self.alpha) * max(float(power.mean()), 1e-30)])
            mean, state[2] = signal.lfilter([self.alpha], [1.0, self.alpha - 1.0], power, zi=state[2])
            low, state[1] = signal.sosfilt(self.sos, power / np.maximum(mean, 1e-30), zi=state[1])
            total += low
        return total


def read_recording(path, *, top_hz, min_duration_s, envelope_from_hz):
    """Read ``path`` as mono at the lowest integer fraction of its rate that holds ``top_hz``.

    Parameters
    ----------
    path : str or Path
        A file soundfile reads (WAV, FLAC, OGG, AIFF, ...; any channels, rate and sample format).
    top_hz : float, keyword-only
        Highest frequency the analysis reads, Hz; the analysis rate stays above 2.5 x ``top_hz``
        (an 8th-order Butterworth at 0.8 of the new Nyquist frequency, run block by block,
        removes what would alias).
    min_duration_s : float, keyword-only
        Shortest file the analysis can use, s.
    envelope_from_hz : float, keyword-only
        The lowest band edge of the envelope (:class:`Envelope`), Hz.

    Returns
    -------
    Recording

    Raises
    ------
    SceneError
        ``AUDIO``: missing, not a sound file, empty, shorter than ``min_duration_s``, silent, or
        clipped on more than :data:`CLIPPED_SHARE` of its samples.
    """
    path = Path(path)
    if not path.is_file():
        raise SceneError("AUDIO", f"{path} does not exist or is not a file", "pass the path of a recording")
    try:
        info = sf.info(str(path))
    except (sf.LibsndfileError, RuntimeError, TypeError) as exc:
        raise SceneError("AUDIO", f"{path} is not a sound file soundfile reads ({' '.join(str(exc).split())})",
                         "pass a WAV, FLAC, OGG or AIFF file") from None
    if info.frames <= 0 or info.samplerate <= 0:
        raise SceneError("AUDIO", f"{path} holds no samples", "pass a recording of the spinning disk")
    if info.frames / info.samplerate < min_duration_s:
        raise SceneError("AUDIO", f"{path} lasts {info.frames / info.samplerate:.3g} s, shorter than the "
                         f"{min_duration_s:.3g} s the analysis needs (a few periods of --fmin)",
                         "pass a longer recording, or raise --fmin")
    factor = max(1, int(info.samplerate // (2.5 * top_hz)))
    sos = signal.butter(8, ALIAS_EDGE / factor, output="sos") if factor > 1 else None
    state = signal.sosfilt_zi(sos) * 0.0 if sos is not None else None
    envelope = Envelope(info.samplerate, from_hz=envelope_from_hz, sos=sos)
    pieces, modulation, peak, clipped, previous, offset = [], [], 0.0, 0, np.nan, 0
    for block in sf.blocks(str(path), blocksize=BLOCK_FRAMES, dtype="float64", always_2d=True):
        mono = block.mean(axis=1)
        if not np.all(np.isfinite(mono)):
            raise SceneError("AUDIO", f"{path} has NaN or infinite samples", "pass an intact recording")
        magnitude = np.abs(mono)
        block_peak = float(magnitude.max(initial=0.0))
        if block_peak > peak:  # a new peak: the flat tops counted so far were below it
            peak, clipped = block_peak, 0
        flat = np.diff(mono, prepend=previous) == 0.0
        clipped += int(np.count_nonzero(flat & (magnitude >= 0.999 * peak)))
        previous = mono[-1]
        first = (-offset) % factor
        modulation.append(envelope(mono)[first::factor])
        if sos is not None:
            mono, state = signal.sosfilt(sos, mono, zi=state)
        pieces.append(mono[first::factor])
        offset += mono.size
    x = np.concatenate(pieces) if pieces else np.zeros(0)
    modulation = np.concatenate(modulation) if modulation else np.zeros(0)
    if not peak > SILENT_PEAK:
        raise SceneError("AUDIO", f"{path} is silent (peak {peak:.3g} of full scale)",
                         "pass a recording in which the disk is heard")
    share = clipped / max(info.frames, 1)
    if share > CLIPPED_SHARE:
        raise SceneError("AUDIO", f"{path} is clipped on {100 * share:.1f} % of its samples (flat tops at its peak), "
                         f"beyond the {100 * CLIPPED_SHARE:g} % the pitch track tolerates",
                         "record again at a lower input gain")
    return Recording(x=x, sr=info.samplerate / factor, file_sr=int(info.samplerate), channels=int(info.channels),
                     frames=int(info.frames), subtype=str(info.subtype), decimation=factor,
                     envelope=modulation - modulation.mean() if modulation.size else modulation, peak=peak,
                     clipped_share=share)
