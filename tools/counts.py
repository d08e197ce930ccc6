"""The size counts of issue 23, measured on ``src/pneustudy``.

    python tools/counts.py            # the counts, one line each
    python tools/counts.py --list     # and the modules / functions / lines behind them

- modules over 600 lines (physical lines of the file);
- functions over 80 code lines (lines of a ``def`` that hold code: no blank line, comment or
  docstring line), nested functions counted on their own and not in their parent;
- string tests of the actuator: a comparison (``==``, ``!=``, ``in``, ``not in``) with the
  literal ``"force"`` or ``"valve"``, outside the actuator registry (``pneustudy/actuators``).
"""
from __future__ import annotations

import argparse
import ast
import io
import sys
import tokenize
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "pneustudy"
MODULE_LINES = 600
FUNCTION_LINES = 80
ACTUATOR_NAMES = {"force", "valve"}
REGISTRY = ("actuators",)


def _code_lines(text: str) -> set[int]:
    """Line numbers that hold a token other than a comment, a newline or a docstring."""
    tree = ast.parse(text)
    doc_lines: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, ast.ClassDef, ast.FunctionDef, ast.AsyncFunctionDef)):
            body = getattr(node, "body", [])
            if body and isinstance(body[0], ast.Expr) and isinstance(getattr(body[0], "value", None), ast.Constant) \
                    and isinstance(body[0].value.value, str):
                doc_lines.update(range(body[0].lineno, body[0].end_lineno + 1))
    lines: set[int] = set()
    skip = {tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE, tokenize.INDENT, tokenize.DEDENT,
            tokenize.ENDMARKER, tokenize.ENCODING}
    for tok in tokenize.generate_tokens(io.StringIO(text).readline):
        if tok.type in skip:
            continue
        for ln in range(tok.start[0], tok.end[0] + 1):
            if ln not in doc_lines:
                lines.add(ln)
    return lines


def _functions(tree: ast.AST):
    for node in ast.walk(tree):
        if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)):
            yield node


def _own_lines(fn: ast.AST) -> set[int]:
    """The lines of ``fn`` minus those of the functions (and classes) nested in it."""
    own = set(range(fn.lineno, fn.end_lineno + 1))
    for node in ast.walk(fn):
        if node is not fn and isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
            own -= set(range(node.lineno, node.end_lineno + 1))
    return own


def _is_actuator_test(node: ast.AST) -> bool:
    if not isinstance(node, ast.Compare):
        return False
    parts = [node.left, *node.comparators]
    ops_ok = any(isinstance(op, (ast.Eq, ast.NotEq, ast.In, ast.NotIn)) for op in node.ops)
    if not ops_ok:
        return False
    for p in parts:
        if isinstance(p, ast.Constant) and p.value in ACTUATOR_NAMES:
            return True
        if isinstance(p, (ast.Tuple, ast.List, ast.Set)) and any(
                isinstance(e, ast.Constant) and e.value in ACTUATOR_NAMES for e in p.elts):
            return True
    return False


def measure(src: Path = SRC) -> dict[str, list[str]]:
    big_modules, big_functions, actuator_tests = [], [], []
    for path in sorted(src.rglob("*.py")):
        rel = path.relative_to(src.parent).as_posix()
        text = path.read_text()
        n = text.count("\n") + (0 if text.endswith("\n") else 1)
        if n > MODULE_LINES:
            big_modules.append(f"{rel}: {n} lines")
        tree = ast.parse(text)
        code = _code_lines(text)
        for fn in _functions(tree):
            k = len(_own_lines(fn) & code)
            if k > FUNCTION_LINES:
                big_functions.append(f"{rel}:{fn.lineno} {fn.name}: {k} code lines")
        in_registry = any(part in REGISTRY for part in path.relative_to(src).with_suffix("").parts)
        if not in_registry:
            for node in ast.walk(tree):
                if _is_actuator_test(node):
                    actuator_tests.append(f"{rel}:{node.lineno}")
    return {"modules over 600 lines": big_modules,
            "functions over 80 code lines": big_functions,
            "actuator string tests outside the registry": actuator_tests}


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--list", action="store_true", help="also list what is counted")
    args = ap.parse_args(argv)
    for name, items in measure().items():
        print(f"{name}: {len(items)}")
        if args.list:
            for item in items:
                print(f"    {item}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
