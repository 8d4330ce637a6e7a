"""``segmented``: a cubic per segment of ``z = (1 - x) 2^k``, per material, from a table.

``docs/fixed-point.md``, "The segmented structure, step by step". The
material's word holds its cutoff and shift ``k`` (as in the shifted basis,
:mod:`.shifted`); ``z = min((1 - x) 2^k, 1)`` is cut into ``S = 2^s`` equal
segments (``cfg.segments``): the top ``s`` fractional bits of ``z`` are the
segment ``j`` and the rest the local coordinate ``t`` in [0, 1]. A table of
``materials * S`` words holds, per (material, segment), the codes ``a, b, c,
d`` of a cubic in ``u = t 2^-m`` (``m`` from ``S``, :func:`t_scale`), each
segment fitted minimax against ``x^n`` (:func:`segment_fit`); the Horner steps
of :class:`~.horner.Horner` (their formats by its interval rule) evaluate
``((a u + b) u + c) u``, and the constant ``d`` is added before the clamp.
"""

from fractions import Fraction
from functools import lru_cache
from math import ceil, cos, log, pi

import numpy as np

from ..errors import ConfigError
from ..fixedpoint import Format, mul_round, rescale, shift_round
from ..rom import MaterialCodes
from .base import coefficient_codes, wrap_format
from .shifted import Shifted, shift_for_cutoff

__all__ = ["Segmented", "SEGMENTED", "SEGMENT_COUNTS", "t_scale", "segment_fit", "segmented_cutoff", "TABLE_FIELDS"]

#: The fields of a table word, LSB first: the coefficients of ``u^3, u^2,
#: u`` and the constant, all signed.
TABLE_FIELDS = ("a", "b", "c", "d")

#: The segment counts the width search (``model/widths.py``) tries.
SEGMENT_COUNTS = (8, 16, 32, 64)

#: Samples of a segment in the Remez exchange of :func:`segment_fit`.
_FIT_POINTS = 1025


def t_scale(segments):
    """``m``: the table's coefficients are of ``u = t 2^-m``, so that with
    ``S = 2^s`` segments the coefficient of ``u^i`` is about ``(lambda /
    16)^i / i!`` (``lambda = n 2^-k`` is below 24 at 16 output bits): O(1)
    whatever ``S``, no leading zero bits in the table. ``m = max(0, s - 4)``."""
    return max(0, segments.bit_length() - 1 - 4)


def segmented_cutoff(n, x_format, out_format):
    """The smallest saturated input code whose ``x^n`` is at least half an
    output ulp (``2^-(out.frac_bits + 1)``): below it ``x^n`` rounds to 0."""
    one = 1 << x_format.frac_bits
    level = -(out_format.frac_bits + 1) * log(2.0)

    def reaches(code):
        return code > 0 and n * log(code / one) >= level
    code = min(one, max(0, ceil(one * 2.0 ** (-(out_format.frac_bits + 1) / n))))
    while code > 0 and reaches(code - 1):
        code -= 1
    while code < one and not reaches(code):
        code += 1
    return code


def _target(n, w):
    """``x^n`` at ``x = 1 - w``, accurate near ``x = 1``."""
    with np.errstate(divide="ignore"):
        return np.exp(n * np.log1p(-w))


