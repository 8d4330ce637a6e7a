"""``cubispec eval``: golden-model output codes for lines ``material_index x_code``."""

import sys
from pathlib import Path

import numpy as np

from cubispec.cli.common import plan_of
from cubispec.model.errors import ConfigError
from cubispec.model.golden import output_codes

__all__ = ["add_parser"]


def _read_codes(text, source, n_materials, x_max):
    lines = text.splitlines()
    tokens = text.split()
    if len(tokens) != 2 * sum(1 for ln in lines if ln.strip()):
        for i, ln in enumerate(lines, 1):
            if ln.strip() and len(ln.split()) != 2:
                raise ConfigError(f"{source}:{i}: expected 'material_index x_code', not {ln.strip()!r}")
    try:
        arr = np.array(tokens, dtype=np.int64).reshape(-1, 2)
    except (ValueError, OverflowError):
        for i, ln in enumerate(lines, 1):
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
            line = [i for i, ln in enumerate(lines, 1) if ln.strip()][row]
            raise ConfigError(f"{source}:{line}: {what} must be in {lo} .. {hi}, not {int(col[row])}")
    return material, x


def cmd_eval(args):
    p = plan_of(args.scene)
    if args.codes is None or args.codes == "-":
        data, source = sys.stdin.buffer.read(), "<stdin>"
    else:
        try:
            data, source = Path(args.codes).read_bytes(), args.codes
        except OSError as e:
            raise ConfigError(f"--codes: cannot read {args.codes!r} ({e.strerror})") from None
    try:
        text = data.decode("utf-8")
    except UnicodeDecodeError as e:
        raise ConfigError(f"{source}: the codes must be UTF-8 text, not bytes like {data[e.start:e.start + 4]!r} "
                          f"at byte {e.start}") from None
    material, x = _read_codes(text, source, len(p.rom), p.cfg.x.max_code)
    y = output_codes(p.cfg, p.rom, material, x).tolist()
    if y:
        sys.stdout.write("\n".join(map(str, y)) + "\n")
    return 0


def add_parser(sub):
    """Add ``eval`` to the CLI's subparsers; returns the parser (``func`` set)."""
    p = sub.add_parser("eval", description="Read lines 'material_index x_code' and print the golden model's output code for each: the codes the RTL must produce.", help="golden-model output codes for lines 'material_index x_code'")
    p.add_argument("scene", help="the scene file (TOML; docs/scenes.md)")
    p.add_argument("--codes", default=None, help="input file (default: stdin)")
    p.set_defaults(func=cmd_eval)
    return p
