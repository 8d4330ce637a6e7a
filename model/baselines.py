"""The functions a cubic is measured against: the exact power and Schlick's form."""

import numpy as np

__all__ = ["exact", "schlick"]


def exact(x, n):
    """The specular term itself, ``x**n``.

    Parameters
    ----------
    x : array_like
        ``cos(gamma)`` values, normally in ``[0, 1]``.
    n : float
        Shininess exponent.

    Returns
    -------
    numpy.ndarray
        ``x**n`` in float64, element-wise.
    """
    x = np.asarray(x, dtype=float)
    n = float(n)
    if not n > 0.0:
        return np.power(x, n)
    # At or below 2**(-1080 / n), x**n is below half the smallest subnormal
    # (2**-1074), so it rounds to 0.0; the power's slow path for underflowing
    # results costs about 60x its fast one (x**1000 below x = 0.47 is half of
    # every code), so those results are written, not computed: bit for bit
    # what np.power gives.
    zero = (x >= 0.0) & (x <= 2.0 ** (-1080.0 / n))
    return np.power(x, n, out=np.zeros(x.shape), where=~zero)


def schlick(x, n):
    """Schlick's rational substitute ``x / (n - n*x + x)``.

    Parameters
    ----------
    x : array_like
        ``cos(gamma)`` values in ``[0, 1]``.
    n : float
        Shininess exponent (``n >= 1`` keeps the denominator positive on
        ``[0, 1]`` except at ``x = 0`` for ``n = 1``, where the value is 0/1).

    Returns
    -------
    numpy.ndarray
        The rational form in float64, element-wise. It equals 1 at ``x = 1``
        and 0 at ``x = 0``.

    Notes
    -----
    The denominator is evaluated as ``n*(1 - x) + x`` so that it keeps its
    relative accuracy near ``x = 1`` at large ``n``.
    """
    x = np.asarray(x, dtype=float)
    n = float(n)
    return x / (n * (1.0 - x) + x)
