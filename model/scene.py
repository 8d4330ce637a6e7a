"""Scene files: a TOML description of the materials and the unit's widths.

A scene is read, checked completely and turned into a :class:`Plan` (the fits,
the :class:`DatapathConfig` and the ROM) before anything is written, so a bad
scene never leaves output behind. Every problem is a :class:`SceneError` whose
message names the file, the key and the reason. ``docs/scenes.md`` documents
every key and its default; :data:`DEFAULTS` is where the defaults live.
"""

import math
import tomllib
from dataclasses import dataclass, field
from pathlib import Path

from .budget import Budget, parse_budget, parse_term, searched_keys
from .datapath import MAX_SEGMENTS, DatapathConfig, Step
from .errors import ConfigError
from .fit import MAX_N, VARIANTS, fit
from .fixedpoint import Format, Rounding
from .metrics import ZONE_METRICS
from .quantize import build_rom, coefficient_formats, resolve_structure
from .structures import SELECTABLE
from .structures import get as get_structure
from .unit import INFERRED, MAX_USER_BITS, TIMED_STAGES, UnitSpec, is_dsp_name

__all__ = ["SceneError", "MaterialSpec", "Scene", "Plan", "load_scene", "parse_scene", "plan", "plan_widths",
           "output_format", "DEFAULTS", "MAX_INPUT_BITS", "MIN_ZONE_CODES", "zone_codes", "check_zone_codes",
           "undefined_metrics", "undefined_lines", "announce_undefined"]


class SceneError(ConfigError):
    """A bad scene file."""


#: Every key of ``[datapath]`` and ``[hardware]`` with its default.
DEFAULTS = {
    "datapath": {
        "input_bits": 16,        # x is UQ1.(input_bits - 1)
        "output_bits": 16,       # y is UQ0.output_bits (or UQ1.(output_bits - 1), below)
        "output_one_bit": False,  # True: UQ1.(output_bits - 1), 1.0 is 2^(output_bits - 1)
        "x2_frac": 30,
        "x3_frac": 30,
        "coef_frac": 12,
        "coef_int": "auto",      # or an integer: integer bits (with sign) of a, b, c
        "product_frac": 20,
        "rounding": "half_up",   # every step not named in [datapath.step_rounding]
        "coef_rounding": "half_even",
        "structure": "direct",   # direct, horner, shifted or exact (docs/fixed-point.md)
        "segments": 32,          # segmented only: segments per material, a power of two
        "exact_forms": True,     # every material n = 1 or 2: structure "exact" (y = x, y = x*x)
        "step_rounding": {},     # x2, x3, pa, pb, pc, out -> rounding
    },
    "hardware": {
        "multiplier_stages": TIMED_STAGES,  # 0 .. 3: register ranks after each multiplier level;
                                 # 4: the timing-driven pipeline (docs/pipeline.md)
        "prune": True,           # leave out what the ROM proves idle (docs/pipeline.md)
        "user_bits": 0,          # sideband bits carried beside each value (docs/integration.md)
        "dsp": INFERRED,         # or a family with a multiplier primitive (cubispec.tools.targets)
        "clock_mhz": 100.0,
        "target": None,          # "<family>-<device>"; None: the target registry's default
    },
    # An error budget per material (model/budget.py): "none", a number,
    # "3.5 %", "4 ulp" or "fit + 4 ulp". Any bound given: the width search
    # (model/widths.py) chooses the *_frac widths and the structure.
    "budget": {
        "epicentre_rel": "none",
        "blooming_abs": "none",
        "total_abs": "none",
    },
}

MATERIAL_KEYS = {"name", "n", "variant", "q", "g"}
STEP_NAMES = ("x2", "x3", "pa", "pb", "pc", "out")
MAX_BITS = 64
#: The widest input a scene may have (``[datapath] input_bits``).
MAX_INPUT_BITS = 32

#: The fewest input codes each zone of each material must hold
#: (:func:`zone_codes`) for the zone's error metric to mean something. Each
#: zone is bounded by points where the paper's cubic meets ``x**n`` exactly
#: (``r`` and ``l`` are its interpolation nodes, and at 1.0 every unit gives
#: full scale), so the code nearest each end of a zone lies within one step of
#: a zero of the error whatever the datapath does. Four codes leave at least
#: two inside the zone for its maximum to be taken over; with fewer the
#: metric looks excellent only because the few codes checked sit next to the
#: nodes, so it is undefined (n/a, :func:`undefined_metrics`), though the unit
#: is built. A zone without any code is refused (:func:`check_zone_codes`).
MIN_ZONE_CODES = 4


