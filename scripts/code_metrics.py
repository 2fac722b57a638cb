"""Print size and branching figures for a Python package tree, to compare one checkout with another.

    python scripts/code_metrics.py [PACKAGE_DIR=pinflex] [--top 15]

Every ``*.py`` file under PACKAGE_DIR is parsed (nothing is imported) and four sections are printed, each
headed by one line starting with ``==``:

1. lines per module, sorted by path, with a total: physical lines, and code lines (lines holding at
   least one token that is not a comment and not part of a docstring; blank lines, comment-only lines
   and the lines of module, class and function docstrings are not code);
2. the ``--top`` longest functions and methods: lines from the ``def`` line (decorators excluded) to the
   last line of the body, then the branch count;
3. the ``--top`` functions and methods by branch count;
4. the number of ``isinstance(...)`` calls per module (modules without any are left out), with a total.

Functions are named ``module:Qualified.name``; the module is dotted from PACKAGE_DIR's own name
(``pinflex/model/arm.py`` is ``pinflex.model.arm``, an ``__init__.py`` is its package), so that two
checkouts of the same package give the same names.  A function nested in another is ``outer.inner``.

Branch count, an approximation of cyclomatic complexity minus one, is the number of

* ``if`` statements, each ``elif`` counting as one more (``else`` counts nothing);
* ``for`` and ``while`` loops, also ``async for`` (their ``else`` counts nothing);
* ``except`` clauses of a ``try`` (``try``, ``else`` and ``finally`` count nothing);
* extra operands of a boolean operator (``a and b`` counts one, ``a or b or c`` two);
* conditional expressions (``x if c else y``);
* ``if`` clauses of comprehensions (their ``for`` clauses count nothing);
* ``case`` blocks of a ``match``,

in the function's body.  ``with``, ``assert``, ``return`` and ``break`` count nothing.  The bodies of
nested functions and classes are counted for those, not for the enclosing function; lambdas count for
the function that holds them.  Ties in the rankings are broken by name, so the output is deterministic.
"""

from __future__ import annotations

import argparse
import ast
import io
import tokenize
from dataclasses import dataclass, field
from pathlib import Path

NOT_CODE_TOKENS = frozenset({tokenize.ENCODING, tokenize.COMMENT, tokenize.NL, tokenize.NEWLINE,
                             tokenize.INDENT, tokenize.DEDENT, tokenize.ENDMARKER})
FUNCTION_NODES = (ast.FunctionDef, ast.AsyncFunctionDef)
SCOPE_NODES = (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)


@dataclass(frozen=True)
class FunctionStats:
    name: str
    lines: int
    branches: int


@dataclass
class ModuleStats:
    path: str
    lines: int
    code_lines: int
    isinstance_calls: int
    functions: list[FunctionStats] = field(default_factory=list)


def module_name(relative: Path) -> str:
    """``a/b/c.py`` -> ``a.b.c``, ``a/b/__init__.py`` -> ``a.b``."""
    parts = list(relative.with_suffix("").parts)
    if parts[-1] == "__init__" and len(parts) > 1:
        parts.pop()
    return ".".join(parts)


def docstring_spans(tree: ast.Module) -> list[tuple[tuple[int, int], tuple[int, int]]]:
    """(start, end) positions of the module, class and function docstrings."""
    spans = []
    for node in ast.walk(tree):
        if isinstance(node, (ast.Module, *SCOPE_NODES)) and node.body:
            first = node.body[0]
            if (isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant)
                    and isinstance(first.value.value, str)):
                spans.append(((first.lineno, first.col_offset), (first.end_lineno, first.end_col_offset)))
    return spans


def count_code_lines(source: bytes, tree: ast.Module) -> int:
    spans = docstring_spans(tree)
    lines: set[int] = set()
    for token in tokenize.tokenize(io.BytesIO(source).readline):
        if token.type in NOT_CODE_TOKENS:
            continue
        if token.type == tokenize.STRING and any(start <= token.start and token.end <= end
                                                 for start, end in spans):
            continue
        lines.update(range(token.start[0], token.end[0] + 1))
    return len(lines)


def branches_at(node: ast.AST) -> int:
    """Branches contributed by this one node (its children are counted separately)."""
    if isinstance(node, (ast.If, ast.For, ast.AsyncFor, ast.While, ast.IfExp, ast.ExceptHandler,
                         ast.match_case)):
        return 1
    if isinstance(node, ast.BoolOp):
        return len(node.values) - 1
    if isinstance(node, ast.comprehension):
        return len(node.ifs)
    return 0


