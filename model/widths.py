"""Widths for an error budget: the cheapest unit that meets it, shown minimal.

A scene's ``[budget]`` (``model/budget.py``) bounds the zone errors of every
material. :func:`search` chooses the ``*_frac`` keys of ``[datapath]``
(:func:`cubispec.model.budget.searched_keys`) and the structure (one of
:data:`cubispec.model.datapath.STRUCTURES`) so that

* every material meets every bound, *certified* by evaluating every input
  code ``0 .. 1.0`` with the numpy golden model (codes above 1.0 saturate to
  1.0 and add nothing);
* the configuration is the cheapest the search found, by the caller's cost
  (``analysis/widths.py`` passes DSP blocks, then register bits, then ROM bits,
  from the RTL's own structure);
* it is *one-bit minimal*: dropping one bit from any one searched key breaks
  the budget (or makes the configuration impossible), and the result says
  which material and metric each drop breaks.

This module uses numpy only; the cost function comes from the caller so that
the model does not depend on the RTL. ``docs/widths.md`` describes the search.

Infeasible budgets fail early with one line naming the material, the floor
and the fix: a bound below the float fit's own error (another variant), a
bound below the floor the input width sets (one input code step changes
``x**n`` by ``1 - (1 - 2**-f)**n`` at ``x = 1``, so an output that depends
only on the code is off by half of that for some real ``x`` the code stands
for: a wider input), or one that no structure meets even with generous widths.
"""

import hashlib
import math
from dataclasses import dataclass, field, replace

import numpy as np

from .baselines import exact
from .budget import METRICS, searched_keys
from .datapath import STRUCTURES
from .structures.segmented import SEGMENT_COUNTS
from .errors import ConfigError
from .fit import VARIANTS, fit
from .golden import check_int64, code_blocks, output_codes
from .metrics import code_errors, defined
from .quantize import build_rom
from .scene import DEFAULTS, MAX_INPUT_BITS, Plan, SceneError, datapath_config, plan_widths

__all__ = ["Requirement", "Drop", "StructureOutcome", "WidthChoice", "requirements", "input_floor",
           "measure", "violations", "fewest_bits", "search", "MAX_INPUT_BITS", "WIDTH_CAP"]

#: No searched key goes above this many bits.
WIDTH_CAP = 48


@dataclass(frozen=True)
class Requirement:
    """One bound on one material: ``metric <= threshold``.

    ``fit_error`` is the material's float fit's own error on the metric (the
    ideal cubic at the same input codes); ``floor`` the least error the input
    width allows (:func:`input_floor`).
    """

    material: str
    n: float
    metric: str
    term: str
    threshold: float
    fit_error: float
    floor: float

    def as_dict(self):
        return {"material": self.material, "n": self.n, "metric": self.metric, "budget": self.term,
                "threshold": self.threshold, "fit_error": self.fit_error, "input_floor": self.floor}


@dataclass(frozen=True)
class Drop:
    """The outcome of dropping one bit from one key of the chosen widths."""

    key: str
    value: int
    breaks: bool
    why: str

    def as_dict(self):
        return {"key": self.key, "from": self.value, "to": self.value - 1 if self.value > 0 else None,
                "breaks_budget": self.breaks, "why": self.why}


@dataclass(frozen=True)
class StructureOutcome:
    """What the search found for one structure."""

    structure: str
    status: str              # "chosen", "feasible", "infeasible", "unavailable"
    widths: dict | None
    cost: dict | None
    note: str

    def as_dict(self):
        return {"structure": self.structure, "status": self.status, "widths": self.widths,
                "cost": self.cost, "note": self.note}


