"""The n-sample velocity signal and what its lag does to damping, Volpe & Khosla 1993 sec. 6.1.

Eq (27): v_avg(t) = (1/n) sum_{i=0}^{n-1} (p(t - iT) - p(t - (i+1)T)) / T = (p(t) - p(t - nT)) / (nT).

(The text writes the average as (1/n)[v(t) + ... + v(t - nT)], n + 1 terms; its second and third
lines, and the result, have n terms, which is what is implemented.)

Its frequency response is H(e^{jwT}) = (1 - e^{-jwnT}) / (nT) = jw e^{-jwnT/2} sinc-like, i.e. a
pure delay of nT/2 against the ideal derivative jw: the phase lag at w is w n T / 2.  The paper
counts a delay of "three to five cycles" (0.01-0.016 s at 300 Hz) and reads ~45 deg at 12 Hz from
Fig 7; :func:`phase_lag_deg` gives the filter's own share, and ``extra_delay_s`` adds the
computation/transport delay on top (one period in the paper's loop).

Damping in stiff contact: a lagged velocity K_v v(t - tau) on x = sin wt splits into K_v cos(w tau)
x' (damping) and K_v w sin(w tau) x (stiffness): at 90 deg the "damping" only stiffens.
:func:`contact_closed_loop` gives the exact discrete poles of mass m on stiffness k with ZOH
force -K_v v_avg at period T, from which :func:`damping_ratio` reads the damping.

:class:`VelocityEstimator` is the one eq (27) implementation (the graph's opspace_controller node
and the servo use it on the joint-state stamps); :class:`NSampleVelocity` feeds it a fixed clock.
"""
from __future__ import annotations

from collections import deque

import numpy as np

from opspace_controller.strategies._checks import positive


class VelocityEstimator:
    """Eq (27) on the actual sample times: qd = [q(t_k) - q(t_{k-n})] / (t_k - t_{k-n}), the oldest stored
    sample while fewer are stored (qd = 0 on the first call); time going back restarts.  n: an integer
    >= 1, or one per joint (the paper's 5, 5, 5, 3, 3, 3 in contact)."""

    def __init__(self, n=3):
        n_arr = np.asarray(n)
        if not (n_arr.size and np.all((n_arr >= 1) & (n_arr == np.round(n_arr)))):
            raise ValueError(f"velocity averaging n must be integers >= 1, got {n!r}")
        self.n = int(n_arr) if n_arr.ndim == 0 else n_arr.astype(int).reshape(-1)
        self._hist: deque = deque(maxlen=int(np.max(self.n)) + 1)

    def reset(self) -> None:
        self._hist.clear()

    def __call__(self, t: float, q: np.ndarray) -> np.ndarray:
        q = np.asarray(q, dtype=float)
        if self._hist and t <= self._hist[-1][0]:
            self._hist.clear()                              # time went back: restart
        self._hist.append((t, q.copy()))
        if isinstance(self.n, int):
            t0, q0 = self._hist[0]
            return np.zeros_like(q) if t == t0 else (q - q0) / (t - t0)
        # per joint j: the sample n_j back (the oldest stored while fewer), same arithmetic as above
        h = len(self._hist)
        old = [self._hist[max(0, h - 1 - int(k))] for k in np.broadcast_to(self.n, q.shape)]
        t0 = np.array([o[0] for o in old])
        q0 = np.array([o[1][j] for j, o in enumerate(old)])
        with np.errstate(invalid="ignore", divide="ignore"):
            return np.where(t == t0, 0.0, (q - q0) / (t - t0))


