"""Rewrite reST inline markup in jaxbc's docstrings and comments as Markdown.

The API reference renders docstrings as Markdown (mkdocstrings), where reST's double
backticks and Sphinx roles show verbatim. This rewrites, in docstrings and `#` comments only
(never in code or other strings, found with Python's own tokenizer):

* ``` ``x`` ``` -> `` `x` `` (a literal containing a backtick keeps double backticks, with
  spaces, as Markdown allows); where a literal is wrapped onto a line that Markdown would read
  as a list item (`- weight`), the line break moves back by a word;
* with `--roles` only, `` :func:`x` ``, `` :class:`~a.b.C` `` and the other Python-domain
  roles -> `` `x` ``, `` `C` `` (the tilde: the last name only). Without it roles stay: the
  site turns each into a link to the object's page (docs/_ext/sphinx_roles.py), which plain
  backticks would lose.

Usage::

    python scripts/fix_docstring_markup.py            # rewrite jaxbc/ in place
    python scripts/fix_docstring_markup.py --check    # list what would change; exit 1 if any

A file is written only when it changes and still compiles to the same code (its AST, less
docstrings, is compared before and after), so only docstrings and comments can change.
"""

from __future__ import annotations

import argparse
import ast
import io
import re
import sys
import tokenize
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

_DOUBLE = re.compile(r"([ \t]*)``(?=\S)(.+?)(?<=\S)``", re.S)
#: A line that Markdown reads as the start of a block (a list item, a quote, a heading): a code
#: span wrapped onto it is cut in two.
_BLOCK_START = re.compile(r"\n([ \t]*)(?:[-+*>#]|\d+[.)])[ \t]")
_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|data|attr|meth|obj|exc|const):`(~?)([^`<>]+)`")


def fix_text(text: str, roles: bool = False) -> str:
    """The Markdown form of reST inline markup in one docstring or comment."""

    def role(m: re.Match) -> str:
        target = m.group(2).strip()
        return f"`{target.rsplit('.', 1)[-1] if m.group(1) else target}`"

    def literal(m: re.Match) -> str:
        space, body = m.group(1), m.group(2)
        while block := _BLOCK_START.search(body):
            # move the line break back to the literal's previous space, so that the wrapped
            # line starts with a word (`pressure_force - weight`), not a list marker
            p, indent = block.start(), block.group(1)
            line_start = body.rfind("\n", 0, p) + 1
            q = body.rfind(" ", line_start, p)
            if q > line_start:
                body = f"{body[:q]}\n{indent}{body[q + 1 : p]} {body[p:].lstrip()}"
            else:  # one word before the break: the whole literal starts on the next line
                space = "\n" + indent
                body = f"{body[:p]} {body[p:].lstrip()}"
        return space + (f"`` {body} ``" if "`" in body else f"`{body}`")

    return _DOUBLE.sub(literal, _ROLE.sub(role, text) if roles else text)


def _docstring_tokens(source: str) -> set[tuple[int, int]]:
    """Start positions (line, column) of the string tokens that are docstrings."""
    starts = set()
    for node in ast.walk(ast.parse(source)):
        if isinstance(node, ast.Module | ast.ClassDef | ast.FunctionDef | ast.AsyncFunctionDef):
            body = node.body
            if body and isinstance(body[0], ast.Expr) and isinstance(body[0].value, ast.Constant):
                if isinstance(body[0].value.value, str):
                    starts.add((body[0].lineno, body[0].col_offset))
    # attribute docstrings: a bare string right after an assignment, as mkdocstrings reads them
    for node in ast.walk(ast.parse(source)):
        for field in ("body", "orelse"):
            stmts = getattr(node, field, None)
            if not isinstance(stmts, list):
                continue
            for prev, stmt in zip(stmts, stmts[1:], strict=False):
                if (
                    isinstance(prev, ast.Assign | ast.AnnAssign)
                    and isinstance(stmt, ast.Expr)
                    and isinstance(stmt.value, ast.Constant)
                    and isinstance(stmt.value.value, str)
                ):
                    starts.add((stmt.lineno, stmt.col_offset))
    return starts


def fix_source(source: str, roles: bool = False) -> str:
    """`source` with its docstrings' and comments' reST markup rewritten as Markdown."""
    docstrings = _docstring_tokens(source)
    lines = source.splitlines(keepends=True)
    offsets = [0]
    for line in lines:
        offsets.append(offsets[-1] + len(line))
    edits = []  # (start, end, new text)
    for tok in tokenize.generate_tokens(io.StringIO(source).readline):
        if tok.type == tokenize.COMMENT or (
            tok.type == tokenize.STRING and tok.start in docstrings
        ):
            new = fix_text(tok.string, roles)
            if new != tok.string:
                start = offsets[tok.start[0] - 1] + tok.start[1]
                end = offsets[tok.end[0] - 1] + tok.end[1]
                edits.append((start, end, new))
    for start, end, new in reversed(edits):
        source = source[:start] + new + source[end:]
    return source


def _code_only(source: str) -> str:
    """The AST of `source` without docstrings: what must not change."""
    tree = ast.parse(source)
    for node in ast.walk(tree):
        for field in ("body", "orelse", "finalbody"):
            stmts = getattr(node, field, None)
            if isinstance(stmts, list):
                setattr(
                    node,
                    field,
                    [
                        s
                        for s in stmts
                        if not (
                            isinstance(s, ast.Expr)
                            and isinstance(s.value, ast.Constant)
                            and isinstance(s.value.value, str)
                        )
                    ],
                )
    return ast.dump(tree)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("paths", nargs="*", type=Path, default=[ROOT / "jaxbc"])
    parser.add_argument("--check", action="store_true", help="change nothing; exit 1 if needed")
    parser.add_argument("--roles", action="store_true", help="Sphinx roles -> backticks too")
    args = parser.parse_args(argv)
    files = sorted(q for p in args.paths for q in ([p] if p.is_file() else p.rglob("*.py")))
    changed = 0
    for path in files:
        old = path.read_text(encoding="utf-8")
        new = fix_source(old, args.roles)
        if new == old:
            continue
        if _code_only(new) != _code_only(old):  # pragma: no cover - a bug in this script
            print(f"{path}: the rewrite would change code; left alone", file=sys.stderr)
            continue
        changed += 1
        print(f"{path.relative_to(ROOT) if path.is_relative_to(ROOT) else path}")
        if not args.check:
            path.write_text(new, encoding="utf-8")
    verb = "would change" if args.check else "changed"
    print(f"{verb} {changed} of {len(files)} files", file=sys.stderr)
    return 1 if args.check and changed else 0


if __name__ == "__main__":
    sys.exit(main())