@dataclass(frozen=True)
class WidthChoice:
    """The result of :func:`search`.

    Attributes
    ----------
    plan : Plan
        The chosen unit, ready for ``hw/`` (the ``datapath`` table of its
        ``scene`` holds the chosen widths and the chosen structure).
    structure : str
    widths : dict
        The chosen value of every searched key.
    fixed : dict
        Searched keys the structure does not use (left at their defaults).
    cost : dict
        The cost facts of the chosen unit (from the caller's cost function).
    requirements : tuple of Requirement
    errors : tuple of dict
        Per material, its :class:`~cubispec.model.metrics.ZoneErrors` as a dict,
        measured at every input code (the certificate). A metric that is n/a
        (``plan.undefined``) has its measured value here, ``None`` in
        :meth:`as_dict`.
    drops : tuple of Drop
        One per searched key: dropping one bit breaks the budget.
    structures : tuple of StructureOutcome
    evaluations : int
        Configurations evaluated (every input code of every material each).
    """

    plan: Plan
    structure: str
    widths: dict
    fixed: dict
    cost: dict
    requirements: tuple
    errors: tuple
    drops: tuple
    structures: tuple
    evaluations: int = 0
    keys: tuple = field(default=())

    def as_dict(self):
        cfg = self.plan.cfg
        return {
            "scene": self.plan.scene.path,
            "structure": self.structure,
            "widths": dict(self.widths),
            "unused_keys": dict(self.fixed),
            "datapath": cfg.describe(),
            "cost": dict(self.cost),
            "requirements": [r.as_dict() for r in self.requirements],
            "materials": [{"name": name, "n": cu.n, "errors": defined(e, na), "undefined": dict(na)}
                          for (name, cu), e, na in zip(self.plan.cubics, self.errors, self.plan.undefined)],
            "minimal": [d.as_dict() for d in self.drops],
            "structures": [s.as_dict() for s in self.structures],
            "evaluations": self.evaluations,
        }


# -- measuring --------------------------------------------------------------
def measure(plan):
    """Per material, the :class:`ZoneErrors` of the unit at every input code
    ``0 .. 1.0`` (numpy golden model; :class:`ConfigError` if the
    configuration does not fit int64), and a digest of all output codes."""
    cfg, rom = plan.cfg, plan.rom
    check_int64(cfg)
    digest = hashlib.sha256()
    out = [code_errors(cfg, rom, i, cubic.n, cubic.r, cubic.l, digest=digest)[0]
           for i, (_, cubic) in enumerate(plan.cubics)]
    return out, digest.hexdigest()


def _float_errors(cubic, cfg):
    return code_errors(cfg, None, None, cubic.n, cubic.r, cubic.l, ideal=cubic.unit)[1]


def input_floor(n, r, l, frac_bits, metric):
    """The least ``metric`` error any unit with a ``frac_bits``-fraction input
    can have against ``x**n`` of the real ``x`` its codes stand for: half the
    largest change of ``x**n`` (relative, for ``epicentre_rel``) over one
    input code step in the metric's zone. Returns ``(floor, x, step)``."""
    h = 2.0 ** -frac_bits

    def step_rel(x):                      # (x^n - (x - h)^n) / x^n
        return -math.expm1(n * math.log1p(-h / x))

    if metric == "total_abs":
        s = step_rel(1.0)
        return s / 2, 1.0, s
    k = math.ceil(r / h)
    if metric == "epicentre_rel":
        x = min(k * h, 1.0)
        s = step_rel(x)
        return s / 2, x, s
    x = (k - 1) * h                        # largest code below r
    if x < max(l, h):
        return 0.0, x, 0.0
    s = x ** n * step_rel(x)
    return s / 2, x, s


def requirements(plan, budget):
    """The :class:`Requirement` list of ``plan``'s materials for ``budget``
    (a :class:`~cubispec.model.budget.Budget`)."""
    cfg = plan.cfg
    ulp = 1.0 / cfg.out.one
    reqs = []
    for name, cubic in plan.cubics:
        fe = _float_errors(cubic, cfg).as_dict()
        for metric in METRICS:
            term = budget.get(metric)
            if term is None:
                continue
            floor, _, _ = input_floor(cubic.n, cubic.r, cubic.l, cfg.x.frac_bits, metric)
            reqs.append(Requirement(name, cubic.n, metric, str(term), term.threshold(ulp, fe[metric]),
                                    fe[metric], floor))
    return tuple(reqs)


def violations(errors, reqs, names):
    """``(excess, failures)``: the largest ``error / threshold`` over the
    requirements (NaN errors, zones without a code, count as met) and the
    failing ``(requirement, error)`` pairs, worst first."""
    index = {name: i for i, name in enumerate(names)}
    worst, fails = 0.0, []
    for req in reqs:
        e = errors[index[req.material]].as_dict()[req.metric]
        if not math.isfinite(e):
            continue
        ratio = e / req.threshold if req.threshold > 0 else (math.inf if e > 0 else 0.0)
        worst = max(worst, ratio)
        if e > req.threshold:
            fails.append((ratio, req, e))
    fails.sort(key=lambda t: -t[0])
    return worst, [(req, e) for _, req, e in fails]


def _fail_text(req, e):
    return f"{req.material} {req.metric} {e:.5g} > {req.threshold:.5g}"