def count_branches(function: ast.FunctionDef | ast.AsyncFunctionDef) -> int:
    """Branches in the body of ``function``, not descending into nested functions and classes."""
    count = 0
    pending: list[ast.AST] = list(function.body)
    while pending:
        node = pending.pop()
        if isinstance(node, SCOPE_NODES):
            continue
        count += branches_at(node)
        pending.extend(ast.iter_child_nodes(node))
    return count


def collect_functions(node: ast.AST, module: str, prefix: str = "") -> list[FunctionStats]:
    """Every function and method under ``node``, nested ones included, with qualified names."""
    found = []
    for child in ast.iter_child_nodes(node):
        if isinstance(child, SCOPE_NODES):
            qualified = f"{prefix}{child.name}"
            if isinstance(child, FUNCTION_NODES):
                lines = child.end_lineno - child.lineno + 1
                found.append(FunctionStats(f"{module}:{qualified}", lines, count_branches(child)))
            found.extend(collect_functions(child, module, f"{qualified}."))
        else:
            found.extend(collect_functions(child, module, prefix))
    return found


def count_isinstance_calls(tree: ast.Module) -> int:
    return sum(1 for node in ast.walk(tree) if isinstance(node, ast.Call)
               and isinstance(node.func, ast.Name) and node.func.id == "isinstance")


def measure_module(path: Path, root: Path) -> ModuleStats:
    relative = path.relative_to(root)
    source = path.read_bytes()
    tree = ast.parse(source, filename=str(path))
    return ModuleStats(path=relative.as_posix(), lines=len(source.splitlines()),
                       code_lines=count_code_lines(source, tree),
                       isinstance_calls=count_isinstance_calls(tree),
                       functions=collect_functions(tree, module_name(relative)))


def measure_package(package_dir: Path) -> list[ModuleStats]:
    root = package_dir.parent
    paths = sorted((path for path in package_dir.rglob("*.py")
                    if not any(part.startswith(".") or part == "__pycache__"
                               for part in path.relative_to(package_dir).parts)),
                   key=lambda path: path.relative_to(root).as_posix())
    return [measure_module(path, root) for path in paths]


def print_report(package_dir: Path, modules: list[ModuleStats], top: int) -> None:
    functions = [function for module in modules for function in module.functions]
    shown = top if top > 0 else len(functions)

    print(f"== lines per module in {package_dir}: physical, code (non-blank, non-comment, non-docstring)")
    for module in modules:
        print(f"{module.lines:7d} {module.code_lines:7d}  {module.path}")
    print(f"{sum(m.lines for m in modules):7d} {sum(m.code_lines for m in modules):7d}  "
          f"total ({len(modules)} modules, {len(functions)} functions)")

    print()
    print(f"== {shown} longest functions: lines (def to end of body), branches")
    for function in sorted(functions, key=lambda f: (-f.lines, f.name))[:shown]:
        print(f"{function.lines:7d} {function.branches:7d}  {function.name}")

    print()
    print(f"== {shown} functions with most branches: branches, lines")
    for function in sorted(functions, key=lambda f: (-f.branches, f.name))[:shown]:
        print(f"{function.branches:7d} {function.lines:7d}  {function.name}")

    print()
    print("== isinstance( calls per module (modules without any left out)")
    for module in modules:
        if module.isinstance_calls:
            print(f"{module.isinstance_calls:7d}  {module.path}")
    with_calls = sum(1 for module in modules if module.isinstance_calls)
    print(f"{sum(m.isinstance_calls for m in modules):7d}  total (in {with_calls} of {len(modules)} modules)")


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("package_dir", nargs="?", default="pinflex", type=Path,
                        help="package directory to measure (default: pinflex)")
    parser.add_argument("--top", type=int, default=15,
                        help="functions listed in each ranking (default: 15; 0 lists all)")
    args = parser.parse_args(argv)
    if not args.package_dir.is_dir():
        parser.error(f"not a directory: {args.package_dir}")
    if args.top < 0:
        parser.error("--top must be 0 or more")
    package_dir = args.package_dir.resolve()
    print_report(package_dir, measure_package(package_dir), args.top)


if __name__ == "__main__":
    main()
