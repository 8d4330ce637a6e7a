"""The verdict words of cubispec, each defined once.

Every command and page that judges a result uses these words, and only in
the sense given here: ``demo``, ``report`` (its legend is :data:`VERDICTS`),
``stability``, ``widths``, ``sim`` and ``prove``. A budget that the input
width cannot meet is said in numbers, with its fix (:func:`floor_cause`).
"""

__all__ = ["VERDICTS", "MEETS", "EXCEEDS", "REFUSED", "TIE", "ON_FRONT", "TIME_RESOLUTION", "EXACT_RESOLUTION",
           "FRONT_RULE", "measurably_cheaper", "dominates", "floor_cause", "legend_lines"]

MEETS, EXCEEDS, REFUSED, TIE, ON_FRONT = "meets", "exceeds", "refused", "tie", "on the front"

#: Two measured times closer than this factor are not told apart (the fronts of
#: ``report.front``). The report times its methods interleaved
#: (``report.build.time_methods``), so a busy spell moves them all alike, but in
#: one run two methods that do the same work still measured up to 1.17x apart here.
TIME_RESOLUTION = 1.25

#: A measured time against an exact one (a software time against the hardware
#: row's 1 / clock) must be this far apart. Timing the methods in turn keeps
#: their ratios to one another, but not their ratio to a fixed number: one
#: method's median moved by up to 1.8x between runs in a row here, so a pair
#: measured on either side of that drift can be 1.8^2 = 3.2x apart.
EXACT_RESOLUTION = 4.0

#: The rule of every front of the report (run time, and each hardware cost), in words:
#: what :func:`dominates` computes.
FRONT_RULE = ("row A dominates row B when A is at least as accurate (whole-range max abs) and not measurably "
              "slower (faster, or tied), and strictly more accurate or measurably faster; a row is on the front "
              "when no other row of the same front dominates it. A time tie decides nothing: the accuracy "
              "decides. Measurably faster: A's slowest measurement below B's fastest and its median "
              f"{TIME_RESOLUTION:g}x or more faster ({EXACT_RESOLUTION:g}x between a measured time and the "
              "hardware row's exact one); for hardware costs, exact counts, so fewer is cheaper and the same "
              "count ties")

#: ``{word: what it means}``, in the order a legend shows them.
VERDICTS = {
    MEETS: "every error the budget bounds is within it, at the widths given",
    EXCEEDS: "an error is above the budget at the widths given; the line names the error, the budget "
             "and the width that would meet it",
    REFUSED: "the input is not accepted (a scene, width, budget or flag outside what the format allows, or a "
             "fit that cannot be made): nothing is computed for it, and a command exits with status 2",
    ON_FRONT: "on the Pareto front: " + FRONT_RULE,
    TIE: "two times (or costs) that the measurements cannot tell apart: neither is measurably faster than the "
         "other. A tie decides nothing; between two tied rows the more accurate one dominates, and only rows "
         "of equal error stay on the front together",
    "PASS": "the simulated RTL gave the golden model's output code for every vector (exit 0; FAIL: exit 1)",
    "PROVEN": "the formal proof's BMC, induction and cover all passed (FAILED: a trace from reset breaks a "
              "property; NOT PROVEN: the induction fails without such a trace; both exit 1)",
}


def _exact(cost):
    return cost[0] == cost[2]


def measurably_cheaper(a, b):
    """Whether cost ``a`` is below cost ``b`` beyond what measuring can tell.

    A cost is ``(lo, median, hi)``: the least, median and greatest of its
    measurements, or one exact value (``lo == median == hi``). Two exact
    costs compare as numbers. Otherwise ``a``'s greatest must be below
    ``b``'s least and ``b``'s median at least :data:`TIME_RESOLUTION` times
    ``a``'s (:data:`EXACT_RESOLUTION` when one of the two is exact). Neither
    cheaper than the other: the two **tie**.
    """
    if _exact(a) and _exact(b):
        return a[1] < b[1]
    factor = TIME_RESOLUTION if not (_exact(a) or _exact(b)) else EXACT_RESOLUTION
    return a[2] < b[0] and b[1] >= factor * a[1]


def dominates(a, b):
    """Whether point ``a`` dominates point ``b``, both ``(cost, error)`` (:data:`FRONT_RULE`).

    ``a`` is at least as accurate and not measurably more costly
    (:func:`measurably_cheaper` ``(b, a)`` false), and strictly more
    accurate or measurably cheaper. Between two exact costs this is the
    usual dominance: at most the cost and the error, and below in one.
    """
    (ca, ea), (cb, eb) = a, b
    return ea <= eb and not measurably_cheaper(cb, ca) and (ea < eb or measurably_cheaper(ca, cb))


def floor_cause(n, floor, bound, input_bits, bits_needed, bits_rounded=None):
    """The line for an error bound below the input floor, e.g. ``"input floor
    0.00137 > 0.001 at n = 45 with input_bits = 16: needs input_bits >= 17"``.

    ``floor``: the largest change of the output over one input code step;
    ``bound``: the error allowed; ``bits_needed``: the fewest ``input_bits``
    whose floor is under ``bound`` (``bits_rounded``: the same with a
    round-to-nearest input)."""
    text = (f"input floor {floor:.3g} > {bound:g} at n = {n:g} with input_bits = {input_bits}: "
            f"needs input_bits >= {bits_needed}")
    if bits_rounded is not None and bits_rounded != bits_needed:
        text += f" ({bits_rounded} with a round-to-nearest input)"
    return text


def legend_lines(words=None):
    """``"word: meaning"`` lines of :data:`VERDICTS` (or of ``words`` only)."""
    return [f"{w}: {VERDICTS[w]}" for w in (words or VERDICTS)]
