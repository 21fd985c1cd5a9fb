# SPDX-License-Identifier: BSD-3-Clause
"""skyvis/_core.pyi against the compiled module: the same public names, the same members, and
for every function the parameter names and which ones have defaults, as pybind11 writes them in
each function's signature line (its docstring)."""
from __future__ import annotations

import ast
import re

import pytest

from conftest import ROOT
from skyvis import _core

STUB = ast.parse((ROOT / "python" / "skyvis" / "_core.pyi").read_text(encoding="utf-8"))


def public(names):
    return {n for n in names if not n.startswith("_") or n == "__init__"}


def stub_members(body):
    """{name: FunctionDef or None (a constant or property)}"""
    out = {}
    for node in body:
        if isinstance(node, (ast.FunctionDef, ast.ClassDef)):
            out[node.name] = node
        elif isinstance(node, ast.AnnAssign):
            out[node.target.id] = None
    return out


def split_top(text):
    """Split a parameter list at the commas outside brackets."""
    parts, depth, cur = [], 0, ""
    for c in text:
        depth += c in "[("
        depth -= c in "])"
        if c == "," and depth == 0:
            parts.append(cur.strip())
            cur = ""
        else:
            cur += c
    if cur.strip():
        parts.append(cur.strip())
    return parts


def runtime_params(fn):
    """[(name, has_default)] from pybind11's signature line, without self."""
    line = fn.__doc__.splitlines()[0]
    m = re.match(r"\w+\((.*)\) -> ", line)
    assert m, line
    params = []
    for p in split_top(m.group(1)):
        name = p.split(":")[0].split("=")[0].strip()
        if name != "self":
            params.append((name, "=" in p))
    return params


def stub_params(node):
    args = [a.arg for a in node.args.args if a.arg != "self"]
    n_default = len(node.args.defaults)
    return [(a, i >= len(args) - n_default) for i, a in enumerate(args)]


MODULE = stub_members(STUB.body)


def test_the_stub_names_every_public_name_and_nothing_else():
    assert set(MODULE) == public(dir(_core))


@pytest.mark.parametrize("name", sorted(n for n, node in MODULE.items() if isinstance(node, ast.ClassDef)))
def test_class_members_and_signatures(name):
    cls = getattr(_core, name)
    members = stub_members(MODULE[name].body)
    runtime = public(n for n in dir(cls) if n not in dir(object) or n == "__init__")
    if "__init__" not in members:  # a class Python code cannot construct
        runtime.discard("__init__")
    assert set(members) == runtime, name
    for member, node in members.items():
        attr = getattr(cls, member)
        if isinstance(attr, property):
            assert any(isinstance(d, ast.Name) and d.id == "property" for d in node.decorator_list), member
        elif node is not None:
            assert stub_params(node) == runtime_params(attr), f"{name}.{member}"


@pytest.mark.parametrize("name", sorted(n for n, node in MODULE.items() if isinstance(node, ast.FunctionDef)))
def test_function_signatures(name):
    assert stub_params(MODULE[name]) == runtime_params(getattr(_core, name)), name
