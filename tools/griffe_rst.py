r"""A griffe extension for the API reference: the docstrings' reStructuredText bits as Markdown.

springskin's docstrings are Google style with a few Sphinx roles and directives
(``:class:`~springskin.control.params.Springs```, ``:math:`\lambda```, ``.. math::``). The API
pages (mkdocstrings, mkdocs.yml) render Markdown, so before a docstring is parsed this turns
a cross-reference role into a code span of its name, ``:math:`` into inline math and a
``.. math::`` block into display math for pymdownx.arithmatex. The docstrings stay as written.
"""

from __future__ import annotations

import re
import textwrap
from typing import Any

import griffe

ROLE = re.compile(r":(?:py:)?(?:class|func|meth|mod|attr|data|exc|obj|const|type):`([^`]+)`")
MATH = re.compile(r":math:`([^`]+)`")


def _name(target: str) -> str:
    m = re.fullmatch(r"(.*?)\s*<(.+)>", target)
    if m:  # `text <target>`
        return f"`{m.group(1)}`"
    if target.startswith("~"):
        return f"`{target[1:].rsplit('.', 1)[-1]}`"
    return f"`{target}`"


def _math_blocks(text: str) -> str:
    lines = text.split("\n")
    out: list[str] = []
    i = 0
    while i < len(lines):
        m = re.fullmatch(r"(\s*)\.\. math::\s*", lines[i])
        if not m:
            out.append(lines[i])
            i += 1
            continue
        indent = len(m.group(1))
        i += 1
        body: list[str] = []
        while i < len(lines) and (
            not lines[i].strip() or len(lines[i]) - len(lines[i].lstrip()) > indent
        ):
            body.append(lines[i])
            i += 1
        while body and not body[-1].strip():
            i -= 1
            body.pop()
        tex = textwrap.dedent("\n".join(body)).strip()
        if "&" in tex or "\\\\" in tex:
            tex = "\\begin{aligned}\n" + tex + "\n\\end{aligned}"
        pad = " " * indent
        out += [pad + "\\[", *(pad + t for t in tex.split("\n")), pad + "\\]"]
    return "\n".join(out)


def markdown(text: str) -> str:
    """A docstring's reStructuredText roles and math as Markdown."""
    text = _math_blocks(text)
    text = MATH.sub(lambda m: f"\\({m.group(1)}\\)", text)
    return ROLE.sub(lambda m: _name(m.group(1)), text)


class RstRoles(griffe.Extension):
    """Rewrite every docstring as it is loaded."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        """Rewrite the object's docstring, if it has one."""
        if obj.docstring is not None:
            obj.docstring.value = markdown(obj.docstring.value)
