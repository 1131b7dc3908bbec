"""Safe parser for the scalar values of model files: numbers, `pi`, named constants.

Grammar (no `eval`, no sympify of user text)::

    expr   := term (('+' | '-') term)*
    term   := factor (('*' | '/') factor)*
    factor := ('+' | '-') factor | power
    power  := atom ('^' | '**') factor | atom
    atom   := (NUMBER | NAME | '(' expr ')') ['deg' | '°']

Integers stay exact (`Integer`), decimals become 53-bit `Float`s, `pi` is sympy's
exact π, and a `deg` suffix multiplies by π/180 exactly, so `-90deg` is exactly -π/2
and `sin(-90deg)` is exactly -1.
"""

from __future__ import annotations

import re
from collections.abc import Callable

import sympy as sp

MAX_EXPR_CHARS = 400

_TOKEN = re.compile(
    r"\s*(?:(?P<num>(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op>\*\*|[-+*/^()°]))"
)


class ExprError(ValueError):
    """A value could not be parsed; `column` is 1-based within the text."""

    def __init__(self, message: str, column: int):
        super().__init__(message)
        self.column = column


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens: list[tuple[str, str, int]] = []
    pos = 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            col = pos + len(text[pos:]) - len(text[pos:].lstrip()) + 1
            raise ExprError(f"unexpected character {text[col - 1]!r}", col)
        kind = m.lastgroup
        assert kind is not None
        tokens.append((kind, m.group(kind), m.start(kind) + 1))
        pos = m.end()
    return tokens


def parse_value(text: str, resolve: Callable[[str, int], sp.Expr]) -> sp.Expr:
    """Parse `text` to a sympy expression; `resolve(name, column)` maps identifiers."""
    if len(text) > MAX_EXPR_CHARS:
        raise ExprError(f"value longer than {MAX_EXPR_CHARS} characters", 1)
    tokens = _tokenize(text)
    if not tokens:
        raise ExprError("empty value: expected a number, `pi`, or a named constant", 1)
    pos = 0

    def peek() -> tuple[str, str, int] | None:
        return tokens[pos] if pos < len(tokens) else None

    def take() -> tuple[str, str, int]:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        return tok

    def expr() -> sp.Expr:
        value = term()
        while (t := peek()) and t[1] in "+-" and t[0] == "op":
            take()
            rhs = term()
            value = value + rhs if t[1] == "+" else value - rhs
        return value

    def term() -> sp.Expr:
        value = factor()
        while (t := peek()) and t[0] == "op" and t[1] in ("*", "/"):
            take()
            rhs = factor()
            if t[1] == "/":
                if rhs.is_zero:
                    raise ExprError("division by zero", t[2])
                value = value / rhs
            else:
                value = value * rhs
        return value

    def factor() -> sp.Expr:
        t = peek()
        if t and t[0] == "op" and t[1] in "+-":
            take()
            value = factor()
            return -value if t[1] == "-" else value
        return power()

    def power() -> sp.Expr:
        base = atom()
        t = peek()
        if t and t[0] == "op" and t[1] in ("^", "**"):
            take()
            return base ** factor()
        return base

    def atom() -> sp.Expr:
        t = peek()
        if t is None:
            raise ExprError("value ends early: expected a number or a name", len(text) + 1)
        kind, tok, col = take()
        if kind == "num":
            value: sp.Expr = sp.Integer(tok) if re.fullmatch(r"\d+", tok) else sp.Float(tok, 15)
        elif kind == "name":
            if tok == "pi":
                value = sp.pi
            elif tok == "deg":
                raise ExprError("`deg` must follow a number, e.g. `-90deg`", col)
            else:
                value = resolve(tok, col)
        elif tok == "(":
            value = expr()
            close = peek()
            if close is None or close[1] != ")":
                raise ExprError("unbalanced parenthesis: expected `)`",
                                close[2] if close else len(text) + 1)
            take()
        else:
            raise ExprError(f"unexpected {tok!r}: expected a number or a name", col)
        nxt = peek()
        if nxt and (nxt[1] == "deg" or nxt[1] == "°"):
            take()
            value = value * sp.pi / 180
        return value

    result = expr()
    rest = peek()
    if rest is not None:
        raise ExprError(f"unexpected {rest[1]!r} after the value", rest[2])
    if result.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ExprError("value is not finite", 1)
    if result.is_number:
        f = float(result)
        if f != f or f in (float("inf"), float("-inf")):
            raise ExprError("value is not finite", 1)
    return result