@dataclass(frozen=True)
class MaterialSpec:
    name: str
    n: float
    variant: str
    q: float | None
    g: float | None


@dataclass(frozen=True)
class Scene:
    path: str
    materials: tuple
    datapath: dict
    hardware: dict
    budget: Budget = field(default_factory=Budget)   # [budget] parsed (empty: no bound)
    # True when [datapath] gives every width a budget's search would choose: the budget is then
    # checked at those widths (the stability study, demo), not searched for
    budget_checked: bool = False


@dataclass(frozen=True)
class Plan:
    """What a scene becomes: fits, configuration and ROM, ready for hw/."""

    scene: Scene
    cubics: tuple          # (name, Cubic) in ROM order
    cfg: DatapathConfig
    rom: object

    @property
    def multiplier_stages(self):
        return self.scene.hardware["multiplier_stages"]

    @property
    def prune(self):
        """Whether the RTL leaves out what the ROM proves idle (``[hardware] prune``)."""
        return self.scene.hardware["prune"]

    @property
    def undefined(self):
        """Per material (ROM order), ``{metric: reason}`` of its zone metrics
        that are undefined at the plan's input width (:func:`undefined_metrics`)."""
        return tuple(undefined_metrics(cu, self.cfg.x.width) for _, cu in self.cubics)

    @property
    def unit(self):
        """The :class:`~cubispec.model.unit.UnitSpec` of the scene: its
        configuration, ROM, ``multiplier_stages``, ``prune``, user bits, DSP
        form and target, whole."""
        hw = self.scene.hardware
        return UnitSpec(self.cfg, self.rom, self.multiplier_stages, self.prune, hw["user_bits"], hw["dsp"],
                        hw["target"])


