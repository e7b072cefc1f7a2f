"""Controllers as text: the thesis's numbered pseudo-code read back into a genome.

:func:`common.gp.render` prints a genome the way the thesis shows its
controllers (Algorithms 4.1–4.9, 6.1–6.9). :func:`parse_controller` is its
inverse, so a person can change a parameter or a node with an editor and
re-validate the controller — thesis 6.4 raised wind-tunnel success from
60–70 % to 90–100 % that way. The text rules:

- a leading line number (``12 ``) is optional and ignored, as are blank
  lines and everything after ``#``;
- indentation, counted after the line number, is what nests: render uses
  two spaces per level, any consistent deeper indentation is accepted;
- statements one after another at one level run in sequence (a
  right-nested Progn chain, which is how render prints any Progn);
- ``if P(...) then`` is followed by a deeper block, ``else`` at the ``if``'s
  indentation and another deeper block — both branches are required.

Every error is a :class:`ControllerSyntaxError` naming the file and line.
"""

from __future__ import annotations

import re
from typing import NoReturn

import numpy as np
import numpy.typing as npt

from common.controllers._nodes import Role, node_row
from common.controllers._statements import ControllerSyntaxError, Statement, parse_statement
from common.gp import Genome, PrimitiveSet, validate

__all__ = ["ControllerSyntaxError", "parse_controller"]

_LINE_NUMBER = re.compile(r" *\d+(?: |$)")
_Segment = list[tuple[int, npt.NDArray[np.float64]]]  # prefix-order (symbol id, row)


def _spaces(n: int) -> str:
    return "1 space" if n == 1 else f"{n} spaces"


def _statements(text: str, source: str) -> tuple[list[Statement], dict[int, str]]:
    """Non-blank lines without comments and line numbers, with their indentation.

    Also returns the pseudo-code number written on each file line, so errors
    can name both (``alg_6_1.txt:12: (numbered 5) ...``).
    """
    out, numbers = [], {}
    for n, raw in enumerate(text.splitlines(), 1):
        body = raw.split("#", 1)[0].rstrip()
        number = _LINE_NUMBER.match(body)
        if number:
            numbers[n] = number.group().strip()
            body = body[number.end():]
        if not body.strip():
            continue
        lead = body[: len(body) - len(body.lstrip())]
        if lead.strip(" "):
            raise ControllerSyntaxError(source, n, "tab in the indentation; indent with "
                                        "spaces (render uses two per level)")
        try:
            out.append(parse_statement(body, source, n, len(lead)))
        except ControllerSyntaxError as err:
            raise _labelled(err, numbers) from None
    return out, numbers


def _labelled(err: ControllerSyntaxError, numbers: dict[int, str]) -> ControllerSyntaxError:
    """``err`` with ``(numbered N)`` added when its line carries another number."""
    label = numbers.get(err.line)
    if label is None or label == str(err.line):
        return err
    return ControllerSyntaxError(err.source, err.line, f"(numbered {label}) {err.problem}")


