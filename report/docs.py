"""Every generated page of ``docs/``, and the one command that rewrites them
(``make docs``, which runs ``python -m cubispec.report.docs``).

Each page carries a stamp line with the versions of the tools its numbers
depend on (:mod:`cubispec.tools.versions`); the tests read that stamp before
they compare a page with its generator, so a page is never compared silently
with numbers from another toolchain.
"""

import argparse
import sys
from pathlib import Path

from cubispec.tools.output import progress
from cubispec.tools.files import write_atomic
from cubispec.analysis.claims import paper_claims, render_markdown
from cubispec.report import pruning, synthesis

__all__ = ["GENERATED", "generate", "main"]

#: The default scene of docs/synthesis.md (a path relative to the repository).
DEFAULT_SCENE = "scenes/default.toml"


def _claims(scene):
    return render_markdown(paper_claims())


def _pruning(scene):
    return pruning.doc_markdown(pruning.results(progress=progress))


def _synthesis(scene):
    return synthesis.doc_markdown(scene, progress=progress)


#: ``{path relative to the repository: generator(scene) -> text}``.
GENERATED = {
    "docs/paper-claims.md": _claims,
    "docs/pruning.md": _pruning,
    "docs/synthesis.md": _synthesis,
}


def generate(path, scene=DEFAULT_SCENE):
    """The text of the generated page ``path`` (a key of :data:`GENERATED`)."""
    if path not in GENERATED:
        raise KeyError(f"a generated page must be one of {', '.join(GENERATED)}, not {path!r}")
    return GENERATED[path](scene)


def main(argv=None):
    ap = argparse.ArgumentParser(prog="python -m cubispec.report.docs",
                                 description="Regenerate the generated pages of docs/ with the installed "
                                             "tools (run from the repository's top folder).")
    ap.add_argument("pages", nargs="*", metavar="PAGE",
                    help=f"pages to regenerate (default: all of {', '.join(GENERATED)})")
    ap.add_argument("--scene", default=DEFAULT_SCENE, help="the scene of docs/synthesis.md")
    a = ap.parse_args(argv)
    unknown = [p for p in a.pages if p not in GENERATED]
    if unknown:
        ap.error(f"a page must be one of {', '.join(GENERATED)}, not {unknown[0]!r}")
    if not Path("docs").is_dir() or not Path(a.scene).is_file():
        print(f"cubispec docs: run from the repository's top folder (no docs/ or {a.scene} here)",
              file=sys.stderr)
        return 2
    for path in a.pages or GENERATED:
        progress(f"generating {path}")
        write_atomic(path, generate(path, a.scene))
    return 0


if __name__ == "__main__":
    sys.exit(main())
