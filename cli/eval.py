"""``cubispec eval``: golden-model output codes for lines ``material_index x_code``.

The input is read, checked and evaluated in blocks of whole lines
(:data:`BLOCK_BYTES` at a time), so memory stays that of one block whatever
the input's length. The codes of each block go to a temporary file and come
out on stdout only once the whole input has been read: a bad line anywhere
is one error line and no output.
"""

import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

from cubispec.cli.common import plan_of
from cubispec.model.errors import ConfigError
from cubispec.model.golden import output_codes

__all__ = ["add_parser", "BLOCK_BYTES"]

#: Bytes of input per block (then cut after its last newline).
BLOCK_BYTES = 1 << 22


def _read_codes(text, source, n_materials, x_max, first_line=1):
    """``(material, x, lines)`` of ``text``, whose first line is line
    ``first_line`` of ``source``: the codes of its non-empty lines and how
    many lines it holds."""
    lines = text.splitlines()
    tokens = text.split()
    if len(tokens) != 2 * sum(1 for ln in lines if ln.strip()):
        for i, ln in enumerate(lines, first_line):
            if ln.strip() and len(ln.split()) != 2:
                raise ConfigError(f"{source}:{i}: expected 'material_index x_code', not {ln.strip()!r}")
    try:
        arr = np.array(tokens, dtype=np.int64).reshape(-1, 2)
    except (ValueError, OverflowError):
        for i, ln in enumerate(lines, first_line):
            for t in ln.split():
                try:
                    int(t)
                except ValueError:
                    raise ConfigError(f"{source}:{i}: expected integers, not {t!r}") from None
        raise ConfigError(f"{source}: a code does not fit 64 bits") from None
    material, x = arr[:, 0], arr[:, 1]
    for col, lo, hi, what in ((material, 0, n_materials - 1, "material index"), (x, 0, x_max, "x code")):
        bad = np.flatnonzero((col < lo) | (col > hi))
        if bad.size:
            row = int(bad[0])
            line = [i for i, ln in enumerate(lines, first_line) if ln.strip()][row]
            raise ConfigError(f"{source}:{line}: {what} must be in {lo} .. {hi}, not {int(col[row])}")
    return material, x, len(lines)


def _blocks(f, size=None):
    """The bytes of ``f`` in blocks of whole lines (the last one perhaps
    without its newline). A UTF-8 character never holds a newline byte, so
    each block decodes alone."""
    size = BLOCK_BYTES if size is None else size
    rest = b""
    while True:
        data = f.read(size)
        if not data:
            if rest:
                yield rest
            return
        data = rest + data
        cut = data.rfind(b"\n") + 1
        if cut:
            yield data[:cut]
        rest = data[cut:]


def _evaluate(f, source, p, out):
    """Read ``f`` block by block and write each block's codes to ``out``."""
    line, byte = 1, 0
    for chunk in _blocks(f):
        try:
            text = chunk.decode("utf-8")
        except UnicodeDecodeError as e:
            near = (chunk + f.read(3))[e.start:e.start + 4]     # as if the whole input were one block
            raise ConfigError(f"{source}: the codes must be UTF-8 text, not bytes like {near!r} "
                              f"at byte {byte + e.start}") from None
        material, x, lines = _read_codes(text, source, len(p.rom), p.cfg.x.max_code, line)
        if x.size:
            y = output_codes(p.cfg, p.rom, material, x)
            out.write("\n".join(map(str, y.tolist())) + "\n")
        line, byte = line + lines, byte + len(chunk)


def cmd_eval(args):
    p = plan_of(args.scene)
    with tempfile.TemporaryFile("w+", encoding="ascii", prefix="cubispec-eval-") as out:
        if args.codes is None or args.codes == "-":
            _evaluate(sys.stdin.buffer, "<stdin>", p, out)
        else:
            try:
                f = open(Path(args.codes), "rb")
            except OSError as e:
                raise ConfigError(f"--codes: cannot read {args.codes!r} ({e.strerror})") from None
            with f:
                _evaluate(f, args.codes, p, out)
        out.seek(0)
        shutil.copyfileobj(out, sys.stdout)
    return 0


def add_parser(sub):
    """Add ``eval`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("eval", description="Read lines 'material_index x_code' and print the golden model's output code for each: the codes the RTL must produce.", help="golden-model output codes for lines 'material_index x_code'")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("--codes", default=None, help="input file (default: stdin)")
    p.set_defaults(func=cmd_eval)
    return p
