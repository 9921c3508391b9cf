"""Loop-delay compensation shared by every controller: a discrete state predictor.

A command computed from the measurement sampled at t_n acts on the valves only from
t_{n+d} on, d = the loop's round-trip delay in steps. The commands acting in between are
the controller's own last d outputs. Per DOF in paper units (:mod:`nominal`), with the
nominal model (Eq. 13) and the spool current i following the command u through a
second-order lag (omega, xi) (the valve, or what is left of it after the valve-lag inverse):

    z = [q, q', q'', i, i'] (30,),   z' = A_c z + B_c u + E_c w,
    q''' = -a2 q' - a3 q'' + g0 i + w,      (w = -rho of Eq. 13, m/s^3)
    i'' = omega^2 (u - i) - 2 xi omega i'.

Held over each step h (zero-order hold) this is exactly z_{k+1} = A z_k + B u_k + E w with
A = exp(A_c h), B = int_0^h exp(A_c s) ds B_c, E likewise for E_c, so

    z_hat(n + d) = A^d z(n) + sum_{i=1..d} A^(i-1) (B u(n-i) + E w)          (predictor)

with z(n) = [measured q, q', q''; spool state]. The spool state is not measured: it is
propagated from the command history alone (the lag is linear, stable and driven by known
commands). w is estimated from the mean one-step misprediction of the measured
acceleration over ``BIAS_TIME`` (gravity, leakage: a slowly varying rho; a friction
reversal, ~1 ms, is not followed). The law is then evaluated on z_hat(n + d) and on the
reference at the time the command acts, Taylor-extrapolated from the reference's
pose..jerk over ``max(0, d - measurement_delay_steps)`` steps.

Online identification (a bank of predictors, one per candidate delay c = 0..MAX_DELAY):
each predicts the measured acceleration one step ahead, y(n) = A [y(n-1); i_c(n-1)] +
B u(n-1-c); the variance of its misprediction about its mean (the mean is rho's, which no
delay explains) is averaged with the forgetting time ``IDENTIFY_TIME``. The delay in use
switches to the best candidate only when its score is below ``SWITCH_RATIO`` times that of
the delay in use and that score is above ``SCORE_FLOOR`` (a loop that tracks is left
alone), for ``DWELL_TIME`` without a break (a friction reversal or a start transient can
favour a wrong candidate for a few ms), and ``WARM_UP`` forgetting times after the start.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
from scipy.linalg import expm

from ..physics.jit import kernel
from .nominal import NominalModel
from .validation import ControlParameterError

MAX_DELAY = 8  # steps: the largest loop delay compensated (and candidate identified)
IDENTIFY_TIME = 0.0025  # s, forgetting time of the identification scores
BIAS_TIME = 0.02  # s, averaging time of the mean one-step misprediction (w's estimate)
SWITCH_RATIO = 0.1  # a candidate must score below this times the delay in use to switch
SCORE_FLOOR = 0.1  # (m/s^2)^2: no switch while the delay in use predicts better than this
WARM_UP = 2.0  # forgetting times before the first switch
DWELL_TIME = 0.0025  # s, a candidate must meet the switching test this long without a break

_N = MAX_DELAY + 1
# state layout (flat float array)
_U = slice(0, 6 * _N)  # command history u(n-1), u(n-2), ..., u(n-1-MAX_DELAY)
_V = slice(_U.stop, _U.stop + 12 * _N)  # spool state [i, i'] of each candidate delay
_Y = slice(_V.stop, _V.stop + 18)  # previous measurement [q, q', q''] (paper units)
_SCORE = slice(_Y.stop, _Y.stop + _N)  # identification score of each candidate
_MEAN = slice(_SCORE.stop, _SCORE.stop + 6 * _N)  # mean acc misprediction per candidate
_EST = _MEAN.stop  # delay in use (steps)
_COUNT = _EST + 1  # number of measurements recorded (capped)
_PENDING = _COUNT + 1  # candidate that has met the switching test, and for how many steps
STATE_SIZE = _PENDING + 2


def check_steps(name: str, value, high: int = MAX_DELAY) -> int:
    """``value`` as an int if it is an integer in [0, high], else ControlParameterError."""
    ok = not isinstance(value, bool) and isinstance(value, (int, float, np.integer))
    if not ok or not math.isfinite(value) or value != int(value) or not 0 <= value <= high:
        raise ControlParameterError(f"parameter '{name}' = {value!r} is out of range: expected "
                                    f"an integer in [0, {high}] steps")
    return int(value)


@dataclass(frozen=True)
class DelaySettings:
    """What the controller knows of its loop's delay (steps of the controller's sample time).

    ``loop_delay_steps``: the round trip from the sampling of a measurement to the step whose
    valve current it changes. ``measurement_delay_steps``: how much older than the reference
    input the measurement is (the reference is extrapolated over the difference).
    ``identify``: switch to the delay the bank of predictors identifies.
    """

    loop_delay_steps: int = 0
    measurement_delay_steps: int = 0
    identify: bool = True

    def __post_init__(self) -> None:
        check_steps("loop_delay_steps", self.loop_delay_steps)
        check_steps("measurement_delay_steps", self.measurement_delay_steps)


def continuous_model(model: NominalModel, omega: float, xi: float) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """(A_c (30, 30), B_c (30, 6), E_c (30, 6)) of z = [q, q', q'', i, i'] (paper units,
    A): the nominal model, the spool lag (omega rad/s, xi) and a jerk input w on q'''."""
    if not (omega > 0.0 and xi > 0.0 and math.isfinite(omega) and math.isfinite(xi)):
        raise ControlParameterError(f"spool lag: expected omega > 0 and xi > 0, got "
                                    f"{omega!r}, {xi!r}")
    a_c = np.zeros((30, 30))
    eye = np.eye(6)
    a_c[0:6, 6:12] = eye
    a_c[6:12, 12:18] = eye
    a_c[12:18, 6:12] = -model.a2
    a_c[12:18, 12:18] = -model.a3
    a_c[12:18, 18:24] = model.g0
    a_c[18:24, 24:30] = eye
    a_c[24:30, 18:24] = -omega**2 * eye
    a_c[24:30, 24:30] = -2.0 * xi * omega * eye
    b_c = np.zeros((30, 6))
    b_c[24:30] = omega**2 * eye
    e_c = np.zeros((30, 6))
    e_c[12:18] = eye
    return a_c, b_c, e_c


def discrete_model(model: NominalModel, omega: float, xi: float, h: float) -> tuple[
        np.ndarray, np.ndarray, np.ndarray]:
    """(A, B, E) of the zero-order-hold discretisation at step ``h`` (s): exact for u and
    w held over the step."""
    a_c, b_c, e_c = continuous_model(model, omega, xi)
    block = np.zeros((42, 42))
    block[:30, :30] = a_c
    block[:30, 30:36] = b_c
    block[:30, 36:42] = e_c
    phi = expm(block * h)
    return phi[:30, :30].copy(), phi[:30, 30:36].copy(), phi[:30, 36:42].copy()


def predict(a: np.ndarray, b: np.ndarray, z: np.ndarray, past: np.ndarray,
            drift: np.ndarray | None = None) -> np.ndarray:
    """A^d z + sum_{i=1..d} A^(i-1) (B u(n-i) + drift); ``past`` (d, 6) holds u(n-1), ...,
    u(n-d); ``drift`` (30,) = E w, the disturbance's effect per step (default none)."""
    drift = np.zeros(len(z)) if drift is None else np.ascontiguousarray(drift, dtype=float)
    past = np.ascontiguousarray(past, dtype=float).reshape(-1, b.shape[1])
    return _predict(np.ascontiguousarray(a, float), np.ascontiguousarray(b, float),
                    np.ascontiguousarray(z, dtype=float), past, len(past), drift)


def extrapolate_reference(tau, pose, vel, acc, jerk):
    """Reference (pose, vel, acc, jerk) at t + tau from its derivatives at t (Taylor, to jerk)."""
    t2, t3 = 0.5 * tau * tau, tau * tau * tau / 6.0
    return (pose + vel * tau + acc * t2 + jerk * t3, vel + acc * tau + jerk * t2,
            acc + jerk * tau, jerk)


class DelayCompensator:
    """The predictor, its command history and the identification bank of one controller.

    ``prepare(h, refs.., pose, vel, acc)`` returns the references and measurements (SI) the
    law should use; ``record(u)`` then stores the command (A, paper DOF current, as the
    linear model sees it: no friction feedforward, dead-zone or valve-lag inverse) the law
    gave. With a delay of 0 in use, ``prepare`` returns its inputs themselves.
    """

    def __init__(self, model: NominalModel, omega: float, xi: float,
                 settings: DelaySettings | None = None) -> None:
        self.model = model
        self.omega, self.xi = float(omega), float(xi)
        continuous_model(model, self.omega, self.xi)  # checks the lag
        self.settings = settings if settings is not None else DelaySettings()
        self._scale = model.scaling
        self._h = None
        self._a = self._b = self._e = self._acc_to_w = None
        self._y_now = np.zeros(18)
        self._state = np.zeros(STATE_SIZE)
        self.reset()

    def reset(self) -> None:
        """Empty history, spool at rest, scores zero, delay in use = loop_delay_steps."""
        self._state[:] = 0.0
        self._state[_EST] = self.settings.loop_delay_steps

    def get_state(self) -> np.ndarray:
        """A copy of the state (STATE_SIZE,)."""
        return self._state.copy()

    def set_state(self, state: np.ndarray) -> None:
        """Restore a state from :meth:`get_state` (raises on a wrong size)."""
        arr = np.asarray(state, dtype=float).ravel()
        if arr.size != STATE_SIZE or not np.all(np.isfinite(arr)):
            raise ControlParameterError(f"delay state: expected {STATE_SIZE} finite values, "
                                        f"got {arr.size}")
        self._state[:] = arr

    @property
    def delay_in_use(self) -> int:
        """Delay (steps) the predictor compensates now: loop_delay_steps or the identified."""
        return int(self._state[_EST])

    @property
    def scores(self) -> np.ndarray:
        """Identification score of each candidate delay 0..MAX_DELAY ((m/s^2)^2, paper)."""
        return self._state[_SCORE].copy()

    def matrices(self, h: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(A, B, E) at step ``h`` (cached)."""
        if self._h != h:
            self._a, self._b, self._e = discrete_model(self.model, self.omega, self.xi, h)
            self._acc_to_w = np.linalg.inv(self._e[12:18])  # one-step acc miss -> jerk w
            self._h = h
        return self._a, self._b, self._e

    def disturbance(self, d: int) -> np.ndarray:
        """Jerk w (6,) m/s^3 (paper units) estimated under the candidate delay ``d``."""
        return self._acc_to_w @ self._state[_MEAN].reshape(_N, 6)[d]

    def prepare(self, h, ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc):
        """(ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc) for the law, SI (6,) each."""
        a, b, e = self.matrices(h)
        sc = self._scale
        y = np.concatenate((sc * np.asarray(pose, float), sc * np.asarray(vel, float),
                            sc * np.asarray(acc, float)))
        _bank_step(self._state, _N, a, b, y, min(1.0, h / IDENTIFY_TIME),
                   min(1.0, h / BIAS_TIME), bool(self.settings.identify), SWITCH_RATIO,
                   SCORE_FLOOR, float(math.ceil(WARM_UP * IDENTIFY_TIME / h)),
                   float(math.ceil(DWELL_TIME / h)))
        self._y_now = y
        d = self.delay_in_use
        if d == 0:
            return ref_pose, ref_vel, ref_acc, ref_jerk, pose, vel, acc
        z = np.concatenate((y, self._state[_V].reshape(_N, 12)[d]))
        past = self._state[_U].reshape(_N, 6)[:d]
        zp = _predict(a, b, z, past, d, e @ self.disturbance(d))
        lead = max(0, d - self.settings.measurement_delay_steps)
        refs = ((ref_pose, ref_vel, ref_acc, ref_jerk) if lead == 0 else
                extrapolate_reference(lead * h, *(np.asarray(r, float) for r in (
                    ref_pose, ref_vel, ref_acc, ref_jerk))))
        return (*refs, zp[0:6] / sc, zp[6:12] / sc, zp[12:18] / sc)

    def record(self, u) -> None:
        """Store the command u(n) (6,) A of the step ``prepare`` was called for."""
        st = self._state
        hist = st[_U].reshape(_N, 6)
        hist[1:] = hist[:-1].copy()
        hist[0] = u
        st[_Y] = self._y_now
        st[_COUNT] = min(st[_COUNT] + 1.0, 1e9)


@kernel
def _predict(a, b, z, past, d, drift):
    """A^d z + sum A^(i-1) (B past[i-1] + drift), applying the oldest command first."""
    x = z.copy()
    for j in range(d):
        x = a @ x + b @ past[d - 1 - j] + drift
    return x


@kernel
def _bank_step(st, n, a, b, y, alpha, beta, identify, ratio, floor, warm_up, dwell):
    """Advance each of the n candidates' spool state to y's sample and score its one-step
    prediction of y's acceleration (layout: the module's slices)."""
    hist = st[0:6 * n].reshape(n, 6)
    spool = st[6 * n:18 * n].reshape(n, 12)
    y_prev = st[18 * n:18 * n + 18]
    score = st[18 * n + 18:19 * n + 18]
    mean = st[19 * n + 18:25 * n + 18].reshape(n, 6)
    est_i = 25 * n + 18
    if st[est_i + 1] < 0.5:
        return
    z = np.empty(30)
    z[0:18] = y_prev
    for c in range(n):
        z[18:30] = spool[c]
        zn = a @ z + b @ hist[c]
        spool[c] = zn[18:30]
        err = 0.0
        for j in range(6):
            miss = y[12 + j] - zn[12 + j]
            mean[c, j] += beta * (miss - mean[c, j])
            err += (miss - mean[c, j]) ** 2
        score[c] += alpha * (err - score[c])
    if identify and st[est_i + 1] >= warm_up:
        est = int(st[est_i])
        best = est
        for c in range(n):
            if score[c] < score[best]:
                best = c
        if best != est and score[est] > floor and score[best] < ratio * score[est]:
            if st[est_i + 2] == best:
                st[est_i + 3] += 1.0
            else:
                st[est_i + 2] = best
                st[est_i + 3] = 1.0
            if st[est_i + 3] >= dwell:
                st[est_i] = best
                st[est_i + 3] = 0.0
        else:
            st[est_i + 3] = 0.0
