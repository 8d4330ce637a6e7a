"""The input codes at the edges of a unit's behaviour: the one definition
that the RTL tests, the simulation stimulus and the stability study use."""

__all__ = ["EDGE_ABOVE_ONE", "edge_codes"]

#: At most this many codes above 1.0 (they all saturate to 1.0): the first
#: and last few and an even spread between them.
EDGE_ABOVE_ONE = 64


def edge_codes(cfg, rom, material):
    """The edge input codes of ``material`` (a ROM index), in increasing order.

    0 and 1; the cutoff code and two codes either side of it; the middle of
    ``[cutoff, 1.0]``; 1.0 and two codes either side of it; and the codes
    above 1.0 up to the largest (:data:`EDGE_ABOVE_ONE` of them at most,
    the largest always among them). Codes outside ``0 .. cfg.x.max_code``
    are left out.

    Returns
    -------
    list of (int, str)
        ``(code, what it is)`` pairs.
    """
    if not 0 <= material < len(rom):
        raise ValueError(f"material must be a ROM index in 0 .. {len(rom) - 1}, not {material!r}")
    one, top, cut = cfg.x_sat.one, cfg.x.max_code, rom.codes(material).cutoff
    wanted = [(0, "0"), (1, "1 code"), (cut - 2, "cutoff - 2"), (cut - 1, "cutoff - 1"), (cut, "cutoff"),
              (cut + 1, "cutoff + 1"), (cut + 2, "cutoff + 2"), ((cut + one) // 2, "between cutoff and 1.0"),
              (one - 2, "1.0 - 2 codes"), (one - 1, "1.0 - 1 code"), (one, "1.0")]
    # The codes above 1.0 by arithmetic, never as a list: a wide input has
    # hundreds of millions of them (listing them took seconds per call).
    n = max(top - one, 0)
    if n > EDGE_ABOVE_ONE:
        spread = EDGE_ABOVE_ONE - 16
        picks = ({one + 1 + k for k in range(8)} | {top - k for k in range(8)}
                 | {one + 1 + i * (n - 1) // (spread - 1) for i in range(spread)})
        above = sorted(picks)
    else:
        above = list(range(one + 1, top + 1))
    wanted += [(c, "largest code" if c == top else "above 1.0") for c in above]
    out = {}
    for code, what in wanted:
        if 0 <= code <= top and code not in out:
            out[code] = what
    return sorted(out.items())