# -- one width at a time --------------------------------------------------------
def fewest_bits(meets, start, lo=0, hi=WIDTH_CAP):
    """The fewest bits ``b`` in ``lo .. hi`` for which ``meets(b)`` holds,
    walked to from the estimate ``start``: down while one bit less still
    meets, else up until one meets.

    For a ``meets`` that holds from some width on (one more bit never
    breaks it) this is that width, found in at most ``|start - b| + 2``
    calls of ``meets``: a good estimate makes it cheap.

    Parameters
    ----------
    meets : callable
        ``meets(bits) -> bool``.
    start : int
        The first width tried (clamped to ``lo .. hi``).
    lo : int
    hi : int or None
        The widest width tried (``None``: no limit; then some width must meet).

    Returns
    -------
    int or None
        ``None`` when no width up to ``hi`` meets.
    """
    bits = max(start, lo) if hi is None else min(max(start, lo), hi)
    if meets(bits):
        while bits > lo and meets(bits - 1):
            bits -= 1
        return bits
    while hi is None or bits < hi:
        bits += 1
        if meets(bits):
            return bits
    return None


# -- feasibility before searching ---------------------------------------------
def _variant_errors(spec, cfg, metric):
    out = []
    for v in VARIANTS:
        if v == spec.variant:
            continue
        try:
            cu = fit(spec.n, v) if v == "tuned" else fit(spec.n, v, q=spec.q, g=spec.g)
        except ConfigError:
            continue
        out.append((_float_errors(cu, cfg).as_dict()[metric], v))
    return sorted(out)


def _precheck(scene, plan, reqs, fit=True):
    """Refuse an infeasible budget (``fit``: also a bound below the float
    fit's own error, which only the structures that evaluate the material's
    cubic must meet)."""
    cfg = plan.cfg
    specs = {m.name: m for m in scene.materials}
    cubics = dict(plan.cubics)
    f = cfg.x.frac_bits
    for req in reqs:
        where = f"{scene.path}: budget.{req.metric}: material {req.material!r} (n = {req.n:g})"
        if fit and math.isfinite(req.fit_error) and req.fit_error > req.threshold:
            others = _variant_errors(specs[req.material], cfg, req.metric)
            good = [f"variant {v!r} ({e:.4g})" for e, v in others if e <= req.threshold]
            fix = (" or ".join(good[:2]) if good else
                   f"a budget >= {req.fit_error:.4g} (no variant reaches {req.threshold:.4g}"
                   + (f"; the best other variant, {others[0][1]!r}, has {others[0][0]:.4g})" if others else ")"))
            raise SceneError(f"{where}: the bound {req.threshold:.4g} is below the float fit's own error "
                             f"{req.fit_error:.4g} (variant {cubics[req.material].variant!r}); fix: {fix}")
        if req.floor > req.threshold:
            cu = cubics[req.material]
            _, xs, step = input_floor(cu.n, cu.r, cu.l, f, req.metric)
            wider = fewest_bits(lambda w: input_floor(cu.n, cu.r, cu.l, w - 1, req.metric)[0] <= req.threshold,
                                cfg.x.width + 1, lo=cfg.x.width + 1, hi=MAX_INPUT_BITS)
            fix = (f"input_bits >= {wider}" if wider is not None
                   else f"a budget >= {req.floor:.4g} (no input up to {MAX_INPUT_BITS} bits reaches it)")
            raise SceneError(f"{where}: the bound {req.threshold:.4g} is below the floor {req.floor:.4g} that "
                             f"the {cfg.x.width}-bit input sets (one input step at x = {xs:.6g} changes x^n by "
                             f"{step:.4g}{' relative' if req.metric == 'epicentre_rel' else ''}); fix: {fix}")


