"""What every estimate family's test checks of one small unit's synthesis-only result."""

from cubispec.tools.targets import ESTIMATE


def check_estimate(out, unit, target):
    """The result of a target that is not timed: resources, and no Fmax anywhere."""
    u, b = out["unit"], out["baseline"]
    assert u.target == target and not u.timed and u.estimate == ESTIMATE == "estimate: no open timing"
    assert u.fmax_by_seed == {} and u.fmax_mhz is None and u.critical_path is None and u.seeds == ()
    assert u.latency_ns is None and u.throughput is None and u.clock_met is None
    assert out["ratio"] is None and out["estimate"] == ESTIMATE
    d = u.as_dict()
    assert d["fmax_mhz"] is None and d["estimate"] == ESTIMATE and d["timed"] is False
    r = u.resources
    assert 1 <= r["dsp"] <= len(unit.multipliers)
    assert 0 < r["ff"] <= unit.register_bits + 8 and r["lut"] + r["carry"] > 0
    assert u.latency_cycles == unit.latency
    assert b is not None and b.resources["dsp"] >= 1 and b.fmax_mhz is None
    return r
