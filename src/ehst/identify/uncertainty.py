"""95 % intervals from the output-error fit's Jacobian, and what the data cannot separate.

The residuals of a simulation are coloured (within a window an error of the starting state
persists), so the white-noise covariance s^2 (J^T J)^-1 is too narrow. The covariance used
is the cluster-robust ("sandwich") one with each window a cluster:

    Cov = W/(W-1) (J^T J)^-1 (sum_w J_w^T r_w r_w^T J_w) (J^T J)^-1,

which holds for any correlation within a window and assumes only that windows are
independent (they are 0.1 s long and spread over the record). The residuals' integrated
autocorrelation time tau (samples) is reported beside it: white-noise intervals with an
effective sample count N / tau are the cruder alternative.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: correlation above which two parameters count as not separated
CORRELATION_LIMIT = 0.95
#: relative half-width of the 95 % interval above which an estimate counts as not identified
RELATIVE_HALF_WIDTH_LIMIT = 0.5
Z95 = 1.959964


@dataclass(frozen=True)
class Uncertainty:
    """Standard deviations (unit of each parameter), correlation matrix, condition number
    of the column-scaled Jacobian, and the autocorrelation time (samples) used."""

    names: tuple[str, ...]
    std: np.ndarray
    correlation: np.ndarray
    condition: float
    autocorrelation_samples: float

    def interval95(self, name: str, estimate: float) -> tuple[float, float]:
        """(low, high) of the 95 % interval of ``name`` around ``estimate``."""
        half = Z95 * float(self.std[self.names.index(name)])
        return estimate - half, estimate + half

    def correlated_pairs(self) -> list[tuple[str, str, float]]:
        """(a, b, correlation) of the pairs beyond CORRELATION_LIMIT."""
        n = len(self.names)
        return [(self.names[i], self.names[j], float(self.correlation[i, j]))
                for i in range(n) for j in range(i + 1, n)
                if abs(self.correlation[i, j]) > CORRELATION_LIMIT]


def autocorrelation_time(residuals: np.ndarray) -> float:
    """Integrated autocorrelation time (samples, >= 1) of residuals (windows, samples, ...)
    along the sample axis."""
    r = residuals - residuals.mean(axis=1, keepdims=True)
    n = r.shape[1]
    variance = float(np.mean(r * r))
    if variance == 0.0:
        return 1.0
    tau = 1.0
    for lag in range(1, n // 2):
        rho = float(np.mean(r[:, lag:] * r[:, :-lag])) / variance
        if rho <= 0.0:
            break
        tau += 2.0 * rho
    return tau


def uncertainty(names, jacobian: np.ndarray, residuals: np.ndarray) -> Uncertainty:
    """The :class:`Uncertainty` of a least-squares fit with Jacobian (m, p) in parameter
    units and residuals (windows, samples, ...) at the optimum."""
    m, p = jacobian.shape
    tau = autocorrelation_time(residuals)
    variance = float(np.sum(residuals**2)) / max(m - p, 1)
    norms = np.linalg.norm(jacobian, axis=0)
    norms = np.where(norms > 0, norms, 1.0)
    scaled = jacobian / norms
    singular = np.linalg.svd(scaled, compute_uv=False)
    condition = float(singular[0] / singular[-1]) if singular[-1] > 0 else float("inf")
    windows = residuals.shape[0]
    if windows > 1:
        per_window = scaled.reshape(windows, -1, p)
        r = residuals.reshape(windows, -1)
        scores = np.einsum("wmp,wm->wp", per_window, r)  # J_w^T r_w
        inverse = np.linalg.pinv(scaled.T @ scaled)
        meat = scores.T @ scores * windows / (windows - 1)
        cov = inverse @ meat @ inverse / np.outer(norms, norms)
    else:  # one window: white residuals with N / tau samples
        cov = np.linalg.pinv(scaled.T @ scaled) * variance * tau / np.outer(norms, norms)
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    with np.errstate(invalid="ignore", divide="ignore"):
        corr = np.nan_to_num(cov / np.outer(std, std))
    return Uncertainty(tuple(names), std, corr, condition, tau)