# -- the search ---------------------------------------------------------------
class _Codes:
    """The input codes ``0 .. 1.0`` of a search and, per material, ``x**n``
    of their values, computed once for every configuration the search
    evaluates (the input width never changes), with the codes of each zone.

    The values are those :func:`~cubispec.model.metrics.code_errors`
    computes (the same expressions, element by element), so a maximum over
    them is the :class:`ZoneErrors` maximum, bit for bit. They are kept while
    there are at most :data:`KEEP_CODES` codes per material; beyond that
    they are computed again, block by block, for each configuration.
    """

    #: Codes per material whose references stay in memory (8 bytes each).
    KEEP_CODES = 1 << 24

    def __init__(self, cfg, cubics):
        self.one, self.full = cfg.x_sat.one, cfg.out.one
        self.cfg = cfg
        self.n = [cu.n for cu in cubics]
        self.keep = self.one + 1 <= self.KEEP_CODES
        if self.keep:
            self.x = np.arange(self.one + 1, dtype=np.int64) / self.one
            self.ref = [exact(self.x, n) for n in self.n]
        # A zone is a run of codes (their values increase with them): it
        # starts at the first code whose value reaches its bound.
        self.zones = [(min(i_l, i_r), i_r) for i_l, i_r in
                      ((self._first(cu.l), self._first(cu.r)) for cu in cubics)]

    def matches(self, cfg, cubics):
        """Whether these codes serve a unit of ``cfg`` with ``cubics``."""
        return (cfg.x_sat.one, cfg.out.one, [cu.n for cu in cubics]) == (self.one, self.full, self.n)

    def _first(self, bound):
        if self.keep:
            return int(np.searchsorted(self.x, bound, side="left"))
        return _first_at_least(self.one, bound)

    def blocks(self, material):
        """``(codes, ref)`` blocks over every code ``0 .. 1.0``."""
        for codes in code_blocks(self.cfg):
            if self.keep:
                yield codes, self.ref[material][codes[0]:codes[-1] + 1]
            else:
                yield codes, exact(codes / self.one, self.n[material])

    def at(self, material, codes):
        """The references at the sorted codes ``codes``."""
        return self.ref[material][codes] if self.keep else exact(codes / self.one, self.n[material])


def _first_at_least(one, bound):
    """The first code whose value ``code / one`` (float64) is ``>= bound``."""
    k = min(one + 1, max(0, math.ceil(bound * one)))
    while k > 0 and (k - 1) / one >= bound:
        k -= 1
    while k <= one and k / one < bound:
        k += 1
    return k


class _MaxErrors:
    """The maxima of :class:`~cubispec.model.metrics.ZoneErrors` (NaN for a
    zone without a code): all a budget bounds (:data:`METRICS`)."""

    __slots__ = ("values", "where")

    def __init__(self, values, where):
        self.values = values          # metric -> maximum
        self.where = where            # metric -> code of the maximum (None: empty zone)

    def as_dict(self):
        return dict(self.values)


def _max_errors(plan, codes, material, codes_at=None):
    """The :class:`_MaxErrors` of ``material`` at every code (``codes_at``
    ``None``) or at the sorted codes ``codes_at`` only (then a lower bound of
    each maximum: the maxima of a subset)."""
    cfg, rom = plan.cfg, plan.rom
    lo_z, hi_z = codes.zones[material]
    best = {k: (-math.inf, None) for k in ("epicentre_abs", "epicentre_rel", "blooming_abs", "total_abs")}

    def take(key, values, at):
        if values.size:
            i = int(np.argmax(values))
            if values[i] > best[key][0]:
                best[key] = (float(values[i]), int(at[i]))

    parts = codes.blocks(material) if codes_at is None else [(codes_at, codes.at(material, codes_at))]
    for c, ref in parts:
        y = output_codes(cfg, rom, material, c) / codes.full
        err = np.abs(y - ref)
        # The zones as slices of the block: its codes are sorted.
        e0, b0 = (int(np.searchsorted(c, t, side="left")) for t in (hi_z, lo_z))
        take("total_abs", err, c)
        take("epicentre_abs", err[e0:], c[e0:])
        take("epicentre_rel", err[e0:] / ref[e0:], c[e0:])
        take("blooming_abs", err[b0:e0], c[b0:e0])
    return _MaxErrors({k: (v if v > -math.inf else math.nan) for k, (v, _) in best.items()},
                      {k: w for k, (_, w) in best.items()})


