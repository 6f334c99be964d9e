"""Audio renders of a run: free-plate modes, synthesis, WAV writing and the closed-loop checks.

* :mod:`.plate` -- free circular plate eigenvalues, mode shapes and frequencies;
* :mod:`.synthesis` -- band-limited resampling, modal synthesis, phase-continuous tones;
* :mod:`.wav` -- fades, -1 dBFS peak normalisation, atomic 24-bit / float WAV writes;
* :mod:`.check` -- pyin pitch check, spectral centroid, envelope rhythm of written files;
* :mod:`.renders` -- the physical, pitch and audification renders of a run;
* :mod:`.settings` -- the render settings (the scene's ``audio`` block).

The stage that uses them is :func:`pipeline.stages.render.run_render`.
"""
from .check import pitch_check, spectral_centroid, track_check
from ..physics.free_plate import PlateMode, free_plate_modes, plate_frequency_scale
from .synthesis import harmonic_tone, modal_synthesis, resonator, to_audio_rate
from .wav import PEAK, PEAK_DBFS, finish, read_mono, write_wav

__all__ = ["PEAK", "PEAK_DBFS", "PlateMode", "finish", "free_plate_modes", "harmonic_tone", "modal_synthesis",
           "pitch_check", "plate_frequency_scale", "read_mono", "resonator", "spectral_centroid", "to_audio_rate",
           "track_check", "write_wav"]
