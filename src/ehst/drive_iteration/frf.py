"""The frequency response of the table, drive to achieved acceleration, estimated from runs.

Per axis the H1 estimate H = S_da / S_dd (cross- over auto-spectrum: the Welch estimates of
:func:`~ehst.analysis.spectra.welch_spectra`, Hann window, half-overlapping segments, each
segment's mean removed), accumulated over every pass so far: each run adds its spectra, so
the estimate improves as the iteration goes on, and content of the achieved motion that does
not follow the drive (noise, the dead zone's harmonics, what does not repeat from pass to
pass) averages out of S_da and shows as a coherence below 1. The runs of an iteration are
equally long, so summing their spectra weights every segment alike.
"""

from __future__ import annotations

import numpy as np

from ..analysis.spectra import welch_spectra

#: s, Welch segment length: 0.25-Hz resolution, 9 half-overlapping segments in a 20-s run
SEGMENT_SECONDS = 4.0


class FrfEstimate:
    """Accumulated spectra of (drive, achieved) pairs of ``axes`` columns sampled every
    ``dt`` (s)."""

    def __init__(self, dt: float, axes: int, segment_seconds: float = SEGMENT_SECONDS):
        self.dt = float(dt)
        self.length = int(round(segment_seconds / dt))
        self.frequencies = np.fft.rfftfreq(self.length, dt)  # Hz
        shape = (self.frequencies.size, axes)
        self.cross = np.zeros(shape, complex)  # S_da
        self.drive_power = np.zeros(shape)  # S_dd
        self.achieved_power = np.zeros(shape)  # S_aa
        self.runs = 0

    def add(self, drive: np.ndarray, achieved: np.ndarray) -> None:
        """Add one run: ``drive`` and ``achieved`` are (samples, axes), m/s^2."""
        drive, achieved = np.asarray(drive, float), np.asarray(achieved, float)
        if drive.shape != achieved.shape or drive.shape[0] < self.length:
            raise ValueError(f"a run of {drive.shape[0]} samples is shorter than one segment "
                             f"({self.length}) or its drive and response differ in shape")
        for axis in range(drive.shape[1]):
            _, p_dd, p_aa, p_da = welch_spectra(drive[:, axis], achieved[:, axis],
                                                1.0 / self.dt, self.length)
            self.cross[:, axis] += p_da
            self.drive_power[:, axis] += p_dd
            self.achieved_power[:, axis] += p_aa
        self.runs += 1

    def response(self) -> np.ndarray:
        """H1 (frequencies, axes): achieved over drive, complex; 0 where the drive is silent."""
        power = self.drive_power
        safe = np.where(power > 0.0, power, 1.0)
        return np.where(power > 0.0, self.cross / safe, 0.0)

    def coherence(self) -> np.ndarray:
        """|S_da|^2 / (S_dd S_aa) (frequencies, axes), in [0, 1]; 0 where a signal is silent."""
        denominator = self.drive_power * self.achieved_power
        safe = np.where(denominator > 0.0, denominator, 1.0)
        return np.where(denominator > 0.0, np.abs(self.cross) ** 2 / safe, 0.0)
