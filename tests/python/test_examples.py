"""The numpy-only example runs as a user would run it, and reaches the goal."""
import os
import subprocess
import sys

from conftest import PYTHON_DIR, SOURCE_DIR


def test_the_numpy_example_flies_to_the_goal():
    example = os.path.join(SOURCE_DIR, "engine", "python", "examples", "reactive_numpy.py")
    env = dict(os.environ, PYTHONPATH=PYTHON_DIR or os.path.join(SOURCE_DIR, "build", "python"))
    out = subprocess.run([sys.executable, example, "--episodes", "20"], env=env, check=True,
                         capture_output=True, text=True, timeout=120).stdout
    last = out.strip().splitlines()[-1]
    assert last.startswith("success rate"), out
    assert float(last.split()[2]) >= 0.5, out
