"""Griffe extension: Sphinx cross-reference roles in docstrings become mkdocs links.

jaxbc's docstrings use Sphinx roles (`` :func:`fit` ``, `` :class:`~jaxbc.WuEtAl` ``), which
mkdocstrings would print verbatim. This turns each into a cross-reference to the object's page
in the API reference, `` [`fit`][jaxbc.fit.fit] ``, when the target is public (documented there),
and into inline code otherwise (private helpers, other libraries). A public target that does not
exist is a broken reference and fails `mkdocs build --strict`.

A `Raises` section written as prose ("Nothing: the arguments are not validated here ...")
rather than as NumPy items (an exception type, then its description) would be read as one
exception named by the whole sentence; it is shown as a note titled "Errors" instead.
"""

from __future__ import annotations

import re

import griffe

#: A NumPy `Raises` heading whose first line is prose, not an exception's name.
_PROSE_RAISES = re.compile(
    r"^(\s*)Raises\n\1-{3,}\n(?=\1(?![A-Z]\w*(?:Error|Exception|Warning)\b)\S)", re.M
)
_ROLE = re.compile(r":(?:py:)?(?:func|class|mod|data|attr|meth|obj|exc|const):`(~?)([^`<>]+)`")


class SphinxRoles(griffe.Extension):
    def on_package(self, *, pkg: griffe.Module, **kwargs) -> None:
        if pkg.name != "jaxbc":
            return
        # canonical path (jaxbc._src....) -> public path; and every public path
        canonical: dict[str, str] = {}
        public: set[str] = {"jaxbc"}
        for name, mod in pkg.modules.items():
            if name.startswith("_") or name == "apps":
                continue
            public.add(mod.path)
            for member_name, member in mod.members.items():
                if member.is_alias and not member_name.startswith("_"):
                    canonical.setdefault(member.target_path, f"{mod.path}.{member_name}")
                    public.add(f"{mod.path}.{member_name}")
        for member_name, member in pkg.members.items():
            if member.is_alias and not member_name.startswith("_"):
                canonical.setdefault(member.target_path, f"jaxbc.{member_name}")
                public.add(f"jaxbc.{member_name}")

        def link(obj: griffe.Object, m: re.Match) -> str:
            tilde, target = m.group(1), m.group(2).strip()
            shown = target.rsplit(".", 1)[-1] if tilde else target
            dest = None
            if target in public:
                dest = target
            elif target in canonical:
                dest = canonical[target]
            else:  # relative to the docstring's module (or class)
                scopes = [obj.module.path]
                if obj.parent is not None:
                    scopes.insert(0, obj.parent.path)
                if obj.is_class:
                    scopes.insert(0, obj.path)
                for scope in scopes:
                    if f"{scope}.{target}" in canonical:
                        dest = canonical[f"{scope}.{target}"]
                        break
            return f"[`{shown}`][{dest}]" if dest else f"`{shown}`"

        def walk(obj: griffe.Object) -> None:
            if obj.docstring is not None:
                value = _ROLE.sub(lambda m: link(obj, m), obj.docstring.value)
                # griffe shows an unknown NumPy heading as an admonition with that title
                value = _PROSE_RAISES.sub(r"\1Errors\n\1------\n", value)
                obj.docstring.value = value
            for member in obj.members.values():
                if not member.is_alias:
                    walk(member)

        walk(pkg)