class _Parser:
    """Recursive descent over the statements; ``pos`` is the next unread one."""

    def __init__(self, stmts: list[Statement], pset: PrimitiveSet, source: str) -> None:
        self.stmts, self.pset, self.source = stmts, pset, source
        self.pos = 0
        self.levels: list[int] = []  # indentation of the open blocks, outermost first
        self.open_ifs: list[Statement] = []  # ifs whose then-block is being read
        seq = [i for i, s in enumerate(pset.symbols) if s.style == "seq" and s.arity == 2]
        self.seq = seq[0] if seq else None

    def fail(self, line: int, problem: str) -> NoReturn:
        raise ControllerSyntaxError(self.source, line, problem)

    def peek(self) -> Statement | None:
        return self.stmts[self.pos] if self.pos < len(self.stmts) else None

    def program(self) -> _Segment:
        if not self.stmts:
            self.fail(1, "no statements: a controller needs at least one action, "
                      "e.g. wanderUpwind()")
        segs, base = self.block(None)
        rest = self.peek()
        if rest is not None:
            self.fail(rest.line, f"indentation of {_spaces(rest.indent)} is less than the "
                      f"first statement's ({base})")
        return self.sequence(segs)

    def block(self, opener: Statement | None) -> tuple[list[_Segment], int]:
        """The statements of the block after ``opener`` (None: the whole file)."""
        first = self.peek()
        if opener is not None and (first is None or first.indent <= opener.indent):
            what = "'else'" if opener.kind == "else" else "'if ... then'"
            self.fail(first.line if first else opener.line,
                      f"expected an indented block after {what} on line {opener.line}: at "
                      f"least one statement indented more than {_spaces(opener.indent)}")
        assert first is not None
        indent = first.indent
        self.levels.append(indent)
        segs: list[_Segment] = []
        while (s := self.peek()) is not None and s.indent >= indent:
            if s.indent > indent:
                self.fail(s.line, f"unexpected indentation: {_spaces(s.indent)} where the "
                          f"block is at {indent} (open blocks at {self._levels()} spaces); only "
                          "'if ... then' and 'else' are followed by a deeper block")
            if s.kind == "else":
                self.stray_else(s)
            segs.append(self.statement(s))
        self.levels.pop()
        return segs, indent

    def _levels(self) -> str:
        return ", ".join(str(k) for k in self.levels)

    def stray_else(self, s: Statement) -> NoReturn:
        hint = ""
        if self.open_ifs:
            o = self.open_ifs[-1]
            hint = f"; the enclosing 'if' on line {o.line} is at {_spaces(o.indent)}"
        self.fail(s.line, f"'else' without a matching 'if ... then' at the same "
                  f"indentation ({_spaces(s.indent)}){hint}")

    def statement(self, s: Statement) -> _Segment:
        self.pos += 1
        assert s.call is not None
        role: Role = "condition" if s.kind == "if" else "action"
        node = node_row(self.pset, s.call, role, self.source, s.line)
        if s.kind == "if":
            self.open_ifs.append(s)
            then, then_indent = self.block(s)
            self.open_ifs.pop()
            other = self.block(self.expect_else(s, then_indent))[0]
            return [node, *self.sequence(then), *self.sequence(other)]
        arity = self.pset.symbols[node[0]].arity
        if arity == 0:
            return [node]
        children = self.block(s)[0]  # a call-style function: one child per statement
        if len(children) != arity:
            self.fail(s.line, f"{s.call.name} takes {arity} children, one statement each "
                      f"in the block below it; found {len(children)}")
        return [node, *(n for child in children for n in child)]

    def expect_else(self, s: Statement, then_indent: int) -> Statement:
        nxt = self.peek()
        if nxt is not None and nxt.kind == "else" and nxt.indent == s.indent:
            self.pos += 1
            return nxt
        if nxt is not None and nxt.indent > s.indent:
            what = "'else' is" if nxt.kind == "else" else "this line is"
            self.fail(nxt.line, f"{what} indented {_spaces(nxt.indent)}, matching neither the "
                      f"block above ({then_indent}) nor its 'if' on line {s.line} "
                      f"({s.indent})")
        self.fail(s.line, f"the 'if' on line {s.line} has no 'else': after its block write "
                  f"'else' at {_spaces(s.indent)} and an indented block (both branches are "
                  "required)")

    def sequence(self, segs: list[_Segment]) -> _Segment:
        """Statements in order as the right-nested chain Progn(a, Progn(b, c))."""
        if len(segs) > 1 and self.seq is None:
            self.fail(self.stmts[self.pos - 1].line, f"primitive set {self.pset.name} has no "
                      "sequencing symbol, so each block holds exactly one statement")
        out: _Segment = []
        for seg in segs[:-1]:
            out.append((self.seq or 0, np.full(self.pset.n_columns, np.nan)))
            out.extend(seg)
        return out + segs[-1]


def parse_controller(text: str, pset: PrimitiveSet, source: str = "<text>") -> Genome:
    """The genome written as pseudo-code in ``text`` (the inverse of ``render``).

    ``source`` names the text in error messages (a file path, usually).
    Raises :class:`ControllerSyntaxError` with ``{source}:{line}: `` first, the
    line being the file's (what an editor shows); when that line carries a
    different pseudo-code number, the message adds ``(numbered N)``.
    """
    stmts, numbers = _statements(text, source)
    try:
        segment = _Parser(stmts, pset, source).program()
    except ControllerSyntaxError as err:
        raise _labelled(err, numbers) from None
    sym = np.array([s for s, _ in segment], dtype=np.int32)
    par = np.array([row for _, row in segment]).reshape(len(segment), pset.n_columns)
    genome = Genome(sym, par)
    validate(pset, genome)
    return genome
