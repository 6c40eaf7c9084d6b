"""A tiny, safe arithmetic language for derived study values (``warpsph.studies.study``).

    "0.01 * 400 / initial.particles"        "sqrt(params.h_factor) * 2"        "-(2 ** 3)"

Grammar: numbers, dotted names (looked up by a callback), + - * / ** %, unary + -, parentheses and
the functions sqrt, min, max, abs, round, log, log10, exp. The text is parsed with Python's ``ast``
module (parsing never runs code) and only the node types above are walked; everything else
(attribute access on values, subscripts, comprehensions, strings, keywords, ...) is refused with a
message. Nothing is ``eval``-ed.
"""

from __future__ import annotations

import ast
import math
import operator
from typing import Any, Callable

__all__ = ["ExpressionError", "evaluate", "names"]


class ExpressionError(ValueError):
    """A malformed or disallowed expression, an unknown name, or a bad operation."""


_BINARY = {
    ast.Add: operator.add,
    ast.Sub: operator.sub,
    ast.Mult: operator.mul,
    ast.Div: operator.truediv,
    ast.Pow: operator.pow,
    ast.Mod: operator.mod,
}
_UNARY = {ast.UAdd: operator.pos, ast.USub: operator.neg}
_FUNCTIONS = {
    "sqrt": (math.sqrt, 1),
    "abs": (abs, 1),
    "round": (round, 1),
    "log": (math.log, 1),
    "log10": (math.log10, 1),
    "exp": (math.exp, 1),
    "min": (min, None),
    "max": (max, None),
}
_MAX_LENGTH = 400
_MAX_EXPONENT = 1000.0  # bounds x ** y so that no expression can take long to evaluate


def _dotted(node: ast.AST) -> str | None:
    """'initial.particles' for Attribute(Name('initial'), 'particles'); None if not a name chain."""
    parts = []
    while isinstance(node, ast.Attribute):
        parts.append(node.attr)
        node = node.value
    if isinstance(node, ast.Name):
        parts.append(node.id)
        return ".".join(reversed(parts))
    return None


def _parse(text: str) -> ast.AST:
    if not isinstance(text, str):
        raise ExpressionError(f"expected an expression (string), got {text!r}")
    if len(text) > _MAX_LENGTH:
        raise ExpressionError(f"expression longer than {_MAX_LENGTH} characters")
    try:
        return ast.parse(text.strip(), mode="eval").body
    except SyntaxError:
        raise ExpressionError(
            f"cannot parse {text!r} (numbers, dotted keys, + - * / ** %, parentheses, {', '.join(_FUNCTIONS)})"
        ) from None


def names(text: str) -> list[str]:
    """The dotted names an expression refers to (function names excluded)."""
    found = []

    def walk(node):
        name = _dotted(node)
        if name is not None:
            found.append(name)
            return
        if isinstance(node, ast.Call):
            for arg in node.args:
                walk(arg)
            return
        for child in ast.iter_child_nodes(node):
            walk(child)

    walk(_parse(text))
    return found


def evaluate(text: str, lookup: Callable[[str], Any]) -> float | int:
    """Value of ``text``; ``lookup(dotted_name)`` returns a number or raises KeyError."""
    tree = _parse(text)

    def value(node):
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                raise ExpressionError(f"only numbers are allowed, got {node.value!r}")
            return node.value
        name = _dotted(node)
        if name is not None:
            try:
                v = lookup(name)
            except KeyError:
                raise ExpressionError(f"unknown name '{name}'") from None
            if isinstance(v, bool) or not isinstance(v, (int, float)):
                raise ExpressionError(f"'{name}' is {v!r}, not a number")
            return v
        if isinstance(node, ast.BinOp) and type(node.op) in _BINARY:
            a, b = value(node.left), value(node.right)
            if isinstance(node.op, ast.Pow) and (abs(b) > _MAX_EXPONENT or abs(a) > 1e300):
                raise ExpressionError(f"exponent too large in {text!r}")
            try:
                out = _BINARY[type(node.op)](a, b)
            except (ZeroDivisionError, OverflowError, ValueError) as exc:
                raise ExpressionError(f"{exc} in {text!r}") from None
            if isinstance(out, complex):
                raise ExpressionError(f"complex result in {text!r}")
            return out
        if isinstance(node, ast.UnaryOp) and type(node.op) in _UNARY:
            return _UNARY[type(node.op)](value(node.operand))
        if (
            isinstance(node, ast.Call)
            and isinstance(node.func, ast.Name)
            and node.func.id in _FUNCTIONS
            and not node.keywords
        ):
            fn, arity = _FUNCTIONS[node.func.id]
            if (arity is not None and len(node.args) != arity) or not node.args:
                raise ExpressionError(f"{node.func.id}() takes {arity or 'one or more'} argument(s)")
            args = [value(a) for a in node.args]
            try:
                return fn(*args)
            except (ValueError, OverflowError) as exc:
                raise ExpressionError(f"{node.func.id}: {exc} in {text!r}") from None
        raise ExpressionError(f"{type(node).__name__} is not allowed in an expression: {text!r}")

    out = value(tree)
    if isinstance(out, float) and not math.isfinite(out):
        raise ExpressionError(f"{text!r} is not finite")
    return out
