"""Safe parser for the scalar values of model files: numbers, `pi`, named constants.

Grammar (no `eval`, no sympify of user text)::

    expr   := term (('+' | '-') term)*
    term   := factor (('*' | '/') factor)*
    factor := ('+' | '-') factor | power
    power  := atom ('^' | '**') factor | atom
    atom   := (NUMBER | NAME | '(' expr ')') ['deg' | '°']

Exactness: integers stay exact (`Integer`); a decimal becomes the `Float` of Python's
``float()`` of the same text; `pi` is sympy's exact π; a `deg` (or `°`) suffix multiplies
by π/180 exactly, and a decimal written directly before it is read as an exact decimal
fraction, so `-90deg` is exactly -π/2, `-17.5deg` exactly -7π/72, and `sin(-90deg)` is
exactly -1.

Bounds (so hostile input is refused quickly rather than computed): at most
`MAX_EXPR_CHARS` characters, `MAX_DEPTH` levels of parentheses and signs, exponents must
be plain numbers, and every numeric intermediate must be a finite, real double — `inf`,
`nan`, `1e999`, `1/0`, `10^10^10` and `(-8)^(1/3)` are errors, not values.
"""

from __future__ import annotations

import functools
import math
import re
import sys
from collections.abc import Callable

import sympy as sp

MAX_EXPR_CHARS = 400
MAX_DEPTH = 32

_TOKEN = re.compile(
    r"[ \t\r\n]*(?:(?P<num>(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?)"
    r"|(?P<name>[A-Za-z_][A-Za-z0-9_]*)"
    r"|(?P<op>\*\*|[-+*/^()°]))",
    re.ASCII,
)
_NON_FINITE_NAMES = frozenset({"inf", "infinity", "nan"})
_NON_FINITE_TEXT = re.compile(r"[ \t]*[-+]?\.?(inf|infinity|nan)[ \t]*\Z", re.IGNORECASE)
_FINITE_HINT = "expected a finite number"


def shorten(text: str, limit: int = 40) -> str:
    """`text` cut to `limit` characters for an error message (with … when cut)."""
    return text if len(text) <= limit else text[:limit - 1] + "…"


class ExprError(ValueError):
    """A value could not be parsed; `column` is 1-based within the text."""

    def __init__(self, message: str, column: int):
        super().__init__(message)
        self.column = column


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    tokens: list[tuple[str, str, int]] = []
    pos = 0
    while pos < len(text):
        if text[pos:].strip(" \t\r\n") == "":
            break
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            col = pos + len(text[pos:]) - len(text[pos:].lstrip(" \t\r\n")) + 1
            ch = text[col - 1]
            what = repr(ch) if ch.isprintable() else f"U+{ord(ch):04X}"
            raise ExprError(f"unexpected character {what}: expected a number, `pi`, a named "
                            "constant or one of + - * / ^ ( )", col)
        kind = m.lastgroup
        assert kind is not None
        tokens.append((kind, m.group(kind), m.start(kind) + 1))
        pos = m.end()
    return tokens


_MAX_DOUBLE = int(sys.float_info.max)


def _check_growth(value: sp.Expr, column: int, what: str = "value") -> sp.Expr:
    """Cheap bound on an intermediate: exact and float numbers must fit a double.

    Other numbers (with `pi`) are checked once at the end: without `^` (which is checked
    before it is computed) they cannot have more digits than the text has.
    """
    if value.is_Rational:
        if abs(value.p) > _MAX_DOUBLE * value.q:
            raise ExprError(f"{what} is not finite (overflows a double): {_FINITE_HINT}",
                            column)
    elif value.is_Float and not math.isfinite(float(value)):
        raise ExprError(f"{what} is not finite (overflows a double): {_FINITE_HINT}", column)
    return value


@functools.lru_cache(maxsize=8192)
def _complex(value: sp.Expr) -> complex | None:
    """complex(value), or None where sympy cannot evaluate it; cached, since models
    repeat their constants (pi/2, lengths) and evalf costs ~0.3 ms a call."""
    try:
        return complex(value)
    except (TypeError, ValueError, OverflowError):
        return None


