"""Mean and Student-t confidence intervals over trials (pure numpy, no scipy).

The paper runs every setting three times and averages (Section IV.C); the reports give each
average with a two-sided confidence interval ``mean +/- t(1 - alpha/2, n - 1) * s / sqrt(n)``,
``s`` the sample standard deviation (ddof=1). The t quantile is computed from the regularised
incomplete beta function (continued fraction) and bisection; ``T975`` tabulates the common
case (0.975, df 1..30) from standard tables and the tests check the two agree.

NaN samples (a trial without any collision has no ratio; a trial that never converged has no
convergence episode) are left out: ``n`` counts the finite samples only.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass
from typing import Sequence, Tuple

import numpy as np

#: t(0.975, df) for df = 1..30, from standard statistical tables (3 decimals).
T975 = (
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    2.201, 2.179, 2.160, 2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086,
    2.080, 2.074, 2.069, 2.064, 2.060, 2.056, 2.052, 2.048, 2.045, 2.042,
)


def _beta_fraction(a: float, b: float, x: float) -> float:
    """Continued fraction of the incomplete beta function (modified Lentz)."""
    tiny, eps = 1e-300, 1e-15
    c, d = 1.0, 1.0 - (a + b) * x / (a + 1.0)
    d = 1.0 / (d if abs(d) > tiny else tiny)
    h = d
    for m in range(1, 500):
        for num in (m * (b - m) * x / ((a + 2 * m - 1) * (a + 2 * m)),
                    -(a + m) * (a + b + m) * x / ((a + 2 * m) * (a + 2 * m + 1))):
            d = 1.0 + num * d
            d = 1.0 / (d if abs(d) > tiny else tiny)
            c = 1.0 + num / c
            c = c if abs(c) > tiny else tiny
            h *= c * d
        if abs(c * d - 1.0) < eps:
            break
    return h


def betainc(a: float, b: float, x: float) -> float:
    """Regularised incomplete beta function I_x(a, b) for a, b > 0 and 0 <= x <= 1."""
    if x <= 0.0:
        return 0.0
    if x >= 1.0:
        return 1.0
    log_front = (math.lgamma(a + b) - math.lgamma(a) - math.lgamma(b)
                 + a * math.log(x) + b * math.log1p(-x))
    if x < (a + 1.0) / (a + b + 2.0):
        return math.exp(log_front) * _beta_fraction(a, b, x) / a
    return 1.0 - math.exp(log_front) * _beta_fraction(b, a, 1.0 - x) / b


def t_cdf(t: float, df: float) -> float:
    """Cumulative distribution function of Student's t with ``df`` degrees of freedom."""
    tail = 0.5 * betainc(df / 2.0, 0.5, df / (df + t * t))
    return 1.0 - tail if t >= 0 else tail


@functools.lru_cache(maxsize=256)
def t_quantile(p: float, df: float) -> float:
    """Quantile t(p, df) of Student's t (inverse of :func:`t_cdf`), by bisection."""
    if not 0.0 < p < 1.0:
        raise ValueError(f't_quantile: p must be in (0, 1), got {p}')
    if not df > 0:
        raise ValueError(f't_quantile: df must be > 0, got {df}')
    if p < 0.5:
        return -t_quantile(1.0 - p, df)
    low, high = 0.0, 1.0
    while t_cdf(high, df) < p:
        low, high = high, high * 2.0
    for _ in range(200):
        mid = 0.5 * (low + high)
        if t_cdf(mid, df) < p:
            low = mid
        else:
            high = mid
        if high - low < 1e-12 * max(1.0, high):
            break
    return 0.5 * (low + high)


@dataclass(frozen=True)
class MeanCI:
    """A mean over trials with its two-sided confidence interval."""

    #: Mean of the finite samples (NaN when there are none).
    mean: float
    #: Half-width of the interval (NaN for fewer than two finite samples).
    half_width: float
    #: Number of finite samples.
    n: int
    #: Confidence level of the interval, e.g. 0.95.
    confidence: float = 0.95

    @property
    def low(self) -> float:
        return self.mean - self.half_width

    @property
    def high(self) -> float:
        return self.mean + self.half_width

    def overlaps(self, other: 'MeanCI') -> bool:
        """True when the two intervals overlap (or either is undefined)."""
        if not (math.isfinite(self.half_width) and math.isfinite(other.half_width)):
            return True
        return self.low <= other.high and other.low <= self.high

    def format(self, digits: int = 1) -> str:
        """``'12.3 ± 4.5'``, ``'12.3'`` for one sample, ``'n/a'`` for none."""
        if self.n == 0:
            return 'n/a'
        if not math.isfinite(self.half_width):
            return f'{self.mean:.{digits}f}'
        return f'{self.mean:.{digits}f} ± {self.half_width:.{digits}f}'


def mean_ci(values: Sequence[float], confidence: float = 0.95) -> MeanCI:
    """Mean and Student-t confidence interval of ``values`` (NaNs left out)."""
    x = np.asarray(values, dtype=float).ravel()
    x = x[np.isfinite(x)]
    n = int(x.size)
    if n == 0:
        return MeanCI(math.nan, math.nan, 0, confidence)
    mean = float(x.mean())
    if n < 2:
        return MeanCI(mean, math.nan, n, confidence)
    t = t_quantile(0.5 + confidence / 2.0, n - 1)
    return MeanCI(mean, float(t * x.std(ddof=1) / math.sqrt(n)), n, confidence)


def curve_ci(rows: Sequence[Sequence[float]],
             confidence: float = 0.95) -> Tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Per-column mean, CI half-width and sample count of trials x episodes data.

    Rows may differ in length (shorter trials are padded with NaN); each column uses the
    trials that have that episode. Returns ``(mean, half_width, n)`` arrays.
    """
    width = max((len(r) for r in rows), default=0)
    data = np.full((len(rows), width), np.nan)
    for i, row in enumerate(rows):
        data[i, :len(row)] = row
    stats = [mean_ci(data[:, j], confidence) for j in range(width)]
    return (np.array([s.mean for s in stats]), np.array([s.half_width for s in stats]),
            np.array([s.n for s in stats], dtype=int))
