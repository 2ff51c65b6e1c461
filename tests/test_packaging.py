import os
import subprocess
import sys
import zipfile
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


@pytest.fixture(scope="module")
def wheel(tmp_path_factory):
    out = tmp_path_factory.mktemp("wheel")
    subprocess.run([sys.executable, "-m", "pip", "wheel", "--no-deps", "--no-build-isolation",
                    "-q", "-w", str(out), str(ROOT)], check=True, capture_output=True)
    (path,) = out.glob("diva_rl-*.whl")
    return path


def test_wheel_holds_the_models_and_the_namespace(wheel):
    names = zipfile.ZipFile(wheel).namelist()
    for expected in ("diva/models/hill_car.xml", "diva/models/bicycle.xml",
                     "diva/models/README.md", "diva/tasks/bicycle.py", "diva/tasks/randlov.py",
                     "diva/tasks/hill_car.py", "diva/viz/__init__.py", "diva/cli.py"):
        assert expected in names


def test_mjcf_loads_from_the_installed_wheel(wheel, tmp_path):
    # A wheel of pure Python is importable as a zip: put it first on the path, run from
    # an unrelated directory, and check that `diva` and its MJCF come from the wheel.
    code = ("import diva, diva.models; from diva import tasks; "
            "env = tasks.load('hill_car', 'reach_top'); env.reset(); "
            "bike = tasks.load('bicycle', 'balance'); bike.reset(); "
            "print(diva.__file__); print(env.physics.model.nq, bike.physics.model.nq)")
    env = dict(os.environ, PYTHONPATH=str(wheel))
    done = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, env=env,
                          capture_output=True, text=True, check=True)
    module_file, nq_car, nq_bike = done.stdout.split()
    assert module_file.startswith(str(wheel)) and (nq_car, nq_bike) == ("2", "11")
