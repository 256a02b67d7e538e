"""Commented scenario templates written by ``springskin new``.

Each template is a runnable scenario with a comment on every choice a user makes first;
``@NAME@`` and ``@FILE@`` stand for the new scenario's name and file.
"""

from __future__ import annotations

import re
from importlib import resources
from pathlib import Path

from springskin.errors import InvalidName, SpringskinError

__all__ = ["TEMPLATES", "template_text", "write_template"]

#: The templates: name -> what it shows.
TEMPLATES: dict[str, str] = {
    "base": "a mobile base drives past a ball (planar task, base sensors)",
    "arm": "the end effector follows a line around a ball (position task, full skin)",
    "two-robots": "two robots cross paths beside a box (two [[robot]] tables)",
}


def template_text(template: str, name: str, file: str) -> str:
    """A template's text with its name and file filled in.

    Raises:
        InvalidName: no such template (lists them).
    """
    if template not in TEMPLATES:
        raise InvalidName("template", template, TEMPLATES)
    text = resources.files(__name__).joinpath(f"{template}.toml").read_text(encoding="utf-8")
    return text.replace("@NAME@", name).replace("@FILE@", file)


def write_template(name: str, template: str = "base", *, out: Path | None = None) -> Path:
    """Write a new scenario file from a template.

    Args:
        name: the scenario's name (letters, digits, ``_`` and ``-``), also the file's stem.
        template: one of :data:`TEMPLATES`.
        out: the file to write; default ``<name>.toml`` in the current folder.

    Returns:
        The file written.

    Raises:
        SpringskinError: a bad name, or the file exists already (never overwritten).
        InvalidName: no such template.
    """
    if not re.fullmatch(r"[A-Za-z0-9_\-]+", name):
        raise SpringskinError(
            f"scenario name {name!r}: expected letters, digits, _ and - only (it names the "
            "file and the output folder)"
        )
    path = Path(out) if out is not None else Path(f"{name}.toml")
    if path.exists():
        raise SpringskinError(f"{path}: exists already; pick another name or remove it")
    text = template_text(template, name, str(path))
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text, encoding="utf-8")
    return path
