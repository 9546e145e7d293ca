"""The Python module's tests: run by ctest (tests/CMakeLists.txt) with ARTIQN_PYTHON_DIR (the
built package), ARTIQN_BINARY (the CLI, the reference each result is held against),
ARTIQN_SOURCE_DIR (models/) and ARTIQN_VENDOR (the unmodified Gymnasium 1.4.0 the checks run
against, ../shared/vendor beside the checkout)."""
import os
import sys

import pytest

PYTHON_DIR = os.environ.get("ARTIQN_PYTHON_DIR", "")
SOURCE_DIR = os.environ.get("ARTIQN_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", ".."))
BINARY = os.environ.get("ARTIQN_BINARY", os.path.join(SOURCE_DIR, "build", "artiqn"))
VENDOR = os.environ.get("ARTIQN_VENDOR", os.path.join(SOURCE_DIR, "..", "shared", "vendor"))
for p in (PYTHON_DIR or os.path.join(SOURCE_DIR, "build", "python"), VENDOR):
    if p not in sys.path:
        sys.path.insert(0, p)


def model(name):
    return os.path.join(SOURCE_DIR, "models", name)


@pytest.fixture(scope="session")
def gymnasium():
    """Gymnasium itself, never a stand-in: a test that needs it fails, naming what is missing."""
    try:
        import gymnasium as gym
    except ImportError as err:
        pytest.fail(f"Gymnasium is not importable from {VENDOR} ({err}): put the unmodified "
                    "Gymnasium 1.4.0 there or set ARTIQN_VENDOR; its Debian dependencies are "
                    "python3-numpy python3-cloudpickle python3-typing-extensions")
    assert gym.__version__.startswith("1."), gym.__version__
    return gym