class _Record:
    """One configuration's evaluation, computed as far as it is asked.

    Keys, as a mapping: ``ok``, ``excess``, ``fails``, ``cost`` (key tuple),
    ``facts``, ``digest``, ``errors`` or ``error`` (why the configuration is
    impossible). Each has the value that evaluating every input code of
    every material gives; ``ok`` is first decided on the space's deciding
    codes (:meth:`_Space.deciding_codes`): a budget bounds maxima, so a bound
    broken there is broken on every code, and only a configuration that
    passes them (or whose exact excess is asked for) is evaluated on every
    code.
    """

    def __init__(self, space, p):
        self.space, self.p = space, p
        self.values = {}
        self.screened = None            # True: fails on the deciding codes
        self.plan = None

    def _impossible(self, e):
        self.values = {"ok": False, "excess": math.inf, "fails": [], "cost": None, "facts": None,
                       "digest": None, "errors": None, "error": str(e)}

    def _planned(self):
        """The plan (``None`` if impossible: then every value is set)."""
        if self.plan is None and "error" not in self.values:
            try:
                plan = self.space.plan_for(dict(zip(self.space.keys, self.p)))
                check_int64(plan.cfg)
            except ConfigError as e:
                self._impossible(e)
            else:
                self.plan = plan
        return self.plan

    def _cost(self):
        if "cost" not in self.values and self._planned() is not None:
            try:
                key, facts = self.space.cost(self.plan)
            except ConfigError as e:
                self._impossible(e)
            else:
                self.values.update(cost=tuple(key), facts=facts, error=None)

    def _full(self):
        self._cost()
        if "excess" in self.values:
            return
        space = self.space
        errors = [_max_errors(self.plan, space.codes, i) for i in range(len(space.names))]
        excess, fails = violations(errors, space.reqs, space.names)
        self.values.update(ok=not fails, excess=excess, fails=fails, errors=errors)
        space.learn(errors)

    def _screen(self):
        """Whether a bound is broken on the deciding codes (then ``ok`` is False)."""
        if self.screened is None:
            space = self.space
            if self._planned() is None:
                self.screened = True
                return True
            errors = [_max_errors(self.plan, space.codes, i, codes_at=space.deciding_codes(i))
                      for i in range(len(space.names))]
            self.screened = bool(violations(errors, space.reqs, space.names)[1])
            space.screened += self.screened
        return self.screened

    def __getitem__(self, key):
        if key not in self.values:
            if key == "ok" and self._screen():
                return False
            if key == "digest":
                self._cost()
                if "digest" not in self.values:
                    self.values["digest"] = _digest(self.plan)
            elif key in ("cost", "facts", "error"):
                self._cost()
            if key not in self.values:
                self._full()
        return self.values[key]


def _digest(plan):
    """The digest :func:`measure` gives: every output code, in code order."""
    digest = hashlib.sha256()
    for i in range(len(plan.rom)):
        for codes in code_blocks(plan.cfg):
            digest.update(np.ascontiguousarray(output_codes(plan.cfg, plan.rom, i, codes)).tobytes())
    return digest.hexdigest()


