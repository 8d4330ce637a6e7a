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
    return np.power(np.asarray(x, dtype=float), float(n))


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
