"""Fixtures shared by every test folder: the small robot files of a user (not shipped)."""

from __future__ import annotations

from pathlib import Path

import pytest
from hypothesis import settings

from springskin._jit import jit_enabled

DATA = Path(__file__).parent / "data"

# No property test asserts a time: on shared machines a first call that loads a cached kernel
# can take a second, which hypothesis's default 200 ms deadline would call a failure.
settings.register_profile("springskin", deadline=None)
settings.load_profile("springskin")


@pytest.fixture(scope="session")
def arm3_xml() -> Path:
    """A 3-joint arm as MJCF, with a ``tool`` site and speed limits in a custom numeric."""
    return DATA / "robots" / "arm3.xml"


@pytest.fixture(scope="session")
def arm2_urdf() -> Path:
    """A 2-joint arm as URDF, with a fixed ``tool`` link and ``<limit velocity>``."""
    return DATA / "robots" / "arm2.urdf"


@pytest.fixture(params=["kernel", "numpy"])
def backend(request: pytest.FixtureRequest, monkeypatch: pytest.MonkeyPatch) -> str:
    """Run the test once with the compiled kernels and once with ``SPRINGSKIN_NO_JIT=1``.

    Components read the switch when they are built (controllers, kinematics, sensors, the
    simulation's contact scan), so everything a test builds follows it. Use it as an argument
    or with ``pytestmark = pytest.mark.usefixtures("backend")`` (the form that hypothesis
    tests need).
    """
    if request.param == "numpy":
        monkeypatch.setenv("SPRINGSKIN_NO_JIT", "1")
    else:
        monkeypatch.delenv("SPRINGSKIN_NO_JIT", raising=False)
    if jit_enabled() != (request.param == "kernel"):
        pytest.fail(f"the {request.param} backend could not be switched on")
    return request.param
