"""Run the geometry and proximity tests once with the numpy reference and once with the kernels."""

from __future__ import annotations

import pytest


@pytest.fixture(scope="module", params=[False, True], ids=["numpy", "kernel"])
def both_paths(request):
    """Switch ``jit=None`` (the default) to the numpy reference or to the compiled kernels."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("SPRINGSKIN_NO_JIT", "0" if request.param else "1")
        yield request.param
