"""State, auxiliary-output and wrench arrays are read through the names in aerostat_ros/model/state.py, never by
bare number, anywhere else in the repository (code, tests, benchmarks).  The scan is syntactic (ast): a subscript
with an integer literal into a variable that holds such an array, and an array of such a size made from a literal
size, are refused."""

import ast
from pathlib import Path

import pytest

from aerostat_ros.model.state import AUX_SIZE, STATE_SIZE, WRENCH_SIZE

ROOT = Path(__file__).resolve().parents[1]
ALLOWED = {ROOT / "aerostat_ros" / "model" / "state.py"}
VECTORS = {"x", "xd", "x0", "x1", "xout", "state", "aux", "tau", "wrench", "tmp", "k1", "k2", "k3", "k4"}
ROWS = {"states", "taus", "out_x", "out_aux", "xs"}       # one state (wrench, output) a row
ATTRIBUTES = {"state", "x", "aux", "wrench", "states"}
SIZES = {STATE_SIZE, AUX_SIZE, WRENCH_SIZE}
ARRAY_MAKERS = {"zeros", "empty", "ones", "full"}


def _int(node):
    if isinstance(node, ast.UnaryOp):
        node = node.operand
    return isinstance(node, ast.Constant) and type(node.value) is int


def _bare(index):
    if _int(index):
        return True
    if isinstance(index, ast.Slice):
        return any(b is not None and _int(b) for b in (index.lower, index.upper))
    if isinstance(index, ast.List):
        return any(_int(e) for e in index.elts)
    return False


def _array_kind(value):
    if isinstance(value, ast.Name):
        return "rows" if value.id in ROWS else "vector" if value.id in VECTORS else None
    if isinstance(value, ast.Attribute) and value.attr in ATTRIBUTES:
        return "rows" if value.attr == "states" else "vector"
    return None


def bare_indices(source, name="<source>"):
    """'file:line: expression' for each bare index or literal size found in ``source``."""
    found = []
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Subscript):
            kind = _array_kind(node.value)
            index = node.slice
            if kind == "rows":
                index = index.elts[-1] if isinstance(index, ast.Tuple) else None
            if kind and index is not None and _bare(index):
                found.append(f"{name}:{node.lineno}: {ast.unparse(node)}")
        elif isinstance(node, ast.Call) and node.args:
            func = node.func
            fname = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
            first = node.args[0]
            sizes = first.elts if isinstance(first, ast.Tuple) else [first]
            if (fname in ARRAY_MAKERS or fname == "range") and any(
                    _int(s) and s.value in SIZES and (fname != "range" or s.value != WRENCH_SIZE) for s in sizes):
                found.append(f"{name}:{node.lineno}: {ast.unparse(node)}")
    return found


def python_files():
    for folder in ("aerostat_ros", "test", "benchmarks", "launch"):
        for path in sorted((ROOT / folder).rglob("*.py")):
            if path not in ALLOWED:
                yield path


def test_no_bare_index_into_state_output_or_wrench_arrays():
    found = [hit for path in python_files() for hit in bare_indices(path.read_text(), path.relative_to(ROOT))]
    assert not found, "use the names in aerostat_ros/model/state.py:\n" + "\n".join(found)


@pytest.mark.parametrize("bad", ["x[6] = 1.0", "y = trim.state[8]", "t = aux[0]", "v = x[6:9]",
                                 "states[:, 6] = u", "x = np.zeros(16)", "w = np.zeros((n, 6))",
                                 "rows = [i for i in range(16)]", "v = x[[6, 7]]"])
def test_the_scan_finds_bare_indices(bad):
    assert bare_indices(bad)


@pytest.mark.parametrize("good", ["x[U] = 1.0", "y = trim.state[W]", "t = aux[AUX_TENSION]", "v = x[VELOCITY]",
                                  "states[:, U] = u", "x = zero_state()", "first = out_x[0]",
                                  "last = res.states[-1]", "for i in range(3): pass", "v = x[[U, V, W]]"])
def test_the_scan_lets_names_pass(good):
    assert not bare_indices(good)
