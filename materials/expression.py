"""A law written as an arithmetic expression in the stretch ``a``: ``expr:(a-1)+5*(a-1)**3``.

The text is parsed into a Python syntax tree and only a small language is accepted: numbers,
the name ``a`` (and the constants ``pi`` and ``e``), ``+ - * / **``, unary minus, and calls
of numpy's elementary functions listed in :data:`FUNCTIONS`. Every node of the tree is checked,
and the checked tree (never the text) is compiled into a function ``law(a)`` whose only names
are those functions and constants, so a law from a command line or a file cannot run code.
The same function serves numpy arrays, the complex step and numba, which compiles it for the
compiled kernels. The law itself is a :class:`~cosserat_strings.materials.from_callable.FromCallable`:
its slope by complex step (checked against a central difference at construction) and its
energy by quadrature.
"""
from __future__ import annotations

import ast
import copy
import functools
import math
import sys

import numpy as np

from ..framework.core.errors import InputError
from .from_callable import FromCallable, from_callable

PREFIX = "expr:"

#: The functions an expression may call, by the names it uses.
FUNCTIONS = {name: getattr(np, name) for name in (
    "exp", "log", "log1p", "expm1", "sqrt", "sin", "cos", "tan", "arctan", "sinh", "cosh", "tanh",
    "arcsinh", "abs", "maximum", "minimum")}
CONSTANTS = {"pi": math.pi, "e": math.e}
_BINARY = (ast.Add, ast.Sub, ast.Mult, ast.Div, ast.Pow)
_UNARY = (ast.USub, ast.UAdd)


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
        self.function = self._function()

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
            if not isinstance(node.op, _BINARY):
                self._refuse(node, f"the operator {type(node.op).__name__}")
            self._check(node.left)
            self._check(node.right)
        elif isinstance(node, ast.UnaryOp):
            if not isinstance(node.op, _UNARY):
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
        return self.function(a)

    def derivative(self):
        """``dg/da`` as a Python function, from the tree by the rules of differentiation
        (exact; :func:`_derivative`)."""
        return _as_function(_derivative(self._tree) or ast.Constant(0.0), "slope", PREFIX + self.text)

    def _function(self):
        return _as_function(self._tree, "law", PREFIX + self.text)

    def __repr__(self):
        return f"Expression({self.text!r})"


def _as_function(tree, name, label):
    """A checked tree as a Python function ``name(a)``: the tree is compiled (never its text),
    with its names bound to :data:`FUNCTIONS` and :data:`CONSTANTS` alone (and ``sign``, which
    derivatives use), so the same function serves numpy arrays, complex steps and numba."""
    args = ast.arguments(posonlyargs=[], args=[ast.arg(arg="a")], kwonlyargs=[], kw_defaults=[], defaults=[])
    body = [ast.Return(value=copy.deepcopy(tree))]
    extra = {"type_params": []} if sys.version_info >= (3, 12) else {}
    module = ast.Module(body=[ast.FunctionDef(name=name, args=args, body=body, decorator_list=[], returns=None,
                                              **extra)], type_ignores=[])
    namespace = {"__builtins__": {}, "sign": np.sign, **FUNCTIONS, **CONSTANTS}
    exec(compile(ast.fix_missing_locations(module), label, "exec"), namespace)  # noqa: S102 - a checked tree
    return namespace[name]


def _num(value):
    return ast.Constant(float(value))


def _op(left, op, right):
    return ast.BinOp(left=left, op=op(), right=right)


def _call(name, *args):
    return ast.Call(func=ast.Name(id=name, ctx=ast.Load()), args=list(args), keywords=[])


def _times(du, expr):
    """``du * expr``; None where ``du`` is (a zero derivative)."""
    return None if du is None else _op(du, ast.Mult, expr)


def _neg(u):
    return None if u is None else ast.UnaryOp(op=ast.USub(), operand=u)


def _sum(u, v):
    """``u + v`` of two derivatives, either of which may be None (zero)."""
    return v if u is None else u if v is None else _op(u, ast.Add, v)