def load_scene(path):
    """Read and check a scene file; returns a :class:`Scene`."""
    p = Path(path)
    try:
        text = p.read_bytes().decode("utf-8")
    except FileNotFoundError:
        raise SceneError(f"{path}: no such scene file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise SceneError(f"{path}: cannot read the scene file ({e})") from None
    return parse_scene(text, str(path))


def parse_scene(text, path="<scene>"):
    try:
        data = tomllib.loads(text)
    except tomllib.TOMLDecodeError as e:
        raise SceneError(f"{path}: not valid TOML ({e})") from None

    def bad(key, why):
        return SceneError(f"{path}: {key}: {why}")

    unknown = set(data) - {"material", "datapath", "hardware", "budget"}
    if unknown:
        raise bad(sorted(unknown)[0], "unknown key (expected [[material]], [datapath], [hardware] or [budget])")

    tables = {}
    for section, defaults in DEFAULTS.items():
        given = data.get(section, {})
        if not isinstance(given, dict):
            raise bad(section, f"must be a table, not {given!r}")
        for key in given:
            if key not in defaults:
                raise bad(f"{section}.{key}", f"unknown key (expected one of {', '.join(defaults)})")
        tables[section] = {**defaults, **given}
    dp, hw = tables["datapath"], tables["hardware"]

    def integer(section, key, lo, hi):
        v = tables[section][key]
        if not isinstance(v, int) or isinstance(v, bool) or not lo <= v <= hi:
            raise bad(f"{section}.{key}", f"must be an integer in {lo} .. {hi}, not {v!r}")

    def choice(key, value, choices):
        if value not in choices:
            raise bad(key, f"must be one of {', '.join(map(repr, choices))}, not {value!r}")

    roundings = [r.value for r in Rounding]
    integer("datapath", "input_bits", 2, MAX_INPUT_BITS)
    integer("datapath", "output_bits", 1, 32)
    for key in ("x2_frac", "x3_frac", "coef_frac", "product_frac"):
        integer("datapath", key, 0, MAX_BITS)
    if dp["coef_int"] != "auto":
        integer("datapath", "coef_int", 2, MAX_BITS)
    for section, key in (("datapath", "output_one_bit"), ("datapath", "exact_forms"), ("hardware", "prune")):
        if not isinstance(tables[section][key], bool):
            raise bad(f"{section}.{key}", f"must be true or false, not {tables[section][key]!r}")
    choice("datapath.rounding", dp["rounding"], roundings)
    choice("datapath.coef_rounding", dp["coef_rounding"], roundings)
    choice("datapath.structure", dp["structure"], SELECTABLE)
    segments = dp["segments"]
    if (not isinstance(segments, int) or isinstance(segments, bool) or not 1 <= segments <= MAX_SEGMENTS
            or segments & (segments - 1)):
        raise bad("datapath.segments", f"must be a power of two in 1 .. {MAX_SEGMENTS}, not {segments!r}")
    if not isinstance(dp["step_rounding"], dict):
        raise bad("datapath.step_rounding", f"must be a table, not {dp['step_rounding']!r}")
    for key, value in dp["step_rounding"].items():
        if key not in STEP_NAMES:
            raise bad(f"datapath.step_rounding.{key}", f"unknown step (expected one of {', '.join(STEP_NAMES)})")
        choice(f"datapath.step_rounding.{key}", value, roundings)
    integer("hardware", "multiplier_stages", 0, TIMED_STAGES)
    integer("hardware", "user_bits", 0, MAX_USER_BITS)
    if not is_dsp_name(hw["dsp"]):
        # Which families have a primitive is checked where the unit is planned (hw.cost.plan_scene).
        raise bad("hardware.dsp", f"must be {INFERRED!r} or the name of an FPGA family, not {hw['dsp']!r}")
    if hw["dsp"] != INFERRED and hw["multiplier_stages"] != TIMED_STAGES:
        raise bad("hardware.dsp", f"{hw['dsp']!r} needs multiplier_stages = {TIMED_STAGES} (the timed schedule), "
                  f"not {hw['multiplier_stages']}")
    clock = hw["clock_mhz"]
    if _finite(clock) is None or clock <= 0:
        raise bad("hardware.clock_mhz", f"must be a positive number, not {clock!r}")
    if hw["target"] is not None and not isinstance(hw["target"], str):
        raise bad("hardware.target", f"must be a string, not {hw['target']!r}")
    budget, checked = _check_budget(tables["budget"], data.get("datapath", {}), bad)

    mats = data.get("material")
    if mats is None:
        raise bad("material", "missing: a scene needs at least one [[material]]")
    if not isinstance(mats, list) or not all(isinstance(m, dict) for m in mats):
        raise bad("material", "must be an array of tables ([[material]])")
    if not mats:
        raise bad("material", "empty: a scene needs at least one [[material]]")
    materials, names = [], set()
    for i, m in enumerate(mats):
        where = f"material[{i}]"
        for key in m:
            if key not in MATERIAL_KEYS:
                raise bad(f"{where}.{key}", f"unknown key (expected one of {', '.join(sorted(MATERIAL_KEYS))})")
        name = m.get("name")
        if not isinstance(name, str) or not name.strip():
            raise bad(f"{where}.name", f"must be a non-empty string, not {name!r}")
        if name in names:
            raise bad(f"{where}.name", f"duplicate material name {name!r}")
        names.add(name)
        n = m.get("n")
        if n is None:
            raise bad(f"{where}.n", "missing: every material needs its shininess exponent n")
        if _finite(n) is None or not 1 <= n <= MAX_N:
            raise bad(f"{where}.n", f"must be a finite number in [1, {MAX_N}], not {n!r}")
        variant = m.get("variant", "interp")
        choice(f"{where}.variant", variant, VARIANTS)
        q, g = m.get("q"), m.get("g")
        for key, v in (("q", q), ("g", g)):
            if v is not None and (_finite(v) is None or not 0 < v < 1):
                raise bad(f"{where}.{key}", f"must be a number in (0, 1), not {v!r}")
        qq = 0.5 if q is None else q
        gg = 1 / 18 if g is None else g
        if qq <= gg:
            raise bad(f"{where}.q", f"Q must be greater than G, not Q = {qq!r} <= G = {gg!r}")
        materials.append(MaterialSpec(name, float(n), variant, q, g))
    return Scene(path, tuple(materials), dp, hw, budget, checked)


def _finite(v):
    """``v`` as a float if it is a number (not a bool) that a float holds, finite; else ``None``."""
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        return None
    try:
        v = float(v)
    except OverflowError:      # an integer past the float range: TOML integers have no bound
        return None
    return v if math.isfinite(v) else None


def _check_budget(table, given_datapath, bad):
    """``(budget, checked)``: the :class:`~cubispec.model.budget.Budget` of the
    ``[budget]`` table, each value parsed, and whether it is only checked:
    ``[datapath]`` gives every width the search would choose, so none is
    searched. A budget with some of those widths given is refused."""
    for key, value in table.items():
        try:
            parse_term(key, value)
        except ConfigError as e:
            raise bad(f"budget.{key}", str(e)) from None
    budget = parse_budget(table)
    keys = searched_keys(DEFAULTS["datapath"])
    checked = bool(budget) and all(key in given_datapath for key in keys)
    if budget and not checked:
        for key in keys:
            if key in given_datapath:
                raise bad(f"datapath.{key}", "cannot be given with a [budget]: the width search chooses it "
                          "(remove it, or remove the budget; with every one of "
                          f"{', '.join(keys)} given, the budget is checked at them instead)")
    return budget, checked


def output_format(datapath):
    """The output :class:`Format` a ``[datapath]`` table asks for: ``UQ0.output_bits``,
    or ``UQ1.(output_bits - 1)`` with ``output_one_bit``."""
    bits = datapath["output_bits"]
    return Format(False, 1, bits - 1) if datapath["output_one_bit"] else Format(False, 0, bits)


def datapath_config(scene, cubics):
    """The :class:`DatapathConfig` a scene asks for, sized for its cubics."""
    dp = scene.datapath
    rounding = dict.fromkeys(STEP_NAMES, dp["rounding"]) | dp["step_rounding"]
    out = output_format(dp)
    coef_int = None if dp["coef_int"] == "auto" else dp["coef_int"]
    x = Format(False, 1, dp["input_bits"] - 1)
    structure = dp["structure"]
    if dp["exact_forms"]:
        structure = resolve_structure(DatapathConfig(structure=structure), cubics).structure
    try:
        segments = dp["segments"] if structure == "segmented" else 1
        pf = {s: get_structure(structure).product_frac(s, dp["product_frac"], segments) for s in ("pa", "pb", "pc")}
        formats = coefficient_formats(cubics, dp["coef_frac"], Rounding.parse(dp["coef_rounding"]), coef_int,
                                      structure=structure, x=x, segments=segments, out=out)
        return DatapathConfig(
            x=x,
            x2=Step(dp["x2_frac"], rounding["x2"]), x3=Step(dp["x3_frac"], rounding["x3"]),
            pa=Step(pf["pa"], rounding["pa"]), pb=Step(pf["pb"], rounding["pb"]), pc=Step(pf["pc"], rounding["pc"]),
            out=out, out_rounding=rounding["out"], coef_rounding=dp["coef_rounding"],
            structure=structure, segments=segments, **formats)
    except ConfigError as e:
        raise SceneError(f"{scene.path}: datapath: {e}") from None


def zone_codes(cubic, frac_bits):
    """How many input codes ``0 .. 1.0`` of a ``UQ1.frac_bits`` input lie in
    each zone of ``cubic``, as :func:`cubispec.model.metrics.zone_errors`
    counts them on every code.

    Parameters
    ----------
    cubic : Cubic
        Its ``r`` and ``l`` bound the zones: epicentre ``x >= r``, blooming
        ``l <= x < r``.
    frac_bits : int
        Fractional bits of the input (``input_bits - 1``).

    Returns
    -------
    dict
        ``{"epicentre": int, "blooming": int}``.
    """
    one = 1 << frac_bits
    # code / one >= r exactly when code >= r * one: one is a power of two, so
    # the product is exact and ceil gives the first code of the zone.
    first_epicentre = math.ceil(cubic.r * one)
    first_blooming = math.ceil(cubic.l * one)
    return {"epicentre": one + 1 - first_epicentre, "blooming": first_epicentre - first_blooming}


def _fewest_input_bits(cubic, bits):
    """The fewest ``input_bits`` above ``bits`` that give every zone of ``cubic``
    :data:`MIN_ZONE_CODES` codes."""
    # The counts never fall as the input widens (each step splits every code
    # interval in two), so the first width that suffices is the fix; there is
    # one: n = MAX_N needs 24 bits.
    return next(w for w in range(bits + 1, MAX_INPUT_BITS + 1)
                if min(zone_codes(cubic, w - 1).values()) >= MIN_ZONE_CODES)


def _zone_span(cubic, zone):
    return f"x >= {cubic.r:.6g}" if zone == "epicentre" else f"{cubic.l:.6g} <= x < {cubic.r:.6g}"


def undefined_metrics(cubic, input_bits):
    """The zone metrics of ``cubic`` that are undefined (n/a) at ``input_bits``,
    each with its reason.

    A metric of :data:`~cubispec.model.metrics.ZONE_METRICS` is undefined when
    its zone holds fewer than :data:`MIN_ZONE_CODES` input codes: it is then
    measured only next to the zone's ends, where the error is small whatever
    the datapath does. The unit is the same; only the number would mislead.

    Returns
    -------
    dict
        ``{metric: reason}``, empty when every metric is defined. The reason
        names the zone, its code count and the fewest ``input_bits`` that
        gives every zone of the material enough codes.
    """
    counts = zone_codes(cubic, input_bits - 1)
    out = {}
    for zone, count in counts.items():
        if count >= MIN_ZONE_CODES:
            continue
        reason = (f"the {zone} zone ({_zone_span(cubic, zone)}) holds {count} input code{'' if count == 1 else 's'} "
                  f"at input_bits = {input_bits}, fewer than the {MIN_ZONE_CODES} its error needs to mean "
                  f"something; input_bits >= {_fewest_input_bits(cubic, input_bits)} gives it enough")
        out.update(dict.fromkeys(ZONE_METRICS[zone], reason))
    return out


def undefined_lines(plan):
    """One line per material and zone whose metrics are undefined
    (:attr:`Plan.undefined`): what a command that builds the unit anyway says
    once on stderr."""
    lines = []
    for (name, cu), undefined in zip(plan.cubics, plan.undefined):
        by_reason = {}
        for metric, reason in undefined.items():
            by_reason.setdefault(reason, []).append(metric)
        for reason, metrics in by_reason.items():
            lines.append(f"{plan.scene.path}: material {name!r} (n = {cu.n:g}): {', '.join(metrics)} "
                         f"n/a: {reason}")
    return lines


def check_zone_codes(scene, cubics):
    """A :class:`SceneError` when a zone of a material of ``cubics``
    (``(name, Cubic)`` pairs) holds no input code at all at the scene's
    ``input_bits``: the unit could not mean anything there. The message
    names the material, the zone, its count and the smallest ``input_bits``
    that gives every zone of the material :data:`MIN_ZONE_CODES` codes. (A
    zone with a few codes, but fewer than that, is built with its metrics
    n/a: :func:`undefined_metrics`.)"""
    bits = scene.datapath["input_bits"]
    for name, cu in cubics:
        counts = zone_codes(cu, bits - 1)
        zone = min(counts, key=counts.get)
        if counts[zone] > 0:
            continue
        need = _fewest_input_bits(cu, bits)
        raise SceneError(f"{scene.path}: datapath.input_bits: material {name!r} (n = {cu.n:g}): the {zone} zone "
                         f"({_zone_span(cu, zone)}) must hold at least {MIN_ZONE_CODES} input codes for its error "
                         f"to mean something, not {counts[zone]} at input_bits = {bits}; fix: input_bits >= {need}")


def plan(scene, progress=None):
    """Fit, size and quantize a scene at its own widths: a :class:`Plan`, or
    a :class:`SceneError`.

    A scene with a ``[budget]`` is refused: the cheapest widths and structure
    that meet it are chosen by the cost of a plan's circuit, which only
    ``hw/`` knows (:func:`cubispec.hw.cost.plan_scene` plans every scene).
    ``progress`` also gets, once, a line per zone metric that is n/a
    (:func:`announce_undefined`).
    """
    if scene.budget and not scene.budget_checked:
        raise SceneError(f"{scene.path}: [budget]: choosing widths for a budget needs the circuit's cost; "
                         "plan the scene with cubispec.hw.cost.plan_scene")
    return announce_undefined(plan_widths(scene), progress)


def announce_undefined(plan, progress):
    """``plan``, after giving ``progress`` (``None``: silent) each of its
    :func:`undefined_lines`: what every planner says once."""
    if progress is not None:
        for line in undefined_lines(plan):
            progress(line)
    return plan


def plan_widths(scene):
    """The :class:`Plan` of ``scene`` at the widths it gives (or their
    defaults), whether or not it has a ``[budget]``: what the width search
    evaluates."""
    cubics = []
    for i, m in enumerate(scene.materials):
        try:
            cubics.append((m.name, fit(m.n, m.variant, q=m.q, g=m.g)))
        except ConfigError as e:
            raise SceneError(f"{scene.path}: material[{i}]: {e}") from None
    check_zone_codes(scene, cubics)
    cfg = datapath_config(scene, [cu for _, cu in cubics])
    try:
        rom = build_rom(cfg, cubics)
    except ConfigError as e:
        key = "datapath.coef_int" if scene.datapath["coef_int"] != "auto" else "datapath"
        raise SceneError(f"{scene.path}: {key}: {e}") from None
    return Plan(scene, tuple(cubics), cfg, rom)
