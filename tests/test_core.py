"""The core alone: ``pip install springskin`` without the ``sim`` extra runs the method.

Each test runs a fresh interpreter in which the extras' packages cannot be imported (a finder
on ``sys.meta_path`` refuses them, as if they were not installed): examples/minimal.py runs,
a SkinController with a controller object and a shipped skin file steps, the skin files read
without pydantic give the very skins read with it, and the ``springskin`` command says in
one line which extra to install.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from springskin.robot.skin import PRESET_NAMES, preset

ROOT = Path(__file__).parent.parent
#: The packages of the extras (sim, peers, cluster), absent from a core install.
EXTRAS = ("typer", "rich", "pydantic", "matplotlib", "viser", "daqp", "qpsolvers", "mink", "ray")

_BLOCK = f"""
import importlib.abc, sys

BLOCKED = {set(EXTRAS)!r}


class _NotInstalled(importlib.abc.MetaPathFinder):
    def find_spec(self, name, path=None, target=None):
        if name.split(".")[0] in BLOCKED:
            raise ModuleNotFoundError(f"No module named {{name!r}}", name=name)
        return None


sys.meta_path.insert(0, _NotInstalled())
"""

_CHECK = """
loaded = sorted({m.split(".")[0] for m in sys.modules} & BLOCKED)
assert not loaded, loaded
"""


def _core(code: str, *args: str) -> subprocess.CompletedProcess[str]:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src"), "MPLBACKEND": "Agg"}
    script = _BLOCK + textwrap.dedent(code) + _CHECK
    return subprocess.run(
        [sys.executable, "-c", script, *args],
        capture_output=True,
        text=True,
        env=env,
        cwd=ROOT,
        timeout=900,
    )


def test_the_blocker_blocks() -> None:
    out = _core("import pydantic")
    assert out.returncode != 0 and "No module named 'pydantic'" in out.stderr


def test_the_minimal_example_runs_without_the_extras() -> None:
    out = _core("import runpy; runpy.run_path('examples/minimal.py', run_name='__main__')")
    assert out.returncode == 0, out.stderr
    last = out.stdout.strip().splitlines()[-1]
    assert last.startswith("after 3 s the hand is ") and "mm from the goal" in last
    assert float(last.split()[6]) < 1.0  # under a millimetre, as with the extras


def test_a_controller_object_and_a_skin_file_step_without_the_extras() -> None:
    code = """
    import json
    import numpy as np
    from springskin import NSB, Arctan, Escape, Gains, SkinController, Target

    ctl = SkinController("youbot", skin="full17",
                         controller=NSB(Arctan(50.0), Gains(1, 2), escape=Escape(0.5)))
    q = np.zeros(ctl.n)
    ball = np.array([0.6, 0.0, 0.15])
    lam = []
    for _ in range(200):
        sp = ctl.prepare(q)
        off = ball - sp.pos
        c = np.linalg.norm(off, axis=1)
        cmd = ctl.step(c - 0.05, off / c[:, None], np.ones(ctl.N, bool),
                       Target(np.array([0.45, 0.1, 0.35])))
        lam.append(cmd.diagnostics.lam)
        q = q + cmd.qdot * ctl.dt
    print(json.dumps({"name": ctl.name, "N": ctl.N, "lam": max(lam),
                      "finite": bool(np.isfinite(q).all()), "moved": float(np.abs(q).max())}))
    """
    out = _core(code)
    assert out.returncode == 0, out.stderr
    got = json.loads(out.stdout.strip().splitlines()[-1])
    assert got["name"] == "nsb-arctan" and got["N"] == 17 and got["finite"]
    assert got["lam"] > 0.5 and got["moved"] > 1e-3  # the springs and the path both acted


def test_skin_files_read_without_pydantic_are_the_same_skins(tmp_path: Path) -> None:
    code = """
    import sys
    import numpy as np
    from springskin.robot.skin import PRESET_NAMES, preset

    arrays = {}
    for name in PRESET_NAMES:
        s = preset(name)
        for key in ("positions", "normals", "rest_length", "threshold", "range", "enabled"):
            arrays[f"{name}.{key}"] = getattr(s, key)
    np.savez(sys.argv[1], **arrays)
    """
    out = _core(code, str(tmp_path / "skins.npz"))
    assert out.returncode == 0, out.stderr
    plain = np.load(tmp_path / "skins.npz")
    for name in PRESET_NAMES:
        s = preset(name)  # through the file schema (pydantic is installed here)
        for key in ("positions", "normals", "rest_length", "threshold", "range", "enabled"):
            assert np.array_equal(plain[f"{name}.{key}"], getattr(s, key)), (name, key)


@pytest.mark.parametrize(
    ("sensor", "words"),
    [
        ({"threshold": 0.5}, ("sensor[0] ('s')", "threshold <= rest_length <= range")),
        ({"range": float("inf")}, ("sensor[0] ('s').range", "finite")),
        ({"normal": [0.0, 0.0, 0.0]}, ("sensor[0] ('s').normal", "non-zero")),
        ({"colour": 1.0}, ("sensor[0] ('s').colour", "unknown field")),
        ({"position": [0.0, 0.0]}, ("sensor[0] ('s').position", "3 finite numbers")),
    ],
)
def test_a_broken_skin_file_without_pydantic_names_the_field(sensor, words) -> None:
    good = {"name": "s", "link": "base_link", "position": [0.0, 0.0, 0.1]}
    good |= {"normal": [1.0, 0.0, 0.0], "rest_length": 0.3, "threshold": 0.2, "range": 0.5}
    code = """
    import json
    from springskin.errors import InvalidFile
    from springskin.robot.skin import parse_skin

    try:
        parse_skin({"sensor": [json.loads(sys.argv[1])]}, "my_skin.toml")
    except InvalidFile as err:
        print(err)
    """
    out = _core(code, json.dumps(good | sensor))
    assert out.returncode == 0, out.stderr
    msg = out.stdout.strip()
    assert msg.startswith("my_skin.toml: "), msg
    for word in words:
        assert word in msg, (word, msg)


def test_the_command_names_the_extra_in_one_line() -> None:
    out = _core("from springskin.console import main; main()", "run", "case1")
    assert out.returncode == 1
    assert out.stdout == "" and "Traceback" not in out.stderr
    lines = out.stderr.strip().splitlines()
    assert len(lines) == 1 and "pip install 'springskin[sim]'" in lines[0]
    assert "typer" in lines[0]


def test_the_command_runs_the_command_line_with_the_extras() -> None:
    env = {**os.environ, "PYTHONPATH": str(ROOT / "src")}
    code = "import sys; sys.argv[1:] = ['--help']; from springskin.console import main; main()"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, env=env, timeout=300
    )
    assert out.returncode == 0, out.stderr
    assert "run" in out.stdout and "Usage" in out.stdout
