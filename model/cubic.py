"""A fitted cubic ``f(x) = a x^3 + b x^2 + c x`` and the unit built around it."""

from dataclasses import dataclass, asdict

import numpy as np

__all__ = ["Cubic"]


@dataclass(frozen=True)
class Cubic:
    """One material's float64 cubic and cutoff.

    Attributes
    ----------
    n : float
        Shininess exponent the cubic stands for.
    variant : str
        How it was fitted (``interp``, ``minzero``, ``tuned``, ``minimax``, ``exact``).
    a, b, c : float
        Coefficients; ``f(1) = a + b + c = 1``.
    cutoff : float
        The unit outputs 0 for ``x < cutoff``.
    q, g : float or None
        The levels the fit used (``None`` where it used none).
    r, l : float
        Zone bounds: epicentre ``x >= r`` (``r = Q**(1/n)``), blooming
        ``l <= x < r`` (``l = G**(1/n)``), for the paper's Q = 0.5, G = 1/18
        unless the fit chose others.
    """

    n: float
    variant: str
    a: float
    b: float
    c: float
    cutoff: float
    q: float | None
    g: float | None
    r: float
    l: float

    def __call__(self, x):
        """The bare cubic, ``((a x + b) x + c) x``."""
        x = np.asarray(x, dtype=float)
        return ((self.a * x + self.b) * x + self.c) * x

    def unit(self, x):
        """What the ideal (real-arithmetic) unit outputs: clamp to [0, 1], 0 below the cutoff."""
        x = np.clip(np.asarray(x, dtype=float), 0.0, 1.0)
        y = np.clip(self(x), 0.0, 1.0)
        return np.where(x < self.cutoff, 0.0, y)

    def as_dict(self):
        return asdict(self)