class NSampleVelocity(VelocityEstimator):
    """:class:`VelocityEstimator` on a fixed sample clock t_k = k T (k counted from the last reset):
    v = (p_k - p_{k-n}) / (t_k - t_{k-n}).  Rejects NaN / inf samples and a change of size."""

    def __init__(self, n, period_s: float):
        super().__init__(n)
        self.n = np.atleast_1d(self.n)
        self.period_s = positive(period_s, "period_s")
        self._k = 0

    def reset(self) -> None:
        super().reset()
        self._k = 0

    def __call__(self, p) -> np.ndarray:
        p = np.asarray(p, dtype=float).reshape(-1)
        if not np.all(np.isfinite(p)):
            raise ValueError("position sample contains NaN or inf")
        if self._hist and self._hist[-1][1].shape != p.shape:
            raise ValueError(f"position sample: expected {self._hist[-1][1].size} values, got {p.size}")
        t, self._k = self._k * self.period_s, self._k + 1
        return super().__call__(t, p)


def frequency_response(n: int, period_s: float, freq_hz) -> np.ndarray:
    """H(e^{jwT}) of eq (27) (complex, [1/s])."""
    w = 2 * np.pi * np.asarray(freq_hz, dtype=float)
    z = np.exp(1j * w * period_s)
    return (1 - z ** (-n)) / (n * period_s)


def phase_lag_deg(n: int, period_s: float, freq_hz: float, extra_delay_s: float = 0.0) -> float:
    """Lag of the eq (27) velocity behind the true velocity at freq_hz [deg] (+ an extra delay)."""
    h = frequency_response(n, period_s, freq_hz)
    w = 2 * np.pi * freq_hz
    lag = -np.angle(h / (1j * w))
    return float(np.degrees(lag + w * extra_delay_s))


def contact_closed_loop(m: float, k: float, k_v: float, n: int, period_s: float, c: float = 0.0,
                        delay_periods: int = 0) -> np.ndarray:
    """Discrete poles of m x'' + c x' + k x = u, u = -K_v v_avg held over each period T.

    State: [x_k, x'_k, x_{k-1} .. x_{k-n-d}, u_{k-1}..] with the ZOH step of the continuous part
    computed exactly (matrix exponential of the 2x2 system).  ``delay_periods`` whole periods of
    computation delay between the sample and the applied force.
    """
    from scipy.linalg import expm

    a = np.array([[0.0, 1.0], [-k / m, -c / m]])
    b = np.array([0.0, 1.0 / m])
    big = np.zeros((3, 3))
    big[:2, :2], big[:2, 2] = a * period_s, b * period_s
    e = expm(big)
    ad, bd = e[:2, :2], e[:2, 2]
    hist = n + delay_periods                    # past positions kept
    size = 2 + hist
    f = np.zeros((size, size))
    f[:2, :2] = ad
    # u_k = -K_v (x_{k-d} - x_{k-d-n}) / (n T): position index 0 is x_k (state row 0), i >= 1 are history
    def col(i):
        return 0 if i == 0 else 1 + i
    gain = -k_v / (n * period_s)
    f[:2, col(delay_periods)] += bd * gain
    f[:2, col(delay_periods + n)] -= bd * gain
    # shift register: new x_{k-1} = x_k, x_{k-i-1} = x_{k-i}
    f[2, 0] = 1.0
    for i in range(1, hist):
        f[2 + i, 1 + i] = 1.0
    return np.linalg.eigvals(f)


def damping_ratio(poles: np.ndarray, period_s: float, freq_hint_hz: float | None = None) -> tuple[float, float]:
    """(zeta, frequency [Hz]) of the dominant oscillatory pole pair (largest |z| with Im > 0;
    with ``freq_hint_hz``, the pair nearest that frequency)."""
    p = np.asarray(poles)
    osc = p[(p.imag > 1e-9) & (np.abs(p) > 1e-9)]
    if osc.size == 0:
        raise ValueError("no oscillatory pole")
    s = np.log(osc) / period_s
    if freq_hint_hz is not None:
        s = s[np.argsort(np.abs(s.imag - 2 * np.pi * freq_hint_hz))]
    else:
        s = s[np.argsort(-s.real)]
    s0 = s[0]
    wn = abs(s0)
    return float(-s0.real / wn), float(s0.imag / (2 * np.pi))
