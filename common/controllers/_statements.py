"""One line of controller pseudo-code: tokens, ``if … then`` / ``else`` / a call.

The block structure (indentation, if/else pairing, sequences) lives in
:mod:`common.controllers._text`; this module only turns the text of a single
line into a :class:`Statement`, so the grammar of a line is stated in one
place:

    statement := "if" call "then" | "else" | call
    call      := NAME [ "(" [ arg { "," arg } ] ")" ]
    arg       := NAME "=" value
    value     := NUMBER | NAME [ "(" [ arg { "," arg } ] ")" ]

The nested form of ``value`` exists for the spiral's termination condition,
which the thesis writes ``term = PL(t = 30)``.
"""

from __future__ import annotations

import re
from dataclasses import dataclass, field
from typing import Literal

__all__ = ["Call", "ControllerSyntaxError", "Number", "Statement", "parse_statement"]


class ControllerSyntaxError(ValueError):
    """A controller text that does not parse; the message starts ``{source}:{line}: ``.

    ``source`` and ``line`` are kept as attributes so an editor or a web form
    can point at the offending line; ``problem`` is the message without them.
    """

    def __init__(self, source: str, line: int, problem: str) -> None:
        super().__init__(f"{source}:{line}: {problem}")
        self.source = source
        self.line = line
        self.problem = problem


@dataclass(frozen=True)
class Number:
    """A numeric literal, with its text kept for messages (``iters = 2.5``)."""

    value: float
    text: str


@dataclass(frozen=True)
class Call:
    """``name(arg = value, ...)``; ``args`` keeps the order they were written in."""

    name: str
    args: dict[str, Number | Call] = field(default_factory=dict)
    parens: bool = True


@dataclass(frozen=True)
class Statement:
    """One non-blank line: its kind, its call (None for ``else``) and where it is."""

    kind: Literal["if", "else", "call"]
    call: Call | None
    line: int
    indent: int


_TOKEN = re.compile(r"""
    \s*(?:
      (?P<num>[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)
    | (?P<name>[A-Za-z_][A-Za-z0-9_]*)
    | (?P<punct>[(),=])
    | (?P<bad>\S)
    )""", re.VERBOSE)


class _Cursor:
    """Tokens of one line with one-token look-ahead; errors carry the line number."""

    def __init__(self, text: str, source: str, line: int) -> None:
        self.source, self.line = source, line
        self.tokens: list[tuple[str, str]] = []
        for m in _TOKEN.finditer(text):
            kind = m.lastgroup or "bad"
            if kind == "bad":
                self.fail(f"unexpected character {m.group(kind)!r} in {text.strip()!r}")
            self.tokens.append((kind, m.group(kind)))
        self.i = 0

    def fail(self, problem: str) -> None:
        raise ControllerSyntaxError(self.source, self.line, problem)

    def peek(self) -> str | None:
        return self.tokens[self.i][1] if self.i < len(self.tokens) else None

    def take(self, kind: str, what: str) -> str:
        if self.i >= len(self.tokens) or self.tokens[self.i][0] != kind:
            got = "the end of the line" if self.peek() is None else repr(self.peek())
            self.fail(f"expected {what}, found {got}")
        self.i += 1
        return self.tokens[self.i - 1][1]

    def expect(self, text: str, what: str) -> None:
        if self.peek() != text:
            got = "the end of the line" if self.peek() is None else repr(self.peek())
            self.fail(f"expected {what}, found {got}")
        self.i += 1


def _args(cur: _Cursor, owner: str) -> dict[str, Number | Call]:
    args: dict[str, Number | Call] = {}
    cur.expect("(", f"'(' after {owner}")
    while cur.peek() != ")":
        if args:
            cur.expect(",", f"',' or ')' in the parameters of {owner}")
        name = cur.take("name", f"a parameter name in {owner}(...)")
        if name in args:
            cur.fail(f"parameter {name!r} of {owner} is given twice")
        cur.expect("=", f"'=' after parameter {name!r} of {owner}")
        args[name] = _value(cur, owner, name)
    cur.expect(")", f"')' closing {owner}(...)")
    return args


def _value(cur: _Cursor, owner: str, param: str) -> Number | Call:
    if cur.i < len(cur.tokens) and cur.tokens[cur.i][0] == "num":
        text = cur.take("num", "a number")
        return Number(float(text), text)
    name = cur.take("name", f"a value for {owner}'s parameter {param!r}")
    if cur.peek() == "(":
        return Call(name, _args(cur, name))
    return Call(name, parens=False)


def _call(cur: _Cursor) -> Call:
    name = cur.take("name", "a primitive name such as moveUpwind(d = 0.5)")
    if cur.peek() == "(":
        return Call(name, _args(cur, name))
    return Call(name, parens=False)


def parse_statement(text: str, source: str, line: int, indent: int) -> Statement:
    """Parse the text of one line (comment, number and indentation already removed)."""
    cur = _Cursor(text, source, line)
    first = cur.peek()
    if first == "else":
        cur.i += 1
        if cur.peek() is not None:
            cur.fail(f"'else' stands alone on its line; found {cur.peek()!r} after it "
                     "(put the branch on the next lines, indented deeper)")
        return Statement("else", None, line, indent)
    if first == "if":
        cur.i += 1
        call = _call(cur)
        cur.expect("then", f"'then' after the condition {call.name}(...)")
        kind: Literal["if", "call"] = "if"
    else:
        call = _call(cur)
        kind = "call"
    if cur.peek() is not None:
        cur.fail(f"unexpected {cur.peek()!r} after {call.name}(...): one statement per line")
    return Statement(kind, call, line, indent)