class _Space:
    """Evaluations of one structure's configurations, memoised by widths.

    ``codes`` (a :class:`_Codes`) is shared by the structures of one search.
    """

    #: Deciding codes per material: a stride over every code, at most this many.
    SAMPLE = 1 << 12

    def __init__(self, scene, keys, reqs, cost, progress, codes=None):
        self.scene, self.keys, self.reqs, self.cost = scene, keys, reqs, cost
        self.progress = progress
        self.cache = {}
        self.costs = {}
        base = plan_widths(scene)
        self.cubics = base.cubics
        self.names = [name for name, _ in base.cubics]
        self.fast = True
        probe = self._fast_plan(scene)
        self.fast = probe.cfg == base.cfg and probe.rom == base.rom
        cubics = [cu for _, cu in base.cubics]
        self.codes = codes if codes is not None and codes.matches(base.cfg, cubics) else _Codes(base.cfg, cubics)
        self.screened = 0
        one = self.codes.one
        stride = max(1, (one + 1) // self.SAMPLE)
        self._fixed = []
        for lo, hi in self.codes.zones:
            edges = [0, one, lo, hi, max(lo - 1, 0), max(hi - 1, 0), min(hi + 1, one)]
            self._fixed.append(np.union1d(np.arange(0, one + 1, stride, dtype=np.int64),
                                          np.array(edges, dtype=np.int64)))
        self._peaks = [set() for _ in self.names]
        self._deciding = [None] * len(self.names)

    def learn(self, errors):
        """Add the codes where a full evaluation's errors peaked (and their
        neighbours) to the deciding codes: the next configurations tend to
        break their bounds there first."""
        one = self.codes.one
        for i, e in enumerate(errors):
            for at in e.where.values():
                if at is not None:
                    new = {c for c in (at - 1, at, at + 1) if 0 <= c <= one} - self._peaks[i]
                    if new:
                        self._peaks[i] |= new
                        self._deciding[i] = None

    def deciding_codes(self, material):
        """The sorted codes a configuration is screened on: a stride over
        every code, the zone edges, and where earlier evaluations peaked."""
        if self._deciding[material] is None:
            peaks = np.fromiter(self._peaks[material], dtype=np.int64)
            self._deciding[material] = np.union1d(self._fixed[material], peaks)
        return self._deciding[material]

    def _fast_plan(self, scene):
        cfg = datapath_config(scene, [cu for _, cu in self.cubics])
        return Plan(scene, self.cubics, cfg, build_rom(cfg, self.cubics))

    def scene_for(self, widths):
        return replace(self.scene, datapath={**self.scene.datapath, **widths})

    def plan_for(self, widths):
        s = self.scene_for(widths)
        return self._fast_plan(s) if self.fast else plan_widths(s)

    def cost_of(self, p):
        """The cost key of widths ``p`` without measuring errors (``None`` if impossible)."""
        if p in self.cache:
            return self.cache[p]["cost"]
        if p not in self.costs:
            try:
                self.costs[p] = tuple(self.cost(self.plan_for(dict(zip(self.keys, p))))[0])
            except ConfigError:
                self.costs[p] = None
        return self.costs[p]

    def __call__(self, p):
        """``p``: tuple of values of ``keys``. Returns the configuration's
        :class:`_Record` (a mapping: ``ok``, ``excess``, ``fails``, ``cost``
        (key tuple), ``facts``, ``digest``, ``errors`` or ``error``, why the
        configuration is impossible), evaluated as far as its keys are read."""
        if p in self.cache:
            return self.cache[p]
        r = _Record(self, p)
        self.cache[p] = r
        if self.progress and len(self.cache) % 10 == 0:
            self.progress(f"widths: {self.scene.datapath['structure']}: {len(self.cache)} configurations evaluated")
        return r


def _generous(space):
    """Wide widths that the numpy golden model can still evaluate: the
    defaults, lowered until int64 holds them, then raised one bit at a time,
    key by key in turn, while it still does (each at most :data:`WIDTH_CAP`)."""
    keys = space.keys
    p = [DEFAULTS["datapath"][k] for k in keys]
    while not _fits(space, p):
        if not any(p):
            return None
        j = max(range(len(p)), key=lambda t: (p[t], -t))
        p[j] -= 1
    grown = True
    while grown:
        grown = False
        for j in range(len(p)):
            if p[j] >= WIDTH_CAP:
                continue
            p[j] += 1
            if _fits(space, p):
                grown = True
            else:
                p[j] -= 1
    return tuple(p)


def _fits(space, p):
    try:
        check_int64(space.plan_for(dict(zip(space.keys, p))).cfg)
        return True
    except ConfigError:
        return False


def _with(p, j, v):
    q = list(p)
    q[j] = v
    return tuple(q)


def _grow(space, p, active, g, frozen=()):
    """Add one bit at a time (the one that brings the worst error nearest its
    bound; the cheapest once one meets it) until the budget holds; ``None``
    if it does not hold even with every free key at ``g``."""
    free = [j for j in active if j not in frozen]
    while not space(p)["ok"]:
        cands = [_with(p, j, p[j] + 1) for j in free if p[j] < g[j]]
        if not cands:
            return None
        evals = [(c, space(c)) for c in cands]
        ok = [(r["cost"], c) for c, r in evals if r["ok"]]
        if ok:
            p = min(ok)[1]
        else:
            p = min(evals, key=lambda t: (t[1]["excess"], t[1]["cost"] or (math.inf,)))[0]
    return p


def _descend(space, p, active):
    """Drop one bit at a time (the one that saves most) while the budget
    holds: the result is one-bit minimal."""
    while True:
        ok = []
        for j in active:
            if p[j] > 0:
                c = _with(p, j, p[j] - 1)
                r = space(c)
                if r["ok"]:
                    ok.append((r["cost"], r["excess"], c))
        if not ok:
            return p
        p = min(ok)[2]


def _jump(space, p, active, g):
    """Cross cost steps that one-bit moves cannot: for each key, the largest
    value below the current one that lowers the first cost component (a DSP
    block, for the usual cost), the other keys grown to meet the budget again,
    then one-bit descent; kept when the whole cost is lower."""
    improved = True
    while improved:
        improved = False
        cur = space(p)["cost"]
        for j in active:
            target = None
            for v in range(p[j] - 1, -1, -1):
                c = space.cost_of(_with(p, j, v))
                if c is not None and c[0] < cur[0]:
                    target = _with(p, j, v)
                    break
            if target is None:
                continue
            widest = tuple(target[i] if i == j else max(target[i], g[i]) for i in range(len(p)))
            if not space(widest)["ok"]:          # hopeless: not even with the others generous
                continue
            q = _grow(space, target, active, g, frozen=(j,))
            if q is None:
                continue
            q = _descend(space, q, active)
            if space(q)["cost"] < cur:
                p, improved = q, True
                break
    return p


def _search_structure(space):
    """``(outcome fields)`` for one structure: the 1-bit-minimal widths, or why none."""
    g = _generous(space)
    if g is None:
        return None, None, "no widths fit the int64 golden model at this input width", {}
    top = space(g)
    if not top["ok"]:
        if top["error"]:
            return None, g, f"impossible even at generous widths: {top['error']}", {}
        return None, g, "fails even at generous widths (" + dict_text(space.keys, g) + "): " + \
            "; ".join(_fail_text(r, e) for r, e in top["fails"][:2]), {"top": top}
    # Keys this structure does not use: no output and no cost changes at 0.
    unused = {}
    for j, k in enumerate(space.keys):
        r = space(_with(g, j, 0))
        if r["cost"] == top["cost"] and r["digest"] == top["digest"]:
            unused[k] = j
    active = [j for j in range(len(g)) if space.keys[j] not in unused]
    base = list(g)
    for k in unused:
        base[space.keys.index(k)] = DEFAULTS["datapath"][k]
    base = tuple(base)

    # Lower bound of each key with the others generous (binary search).
    lb = list(base)
    for j in active:
        lo, hi = 0, g[j]
        while lo < hi:
            mid = (lo + hi) // 2
            if space(_with(base, j, mid))["ok"]:
                hi = mid
            else:
                lo = mid + 1
        lb[j] = lo
    p = _descend(space, _grow(space, tuple(lb), active, g) or g, active)
    p = _jump(space, p, active, g)
    return p, g, "", {"unused": unused, "active": active}


def dict_text(keys, p):
    return ", ".join(f"{k} = {v}" for k, v in zip(keys, p))


def search(scene, cost, structures=None, progress=None):
    """The cheapest configuration meeting ``scene``'s budget.

    Parameters
    ----------
    scene : Scene
        With a ``[budget]`` bounding at least one metric.
    cost : callable
        ``cost(plan) -> (key, facts)``: a tuple to minimise and a JSON-ready
        dictionary; raises :class:`ConfigError` when the structure cannot be
        built.
    structures : sequence of str, optional
        The structures to try (default: all of :data:`STRUCTURES`).
    progress : callable, optional
        Called with short progress lines.

    Returns
    -------
    WidthChoice

    Raises
    ------
    SceneError
        A scene :func:`~cubispec.model.scene.plan_widths` refuses at its own
        widths (such as an input with no code in a zone: the search never
        changes ``input_bits``), no budget, a bound on a metric that is n/a
        at the scene's input width (:func:`~cubispec.model.scene.undefined_metrics`),
        or an infeasible budget (the message names the material, the floor and the fix).
    """
    # The scene's own plan first: a scene it refuses (too few input codes in
    # a zone, say) gets the refusal every other command gives it.
    base_plan = plan_widths(scene)
    budget = scene.budget
    if not budget:
        raise SceneError(f"{scene.path}: budget: the scene gives no [budget] bound")
    # A zone with too few input codes leaves its metrics undefined (n/a): no
    # widths can be shown to meet a bound on one.
    for (name, cu), undefined in zip(base_plan.cubics, base_plan.undefined):
        for metric in budget:
            if metric in undefined:
                raise SceneError(f"{scene.path}: budget.{metric}: material {name!r} (n = {cu.n:g}): the width search "
                                 f"cannot meet a bound on {metric}, which is n/a: {undefined[metric]}")
    keys = searched_keys(DEFAULTS["datapath"])
    given = structures is not None
    structures = tuple(STRUCTURES if structures is None else structures)
    reqs = requirements(base_plan, budget)
    if not given and any(math.isfinite(r.fit_error) and r.fit_error > r.threshold for r in reqs):
        # No one-cubic structure can meet a bound below its fit's error: the
        # segmented structure (a cubic per segment) is the one that can,
        # unless the input floor rules it out too (then the one-cubic refusal
        # below says why).
        try:
            _precheck(scene, base_plan, reqs, fit=False)
            structures = ("segmented",)
        except SceneError:
            pass
    _precheck(scene, base_plan, reqs, fit="segmented" not in structures)

    outcomes, best, failed = [], None, []
    total_evals = 0
    codes = _Codes(base_plan.cfg, [cu for _, cu in base_plan.cubics])

    def search_structures(structures):
        nonlocal best, total_evals
        for s, segments in ((s, S) for s in structures for S in (SEGMENT_COUNTS if s == "segmented" else (None,))):
            label = s if segments is None else f"{s} ({segments} segments)"
            if progress:
                progress(f"widths: searching structure {label}")
            s_scene = replace(scene, datapath={**scene.datapath, "structure": s,
                                               **({} if segments is None else {"segments": segments})})
            try:
                space = _Space(s_scene, keys, reqs, cost, progress, codes)
                cost(plan_widths(s_scene))          # can the RTL build (and cost) it at all?
            except ConfigError as e:
                outcomes.append([label, "unavailable", None, None, str(e)])
                continue
            p, g, why, info = _search_structure(space)
            total_evals += len(space.cache)
            if p is None:
                outcomes.append([label, "infeasible", None, None, why])
                if "top" in info:
                    failed.append((info["top"]["excess"], s, g, info["top"]))
                continue
            r = space(p)
            widths = dict(zip(keys, p))
            outcomes.append([label, "feasible", {k: widths[k] for k in keys if k not in info["unused"]},
                             r["facts"], f"cost {r['cost']}"])
            cand = (r["cost"], len(outcomes) - 1, s, space, p, info)
            if best is None or cand[0] < best[0]:
                best = cand

    search_structures(structures)
    if best is None and not given and "segmented" not in structures:
        # Every one-cubic structure failed at generous widths, though its float
        # fit alone was within the bound (the output rounding took the rest):
        # the segmented structure may still meet it.
        try:
            _precheck(scene, base_plan, reqs, fit=False)
        except SceneError:
            pass
        else:
            search_structures(("segmented",))
    if best is None:
        if failed:
            _, s, g, top = min(failed, key=lambda t: t[0])
            req, e = top["fails"][0]
            ulp = 1.0 / base_plan.cfg.out.one
            raise SceneError(
                f"{scene.path}: budget.{req.metric}: material {req.material!r} (n = {req.n:g}): even at generous "
                f"widths ({dict_text(keys, g)}, structure {s}) the unit's error is {e:.7g} > {req.threshold:.7g} "
                f"(float fit {req.fit_error:.7g}, output ulp {ulp:.3g}; the output rounding alone adds up to half "
                f"an ulp); fix: more output_bits or a budget >= {e:.7g}")
        raise SceneError(f"{scene.path}: budget: no structure can be built and evaluated ("
                         + "; ".join(f"{o[0]}: {o[4]}" for o in outcomes) + ")")

    cost_key, idx, s, space, p, info = best
    outcomes[idx][1] = "chosen"
    for o in outcomes:
        if o[1] == "chosen":
            o[4] = f"cheapest: cost {cost_key}"
    chosen = space(p)
    widths = dict(zip(keys, p))
    plan = plan_widths(space.scene_for(widths))
    errors, digest = measure(plan)           # the certificate, from a fresh plan
    if digest != chosen["digest"]:
        raise AssertionError("the chosen configuration's outputs changed when re-planned")
    excess, fails = violations(errors, reqs, space.names)
    if fails:
        raise AssertionError("the certified configuration misses the budget: " + _fail_text(*fails[0]))
    drops = []
    for j, k in enumerate(keys):
        if k in info["unused"]:
            continue
        if p[j] == 0:
            drops.append(Drop(k, 0, True, "at 0 bits: nothing to drop"))
            continue
        r = space(_with(p, j, p[j] - 1))
        if r["error"]:
            drops.append(Drop(k, p[j], True, f"impossible: {r['error']}"))
        elif r["fails"]:
            drops.append(Drop(k, p[j], True, "breaks " + _fail_text(*r["fails"][0])))
        else:
            drops.append(Drop(k, p[j], False, "still meets the budget"))
    fixed = {k: DEFAULTS["datapath"][k] for k in info["unused"]}
    return WidthChoice(
        plan=plan, structure=s, widths={k: widths[k] for k in keys if k not in info["unused"]},
        fixed=fixed, cost=chosen["facts"], requirements=reqs,
        errors=tuple(e.as_dict() for e in errors), drops=tuple(drops),
        structures=tuple(StructureOutcome(*o) for o in outcomes), evaluations=total_evals, keys=keys)