@lru_cache(maxsize=4096)
def segment_fit(n, shift, segments, j):
    """The minimax cubic ``c0 + c1 t + c2 t^2 + c3 t^3`` of ``x^n`` over
    segment ``j`` (``x = 1 - (j + t) / (S 2^k)``, ``t`` in [0, 1]): a
    discrete Remez exchange (five references, one exchanged per round) on
    :data:`_FIT_POINTS` equally spaced ``t``, from the Chebyshev extrema.
    Returns ``((c0, c1, c2, c3), error)`` in float64."""
    t = np.linspace(0.0, 1.0, _FIT_POINTS)
    g = _target(n, (j + t) / (segments * 2.0 ** shift))
    V = np.vander(t, 4, increasing=True)
    refs = sorted({int(round((1 - cos(pi * i / 4)) / 2 * (_FIT_POINTS - 1))) for i in range(5)})
    sgn = np.array([(-1.0) ** i for i in range(5)])
    best = None
    for _ in range(60):
        M = np.column_stack([V[refs], sgn])
        sol = np.linalg.solve(M, g[refs])
        coef, level = sol[:4], abs(sol[4])
        e = g - V @ coef
        k = int(np.argmax(np.abs(e)))
        emax = float(abs(e[k]))
        if best is None or emax < best[1]:
            best = (tuple(float(c) for c in coef), emax)
        if emax <= level * (1 + 1e-9) + 1e-300 or k in refs:
            break
        se, sk = np.sign(e[refs]), np.sign(e[k])
        if k < refs[0]:
            refs = [k] + refs[1:] if sk == se[0] else [k] + refs[:-1]
        elif k > refs[-1]:
            refs = refs[:-1] + [k] if sk == se[-1] else refs[1:] + [k]
        else:
            i = max(i for i in range(5) if refs[i] < k)
            if se[i] == sk:
                refs[i] = k
            else:
                refs[i + 1] = k
        refs = sorted(refs)
    return best


def _segment_values(n, shift, segments):
    """Per segment ``{"a", "b", "c", "d": value}``: the coefficients of
    ``u^3, u^2, u`` and the constant (``u = t 2^-m``)."""
    m = t_scale(segments)
    out = []
    for j in range(segments):
        (c0, c1, c2, c3), _ = segment_fit(float(n), shift, segments, j)
        out.append({"a": Fraction(c3) * (1 << (3 * m)), "b": Fraction(c2) * (1 << (2 * m)),
                    "c": Fraction(c1) * (1 << m), "d": Fraction(c0)})
    return out


