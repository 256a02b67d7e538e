"""The ``springskin`` command: the command line when the ``sim`` extra is installed.

``pip install springskin`` is the method alone (:class:`springskin.SkinController` and what it
needs); the command line, the simulator, reports and figures come with
``pip install 'springskin[sim]'``. Without them the command says so in one line (exit 1)
instead of failing on the first missing import.
"""

from __future__ import annotations

import importlib.util
import sys

__all__ = ["SIM_PACKAGES", "main", "missing_sim_packages"]

#: The packages of the ``sim`` extra the command line imports.
SIM_PACKAGES = ("typer", "rich", "pydantic", "matplotlib")


def missing_sim_packages() -> list[str]:
    """The packages of :data:`SIM_PACKAGES` that cannot be imported."""
    out = []
    for name in SIM_PACKAGES:
        try:
            found = importlib.util.find_spec(name) is not None
        except (ImportError, ValueError):  # a broken or blocked installation
            found = False
        if not found:
            out.append(name)
    return out


def main() -> None:
    """Run the command line, or say in one line which extra to install."""
    missing = missing_sim_packages()
    if missing:
        print(
            "springskin: the command line needs the simulator extra: "
            f"pip install 'springskin[sim]' (missing: {', '.join(missing)})",
            file=sys.stderr,
        )
        raise SystemExit(1)
    from springskin.cli import app

    app()