def check_finite(value: sp.Expr, column: int, what: str = "value") -> sp.Expr:
    """`value` if it is finite (and real, when it is a number); else an `ExprError`."""
    if value.is_Rational or value.is_Float:
        return _check_growth(value, column, what)
    if value.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ExprError(f"{what} is not finite: {_FINITE_HINT}", column)
    if value.is_number:
        z = _complex(value)
        if z is None:
            raise ExprError(f"{what} cannot be evaluated: {_FINITE_HINT}", column)
        if not (math.isfinite(z.real) and math.isfinite(z.imag)):
            raise ExprError(f"{what} is not finite (overflows a double): {_FINITE_HINT}",
                            column)
        if z.imag != 0:
            raise ExprError(f"{what} is not a real number: expected a real number", column)
    return value


# Values whose text names no constant, by text: they depend on the text alone, and model
# files repeat them (0, pi/2, -90deg); parsing one costs ~0.1 ms. Errors are not kept.
_NAME_FREE: dict[str, sp.Expr] = {}
_NAME_FREE_KEEP = 8192


def parse_value(text: str, resolve: Callable[[str, int], sp.Expr]) -> sp.Expr:
    """Parse `text` to a sympy expression; `resolve(name, column)` maps identifiers."""
    hit = _NAME_FREE.get(text)
    if hit is not None:
        return hit
    named = False

    def tracked(name: str, column: int) -> sp.Expr:
        nonlocal named
        named = True
        return resolve(name, column)

    value = _parse_value(text, tracked)
    if not named and len(_NAME_FREE) < _NAME_FREE_KEEP:
        _NAME_FREE[text] = value
    return value