class Segmented(Shifted):
    """The segmented structure: the Horner steps in ``u``, the local
    coordinate of ``z``'s segment, with the segment's coefficients, plus its
    constant ``d``."""

    name = "segmented"
    docs = "docs/fixed-point.md#the-segmented-structure-step-by-step"
    formula = "y = clamp(d + c u + b u^2 + a u^3), (a, b, c, d) per segment of z = (1 - x) 2^k"
    title = "segmented"
    t_name = "u"
    plus_one = False
    # The width search does not choose a segment count yet: it searches the
    # other structures only (model.datapath.STRUCTURES).
    searched = False

    # -- segments and the factor ------------------------------------------------------
    def segment_bits(self, cfg):
        """``s``: ``cfg.segments = 2^s``."""
        return cfg.segments.bit_length() - 1

    def t_format(self, cfg):
        """``t``'s code: ``UQ1.tb``, ``tb = min(xf - s, x2.frac_bits)``: the
        segment's low bits of ``z``, rounded by step ``x2`` when it keeps
        fewer (``t = 1`` only at ``z = 1`` or by that rounding)."""
        return Format(False, 1, min(cfg.x.frac_bits - self.segment_bits(cfg), cfg.x2.frac_bits))

    def t_frac(self, cfg):
        """The fractional bits of ``u = t 2^-m``, whose code is ``t``'s."""
        return self.t_format(cfg).frac_bits + t_scale(cfg.segments)

    def d_format(self, cfg):
        """The constant: ``SQ2.(c.frac + m)``, the fractional bits that
        ``coef_frac`` gives a coefficient of ``u^0``."""
        return Format(True, 2, cfg.c.frac_bits + t_scale(cfg.segments))

    def constant_format(self, cfg):
        return self.d_format(cfg)

    def table_fields(self, cfg):
        """``{field: width}`` of a table word, LSB first."""
        return {"a": cfg.a.width, "b": cfg.b.width, "c": cfg.c.width, "d": self.d_format(cfg).width}

    def t_bits(self, cfg):
        return {"z": cfg.x_sat.width + cfg.x.frac_bits}

    def split(self, cfg, z, exact=False):
        """``(j, t)`` of a ``z`` code (ints or arrays): ``j = min(z >> (xf -
        s), S - 1)``, ``t = z - j 2^(xf - s)`` rounded by step ``x2`` to
        :meth:`t_format` (``exact``: by :func:`rescale`, for one int)."""
        low = cfg.x.frac_bits - self.segment_bits(cfg)
        j = np.minimum(z >> low, cfg.segments - 1) if isinstance(z, np.ndarray) else min(z >> low,
                                                                                         cfg.segments - 1)
        t, tb = z - (j << low), self.t_format(cfg).frac_bits
        if exact:
            return j, rescale(t, low, tb, cfg.x2.rounding)
        return j, shift_round(t, low - tb, cfg.x2.rounding)

    def describe_t(self, cfg):
        return {"z": {"format": repr(self.z_format(cfg)),
                      "value": "min((1 - x) * 2^shift, 1), exact; shift is the material's ROM field"},
                "segments": cfg.segments,
                "t": {"format": repr(self.t_format(cfg)), "rounding": cfg.x2.rounding.value,
                      "value": f"z * {cfg.segments} - j, j = min(floor(z * {cfg.segments}), {cfg.segments - 1}), "
                               f"rounded (step x2)"},
                "u": {"value": f"t * 2^-{t_scale(cfg.segments)}", "frac_bits": self.t_frac(cfg)},
                "d": repr(self.d_format(cfg)),
                "table": f"materials * {cfg.segments} words (a, b, c, d), address material * "
                         f"{cfg.segments} + j"}

    def describe(self, cfg):
        d = super().describe(cfg)
        d["sum_value"] = "pc + d"
        return d

    def formats_text(self, cfg):
        return (f"{cfg.segments} segments, t {self.t_format(cfg)!r}, u 2^-{t_scale(cfg.segments)} t, "
                f"d {self.d_format(cfg)!r}")

    # -- the ROM word and the table -----------------------------------------------------
    def rom_fields(self, cfg):
        """The material's word: the cutoff, then the shift."""
        return {"cutoff": cfg.x_sat.width, "shift": self.shift_width(cfg)}

    def check_material(self, cfg, m):
        super().check_material(cfg, m)
        if len(m.table) != cfg.segments:
            raise ConfigError(f"material {m.name!r}: the segmented structure needs {cfg.segments} table "
                              f"entries, not {len(m.table)}")
        fmts = {"a": cfg.a, "b": cfg.b, "c": cfg.c, "d": self.d_format(cfg)}
        for j, entry in enumerate(m.table):
            for name, code in zip(TABLE_FIELDS, entry):
                if not fmts[name].fits(code):
                    raise ConfigError(f"material {m.name!r}: segment {j} coefficient {name} code {code} "
                                      f"does not fit {fmts[name]!r}")

    def table_words(self, cfg, rom):
        """The packed table words (Python ints), address ``material * S + j``."""
        widths = self.table_fields(cfg)
        words = []
        for m in rom.materials:
            for entry in m.table:
                word, lsb = 0, 0
                for name, code in zip(TABLE_FIELDS, entry):
                    word |= (code & ((1 << widths[name]) - 1)) << lsb
                    lsb += widths[name]
                words.append(word)
        return words

    def table_bits(self, cfg, rom):
        """Bits of the table."""
        return len(rom) * cfg.segments * sum(self.table_fields(cfg).values())

    def codes_text(self, cfg, m):
        return f"cutoff={m.cutoff} shift={m.shift} segments={len(m.table)}"

    # -- from float cubics to codes ----------------------------------------------
    def _plan(self, cubic, x_format, out):
        if not isinstance(x_format, Format) or not isinstance(out, Format):
            raise ConfigError(f"the segmented structure's coefficients need the input and output formats, "
                              f"not {x_format!r} and {out!r}")
        cutoff = segmented_cutoff(cubic.n, x_format, out)
        return cutoff, shift_for_cutoff(cutoff, x_format.frac_bits)

    def coefficient_samples(self, cubic, x_format, segments=1, out=None):
        _, k = self._plan(cubic, x_format, out)
        return _segment_values(cubic.n, k, segments)

    def coefficient_values(self, cubic, x_format):
        raise ConfigError("the segmented structure codes one cubic per segment: use coefficient_samples()")

    def coefficient_frac(self, name, frac_bits, segments=1):
        """``coef_frac - i m`` for the coefficient of ``u^i`` (``a``: 3,
        ``b``: 2, ``c``: 1): each term then has ``coef_frac`` bits of
        absolute precision, since ``u <= 2^-m``."""
        frac = frac_bits - {"a": 3, "b": 2, "c": 1}[name] * t_scale(segments)
        if frac < 0:
            raise ConfigError(f"coef_frac must be at least {frac_bits - frac} with {segments} segments, "
                              f"not {frac_bits}")
        return frac

    def product_frac(self, name, frac_bits, segments=1):
        """``product_frac - 2m`` for ``pa``, ``- m`` for ``pb``: their
        rounding errors reach the sum multiplied by ``u^2``, resp. ``u``
        (``u <= 2^-m``), so every step then costs the sum the same."""
        frac = frac_bits - {"pa": 2, "pb": 1, "pc": 0}[name] * t_scale(segments)
        if frac < 0:
            raise ConfigError(f"product_frac must be at least {frac_bits - frac} with {segments} segments, "
                              f"not {frac_bits}")
        return frac

    def quantize(self, cubic, cfg, name):
        """Per segment the fit's coefficients rounded by ``cfg.coef_rounding``;
        the cutoff of :func:`segmented_cutoff` (the cubic's own is not used),
        the shift from it."""
        cutoff, k = self._plan(cubic, cfg.x, cfg.out)
        table = []
        dfmt = self.d_format(cfg)
        for j, v in enumerate(_segment_values(cubic.n, k, cfg.segments)):
            codes = coefficient_codes(v, cfg, f"{name} segment {j}")
            d = dfmt.quantize(v["d"], cfg.coef_rounding, what=f"material {name!r}: segment {j} constant d")
            table.append((codes["a"], codes["b"], codes["c"], d))
        return MaterialCodes(name, cubic.n, 0, 0, 0, cutoff, 0, k, tuple(table))

    # -- golden arithmetic --------------------------------------------------------
    def _columns(self, rom, entry, like):
        out = {}
        for i, name in enumerate(TABLE_FIELDS):
            col = np.array([e[i] for m in rom.materials for e in m.table],
                           dtype=object if like.dtype == object else np.int64)
            out[name] = col[entry]
        return out

    def numpy_sum(self, cfg, rom, material, xs):
        f = self.horner_formats(cfg)
        z = self.numpy_t(cfg, rom, material, xs)          # Shifted's z
        j, t = self.split(cfg, z)
        k = self._columns(rom, material * cfg.segments + j, xs)
        tf = self.t_frac(cfg)
        tw = self.t_format(cfg).width
        pa = mul_round(k["a"], t, (cfg.a.width, tw), cfg.a.frac_bits + tf - cfg.pa.frac_bits, cfg.pa.rounding)
        uaf, ubf, sf = f["ua"].frac_bits, f["ub"].frac_bits, f["sum"].frac_bits
        ua = (pa << (uaf - cfg.pa.frac_bits)) + (k["b"] << (uaf - cfg.b.frac_bits))
        pb = mul_round(ua, t, (f["ua"].width, tw), uaf + tf - cfg.pb.frac_bits, cfg.pb.rounding)
        ub = (pb << (ubf - cfg.pb.frac_bits)) + (k["c"] << (ubf - cfg.c.frac_bits))
        pc = mul_round(ub, t, (f["ub"].width, tw), ubf + tf - cfg.pc.frac_bits, cfg.pc.rounding)
        df = self.d_format(cfg).frac_bits
        return (pc << (sf - cfg.pc.frac_bits)) + (k["d"] << (sf - df))

    def exact_sum(self, cfg, codes, xs):
        f = self.horner_formats(cfg)
        z = self.exact_t(cfg, codes, xs)
        j, t = self.split(cfg, z, exact=True)
        a, b, c, d = codes.table[j]
        tf = self.t_frac(cfg)
        uaf, ubf, sf = f["ua"].frac_bits, f["ub"].frac_bits, f["sum"].frac_bits
        pa = rescale(a * t, cfg.a.frac_bits + tf, cfg.pa.frac_bits, cfg.pa.rounding)
        ua = pa * (1 << (uaf - cfg.pa.frac_bits)) + b * (1 << (uaf - cfg.b.frac_bits))
        pb = rescale(ua * t, uaf + tf, cfg.pb.frac_bits, cfg.pb.rounding)
        ub = pb * (1 << (ubf - cfg.pb.frac_bits)) + c * (1 << (ubf - cfg.c.frac_bits))
        pc = rescale(ub * t, ubf + tf, cfg.pc.frac_bits, cfg.pc.rounding)
        return pc * (1 << (sf - cfg.pc.frac_bits)) + d * (1 << (sf - self.d_format(cfg).frac_bits))

    # -- the circuit -------------------------------------------------------------------
    def datapath(self, p, A, cfg, xs, coef, plan):
        """z (Shifted's); j and t by wiring; the table read at address
        ``material * S + j``; round(a u) + b, round(. u) + c, round(. u) + d."""
        raw = self.raw_bits(cfg)
        f = self.horner_formats(cfg)
        tf = self.t_frac(cfg)
        modular = A.modular(plan)
        fit, align, Cat = A.fit, A.align, A.Cat
        xf, s = cfg.x.frac_bits, self.segment_bits(cfg)
        low = xf - s
        z = self.hw_t(p, A, cfg, xs, coef, plan)
        tfmt = self.t_format(cfg)
        if tfmt.frac_bits == low:
            t = p.wire(lambda v: fit(Cat(v[:low], v[xf]), tfmt), z, name="t")
        else:
            t = p.op(lambda v: A.round_to(Cat(v[:low], v[xf]), low, tfmt, cfg.x2.rounding), z, name="t")
        addr = plan.material   # None: one material, one segment, a constant word
        if s:
            j = p.wire(lambda v: v[low:xf] | v[xf].replicate(s), z, name="j")
            addr = j if plan.material is None else p.wire(lambda u, v: Cat(u, v), j, plan.material, name="addr")
        widths = self.table_fields(cfg)
        word = p.table("table", addr, self.table_words(cfg, plan.rom), sum(widths.values()))
        fields, lsb = {}, 0
        for name in TABLE_FIELDS:
            w = widths[name]
            fields[name] = p.wire(lambda v, lsb=lsb, w=w: v[lsb:lsb + w].as_signed(), word, name=f"t_{name}")
            lsb += w
        tname = self.t_name
        pa = p.mul(f"a*{tname}", fields["a"], t, raw[f"a*{tname}"], cfg.a.frac_bits + tf, f["pa"],
                   cfg.pa.rounding)
        ua = p.op(lambda u, v: fit(align(u, f["pa"].frac_bits, f["ua"]) + align(v, cfg.b.frac_bits, f["ua"]),
                                   f["ua"]), pa, fields["b"], name="ua")
        pb = p.mul(f"ua*{tname}", ua, t, raw[f"ua*{tname}"], f["ua"].frac_bits + tf, f["pb"], cfg.pb.rounding)
        ub = p.op(lambda u, v: fit(align(u, f["pb"].frac_bits, f["ub"]) + align(v, cfg.c.frac_bits, f["ub"]),
                                   f["ub"]), pb, fields["c"], name="ub")
        fmt_pc = wrap_format(f["pc"]) if modular else f["pc"]
        pc = p.mul(f"ub*{tname}", ub, t, raw[f"ub*{tname}"], f["ub"].frac_bits + tf, fmt_pc, cfg.pc.rounding)
        total_fmt = cfg.clamped_format if modular else f["sum"]
        df = self.d_format(cfg).frac_bits
        total = p.op(lambda u, v: fit(align(u, fmt_pc.frac_bits, total_fmt) + align(v, df, total_fmt), total_fmt),
                     pc, fields["d"], name="total")
        return A.output(p, cfg, total, plan)


SEGMENTED = Segmented()