#: d f(u) / du of each function of one argument, as a tree in u.
_SLOPES = {
    "exp": lambda u: _call("exp", u),
    "expm1": lambda u: _call("exp", u),
    "log": lambda u: _op(_num(1), ast.Div, u),
    "log1p": lambda u: _op(_num(1), ast.Div, _op(_num(1), ast.Add, u)),
    "sqrt": lambda u: _op(_num(0.5), ast.Div, _call("sqrt", u)),
    "sin": lambda u: _call("cos", u),
    "cos": lambda u: ast.UnaryOp(op=ast.USub(), operand=_call("sin", u)),
    "tan": lambda u: _op(_num(1), ast.Div, _op(_call("cos", u), ast.Pow, _num(2))),
    "arctan": lambda u: _op(_num(1), ast.Div, _op(_num(1), ast.Add, _op(u, ast.Mult, u))),
    "sinh": lambda u: _call("cosh", u),
    "cosh": lambda u: _call("sinh", u),
    "tanh": lambda u: _op(_num(1), ast.Sub, _op(_call("tanh", u), ast.Pow, _num(2))),
    "arcsinh": lambda u: _op(_num(1), ast.Div, _call("sqrt", _op(_op(u, ast.Mult, u), ast.Add, _num(1)))),
    "abs": lambda u: _call("sign", u),
}


def _derivative(node):
    """The derivative in ``a`` of a checked tree, as a tree; None where it is zero."""
    if isinstance(node, ast.Constant):
        return None
    if isinstance(node, ast.Name):
        return _num(1) if node.id == "a" else None
    if isinstance(node, ast.UnaryOp):
        du = _derivative(node.operand)
        return du if du is None or isinstance(node.op, ast.UAdd) else ast.UnaryOp(op=ast.USub(), operand=du)
    if isinstance(node, ast.BinOp):
        u, v = node.left, node.right
        du, dv = _derivative(u), _derivative(v)
        if du is None and dv is None:
            return None
        if isinstance(node.op, (ast.Add, ast.Sub)):
            return _sum(du, dv if isinstance(node.op, ast.Add) else _neg(dv))
        if isinstance(node.op, ast.Mult):
            return _sum(_times(du, v), _times(dv, u))
        if isinstance(node.op, ast.Div):  # (du v - u dv) / v^2
            return _op(_sum(_times(du, v), _neg(_times(dv, u))), ast.Div, _op(v, ast.Mult, v))
        # u ** v: v u^(v-1) du for a constant exponent, else u^v (dv log u + v du / u)
        if dv is None:
            return _times(du, _op(v, ast.Mult, _op(u, ast.Pow, _op(v, ast.Sub, _num(1)))))
        du_v = _times(du, v)
        return _op(node, ast.Mult, _sum(_times(dv, _call("log", u)), None if du_v is None else _op(du_v, ast.Div, u)))
    # a call
    name, args = node.func.id, node.args
    if name in ("maximum", "minimum") and len(args) == 2:
        u, v = args
        du, dv = _derivative(u) or _num(0), _derivative(v) or _num(0)
        half_sum = _op(_num(0.5), ast.Mult, _op(du, ast.Add, dv))
        half_diff = _op(_op(_num(0.5), ast.Mult, _op(du, ast.Sub, dv)), ast.Mult, _call("sign", _op(u, ast.Sub, v)))
        return _op(half_sum, ast.Add if name == "maximum" else ast.Sub, half_diff)
    du = _derivative(args[0])
    return None if du is None else _times(du, _SLOPES[name](args[0]))


def is_expression(spec) -> bool:
    return isinstance(spec, str) and spec.startswith(PREFIX)


def expression_law(spec: str) -> FromCallable:
    """The law of ``expr:TEXT`` (:class:`InputError` for text outside the language, or a
    law that is not finite at a = 1 and 1.5); one instance per text, so that its compiled
    form is made once per process."""
    return _expression_law(spec[len(PREFIX):] if is_expression(spec) else spec)


@functools.lru_cache(maxsize=256)
def _expression_law(text: str) -> FromCallable:
    g = Expression(text)
    with np.errstate(all="ignore"):
        try:
            return from_callable(g.function, g.derivative(), label=PREFIX + text)
        except InputError as exc:
            raise InputError("material", PREFIX + text, exc.expected) from None
