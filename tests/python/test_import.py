"""``import hsl`` stays light: it does not import gymnasium (about 200 ms), and the Gymnasium envs are still
registered once gymnasium is imported, in either order."""

import subprocess
import sys

import pytest

pytest.importorskip("gymnasium")


def run(code: str) -> str:
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    return out.stdout.strip()


def test_import_hsl_does_not_import_gymnasium():
    assert run("import sys, hsl; print('gymnasium' in sys.modules)") == "False"


@pytest.mark.parametrize("order", ["import hsl, gymnasium", "import gymnasium, hsl"])
def test_the_envs_are_registered_in_either_import_order(order):
    code = (f"{order}\nimport gymnasium\n"
            "print(sorted(i for i in gymnasium.registry if i.startswith('hsl/')))\n"
            "print(type(gymnasium.make('hsl/Stand-v0').unwrapped).__name__)")
    assert run(code).splitlines() == ["['hsl/Stand-v0', 'hsl/Walk-v0']", "StandEnv"]
