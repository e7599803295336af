"""A law written as an arithmetic expression in the stretch ``a``: ``expr:(a-1)+5*(a-1)**3``.

The text is parsed into a Python syntax tree and only a small language is accepted: numbers,
the name ``a`` (and the constants ``pi`` and ``e``), ``+ - * / **``, unary minus, and calls
of numpy's elementary functions listed in :data:`FUNCTIONS`. The tree is evaluated node by
node by :class:`Expression`; nothing is ever passed to ``eval``, so a law from a command line
or a file cannot run code. The law itself is a :class:`~cosserat_strings.materials.from_callable.FromCallable`:
its slope by complex step (checked against a central difference at construction) and its
energy by quadrature.
"""
from __future__ import annotations

import ast
import math
import operator

import numpy as np

from ..framework.core.errors import InputError
from .from_callable import FromCallable, from_callable

PREFIX = "expr:"

#: The functions an expression may call, by the names it uses.
FUNCTIONS = {name: getattr(np, name) for name in (
    "exp", "log", "log1p", "expm1", "sqrt", "sin", "cos", "tan", "arctan", "sinh", "cosh", "tanh",
    "arcsinh", "abs", "maximum", "minimum")}
CONSTANTS = {"pi": math.pi, "e": math.e}
_BINARY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul, ast.Div: operator.truediv,
           ast.Pow: operator.pow}
_UNARY = {ast.USub: operator.neg, ast.UAdd: operator.pos}


class Expression:
    """A parsed expression in ``a``, callable on arrays (real or complex)."""

    def __init__(self, text: str):
        self.text = text
        try:
            tree = ast.parse(text.strip(), mode="eval")
        except SyntaxError as exc:
            raise InputError("material", PREFIX + text, f"an arithmetic expression in a ({exc.msg})") from None
        self._check(tree.body)
        self._tree = tree.body

    def _refuse(self, node, what):
        raise InputError("material", PREFIX + self.text,
                         f"an expression in a with numbers, + - * / **, and the functions "
                         f"{', '.join(FUNCTIONS)} ({what} is not allowed)")

    def _check(self, node):
        if isinstance(node, ast.Constant):
            if isinstance(node.value, bool) or not isinstance(node.value, (int, float)):
                self._refuse(node, f"the constant {node.value!r}")
        elif isinstance(node, ast.Name):
            if node.id != "a" and node.id not in CONSTANTS:
                self._refuse(node, f"the name {node.id!r}")
        elif isinstance(node, ast.BinOp):
            if type(node.op) not in _BINARY:
                self._refuse(node, f"the operator {type(node.op).__name__}")
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.UnaryOp):
            if type(node.op) not in _UNARY:
                self._refuse(node, f"the operator {type(node.op).__name__}")
            self._check(node.operand)
        elif isinstance(node, ast.Call):
            if not isinstance(node.func, ast.Name) or node.func.id not in FUNCTIONS:
                self._refuse(node, f"the call {ast.unparse(node.func)}(...)")
            if node.keywords or not node.args:
                self._refuse(node, f"the call {node.func.id}() without plain arguments")
            for arg in node.args:
                self._check(arg)
        else:
            self._refuse(node, f"{type(node).__name__}")

    def __call__(self, a):
        return self._eval(self._tree, a)

    def _eval(self, node, a):
        if isinstance(node, ast.Constant):
            return float(node.value)
        if isinstance(node, ast.Name):
            return a if node.id == "a" else CONSTANTS[node.id]
        if isinstance(node, ast.BinOp):
            return _BINARY[type(node.op)](self._eval(node.left, a), self._eval(node.right, a))
        if isinstance(node, ast.UnaryOp):
            return _UNARY[type(node.op)](self._eval(node.operand, a))
        return FUNCTIONS[node.func.id](*(self._eval(arg, a) for arg in node.args))

    def __repr__(self):
        return f"Expression({self.text!r})"


def is_expression(spec) -> bool:
    return isinstance(spec, str) and spec.startswith(PREFIX)


def expression_law(spec: str) -> FromCallable:
    """The law of ``expr:TEXT`` (:class:`InputError` for text outside the language, or a
    law that is not finite at a = 1 and 1.5)."""
    text = spec[len(PREFIX):] if is_expression(spec) else spec
    g = Expression(text)
    with np.errstate(all="ignore"):
        try:
            return from_callable(g, label=PREFIX + text)
        except InputError as exc:
            raise InputError("material", PREFIX + text, exc.expected) from None
