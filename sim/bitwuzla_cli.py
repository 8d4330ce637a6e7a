"""A ``bitwuzla`` command for ``yosys-smtbmc``, over the PyPI ``bitwuzla``
package (which ships the Python bindings but no program).

smtbmc talks SMT-LIB 2 through a pipe, one command at a time, and waits for
each answer: this reads a whole command (balanced parentheses), hands it to
Bitwuzla's own parser, and flushes the answer before reading on.
"""

import sys

import bitwuzla

__all__ = ["main"]


def _commands(stream):
    """The SMT-LIB commands of ``stream``, one string each, as they complete."""
    buf, depth, in_bar = [], 0, False
    for line in stream:
        for ch in line:
            if in_bar:
                in_bar = ch != "|"
            elif ch == "|":
                in_bar = True
            elif ch == ";":
                break          # a comment runs to the end of the line
            elif ch == "(":
                depth += 1
            elif ch == ")":
                depth -= 1
        buf.append(line)
        if depth == 0 and not in_bar and "".join(buf).strip():
            yield "".join(buf)
            buf = []


def main(argv=None):
    argv = sys.argv[1:] if argv is None else argv
    if "--help" in argv:
        # smtbmc looks for this option in the help to choose how to call the solver.
        print("usage: bitwuzla --lang smt2 (SMT-LIB 2 on stdin; cubispec's wrapper of the bitwuzla package)")
        return 0
    options = bitwuzla.Options()
    options.set(bitwuzla.Option.PRODUCE_MODELS, True)
    parser = bitwuzla.Parser(bitwuzla.TermManager(), options)
    for command in _commands(sys.stdin):
        if command.strip() == "(exit)":
            break
        parser.parse(command, False, False)
        sys.stdout.flush()
    return 0


if __name__ == "__main__":
    sys.exit(main())
