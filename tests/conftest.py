"""Fixtures shared by every test folder: the small robot files of a user (not shipped)."""

from __future__ import annotations

from pathlib import Path

import pytest

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="session")
def arm3_xml() -> Path:
    """A 3-joint arm as MJCF, with a ``tool`` site and speed limits in a custom numeric."""
    return DATA / "robots" / "arm3.xml"


@pytest.fixture(scope="session")
def arm2_urdf() -> Path:
    """A 2-joint arm as URDF, with a fixed ``tool`` link and ``<limit velocity>``."""
    return DATA / "robots" / "arm2.urdf"