def _parse_value(text: str, resolve: Callable[[str, int], sp.Expr]) -> sp.Expr:
    if len(text) > MAX_EXPR_CHARS:
        raise ExprError(f"value longer than {MAX_EXPR_CHARS} characters: expected a number "
                        "or a short expression", 1)
    if _NON_FINITE_TEXT.match(text):
        col = len(text) - len(text.lstrip(" \t")) + 1
        raise ExprError(f"{text.strip()!r} is not finite: {_FINITE_HINT}", col)
    tokens = _tokenize(text)
    if not tokens:
        raise ExprError("empty value: expected a number, `pi`, or a named constant", 1)
    pos = 0
    depth = 0

    def peek() -> tuple[str, str, int] | None:
        return tokens[pos] if pos < len(tokens) else None

    def take() -> tuple[str, str, int]:
        nonlocal pos
        tok = tokens[pos]
        pos += 1
        return tok

    def nest(col: int) -> None:
        nonlocal depth
        depth += 1
        if depth > MAX_DEPTH:
            raise ExprError(f"expression nested more than {MAX_DEPTH} levels deep: expected "
                            "a simpler value", col)

    def expr() -> sp.Expr:
        value = term()
        while (t := peek()) and t[0] == "op" and t[1] in ("+", "-"):
            take()
            rhs = term()
            value = _check_growth(value + rhs if t[1] == "+" else value - rhs, t[2])
        return value

    def term() -> sp.Expr:
        value = factor()
        while (t := peek()) and t[0] == "op" and t[1] in ("*", "/"):
            take()
            rhs = factor()
            if t[1] == "/":
                if rhs.is_zero:
                    raise ExprError("division by zero: expected a non-zero divisor", t[2])
                value = value / rhs
            else:
                value = value * rhs
            value = _check_growth(value, t[2])
        return value

    def factor() -> sp.Expr:
        nonlocal depth
        t = peek()
        if t and t[0] == "op" and t[1] in ("+", "-"):
            take()
            nest(t[2])
            value = factor()
            depth -= 1
            return -value if t[1] == "-" else value
        return power()

    def power() -> sp.Expr:
        nonlocal depth
        base = atom()
        t = peek()
        if t and t[0] == "op" and t[1] in ("^", "**"):
            take()
            nest(t[2])
            start = peek()
            exponent = factor()
            depth -= 1
            if not exponent.is_number:
                raise ExprError("exponent must be a plain number, not a named constant",
                                start[2] if start else t[2])
            if base.is_number:
                b, x = abs(complex(base)), complex(exponent).real
                if b == 0 and x < 0:
                    raise ExprError("division by zero (0 to a negative power): expected a "
                                    "non-zero base", t[2])
                if b != 0 and abs(x * math.log10(b)) > 308:
                    raise ExprError("power out of the range of a double: expected a "
                                    "finite, normal number", t[2])
            elif abs(complex(exponent)) > 64:
                raise ExprError("exponent of a named constant must be at most 64 in "
                                "magnitude", start[2] if start else t[2])
            return check_finite(base ** exponent, t[2])
        return base

    def atom() -> sp.Expr:
        nonlocal depth
        t = peek()
        if t is None:
            raise ExprError("value ends early: expected a number or a name", len(text) + 1)
        kind, tok, col = take()
        nxt = peek()
        degrees = nxt is not None and (nxt[1] == "deg" or nxt[1] == "°")
        if kind == "num":
            exp10 = re.search(r"[eE]([+-]?[0-9]+)", tok)
            if exp10 and (len(exp10.group(1)) > 6 or abs(int(exp10.group(1))) > 400):
                raise ExprError(f"number {shorten(tok)} is out of the range of a double: "
                                f"{_FINITE_HINT}", col)
            if re.fullmatch(r"[0-9]+", tok, re.ASCII):
                value: sp.Expr = sp.Integer(tok)
            elif degrees:
                value = sp.Rational(tok)  # exact decimal: -17.5deg is exactly -7*pi/72
            else:
                f = float(tok)
                if not math.isfinite(f):
                    raise ExprError(f"number {shorten(tok)} is not finite (overflows a "
                                    f"double): {_FINITE_HINT}", col)
                if f == 0 and re.search(r"[1-9]", tok.split("e")[0].split("E")[0]):
                    raise ExprError(f"number {shorten(tok)} underflows a double to 0: "
                                    "expected 0 or a number of at least about 1e-308", col)
                value = sp.Float(f)
            value = check_finite(value, col, f"number {shorten(tok)}")
        elif kind == "name":
            if tok == "pi":
                value = sp.pi
            elif tok == "deg":
                raise ExprError("`deg` must follow a number, e.g. `-90deg`", col)
            elif tok.lower() in _NON_FINITE_NAMES:
                raise ExprError(f"{tok!r} is not finite: {_FINITE_HINT}", col)
            else:
                value = resolve(tok, col)
        elif tok == "(":
            nest(col)
            value = expr()
            close = peek()
            if close is None or close[1] != ")":
                if close is None:  # point at the '(' that is never closed
                    raise ExprError("unbalanced parenthesis: '(' is never closed: expected "
                                    "`)`", col)
                raise ExprError(f"unexpected {shorten(close[1])!r}: expected an operator "
                                "or `)`", close[2])
            take()
            depth -= 1
        elif tok == ")":
            raise ExprError("unbalanced parenthesis: ')' without a matching '('", col)
        else:
            raise ExprError(f"unexpected {tok!r}: expected a number or a name", col)
        nxt = peek()
        if nxt is not None and (nxt[1] == "deg" or nxt[1] == "°"):
            take()
            value = value * sp.pi / 180
        return value

    result = expr()
    rest = peek()
    if rest is not None:
        if rest[1] == ")":
            raise ExprError("unbalanced parenthesis: ')' without a matching '('", rest[2])
        raise ExprError(f"unexpected {shorten(rest[1])!r} after the value: expected an "
                        "operator (+ - * / ^) or the end of the value", rest[2])
    return check_finite(result, 1)


__all__ = ["parse_value", "check_finite", "shorten", "ExprError", "MAX_EXPR_CHARS"]
