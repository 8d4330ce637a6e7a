"""The verdict words of cubispec, each defined once.

Every command and page that judges a result uses these words, and only in
the sense given here: ``demo``, ``report`` (its legend is :data:`VERDICTS`),
``stability``, ``widths``, ``sim`` and ``prove``. A budget that the input
width cannot meet is said in numbers, with its fix (:func:`floor_cause`).
"""

__all__ = ["VERDICTS", "MEETS", "EXCEEDS", "REFUSED", "TIE", "TIME_RESOLUTION", "EXACT_RESOLUTION", "floor_cause",
           "legend_lines"]

MEETS, EXCEEDS, REFUSED, TIE = "meets", "exceeds", "refused", "tie"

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

#: ``{word: what it means}``, in the order a legend shows them.
VERDICTS = {
    MEETS: "every error the budget bounds is within it, at the widths given",
    EXCEEDS: "an error is above the budget at the widths given; the line names the error, the budget "
             "and the width that would meet it",
    REFUSED: "the input is not accepted (a scene, width, budget or flag outside what the format allows, or a "
             "fit that cannot be made): nothing is computed for it, and a command exits with status 2",
    "on the front": "on the Pareto front: no other method is at least as accurate and faster beyond both "
                    f"time spreads and by at least {TIME_RESOLUTION:g}x in the medians ({EXACT_RESOLUTION:g}x "
                    "between a measured time and the hardware row's exact one; for hardware costs, exact counts: "
                    "no other unit is at least as accurate for at most the cost)",
    TIE: "one method is at least as accurate and has the lower median time, but not beyond both spreads "
         f"and {TIME_RESOLUTION:g}x ({EXACT_RESOLUTION:g}x against the hardware row): the measurements cannot "
         "tell the two apart, and neither dominates",
    "PASS": "the simulated RTL gave the golden model's output code for every vector (exit 0; FAIL: exit 1)",
    "PROVEN": "the formal proof's BMC, induction and cover all passed (FAILED: a trace from reset breaks a "
              "property; NOT PROVEN: the induction fails without such a trace; both exit 1)",
}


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
