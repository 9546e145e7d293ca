"""pytest set-up for tests/cflib: Bitcraze's cflib, unmodified, as the ground station of the
Crazyflie emulator (`artiqn fake-crazyflie`).

cflib is a test dependency that lives outside the project: by default in ../shared/vendor
next to the source tree, or wherever ARTIQN_CFLIB_VENDOR points (the folder that holds cflib/
and the libusb_package stand-in). The emulator binary comes from ARTIQN_BIN (ctest passes it),
else build/artiqn. A missing piece is a usage error, so the run FAILS naming it; it never
passes or skips silently.
"""
import os
import sys
import tempfile
from pathlib import Path

import pytest

SOURCE_DIR = Path(__file__).resolve().parents[2]

MISSING_PACKAGES_HINT = (
    "Debian's python3-numpy python3-scipy python3-yaml python3-usb python3-packaging "
    "(ARTIQN_SETUP_TEST=1 scripts/setup installs them)")


def _vendor_dir():
    override = os.environ.get("ARTIQN_CFLIB_VENDOR")
    return Path(override) if override else SOURCE_DIR.parent / "shared" / "vendor"


def _artiqn_binary():
    override = os.environ.get("ARTIQN_BIN")
    return Path(override) if override else SOURCE_DIR / "build" / "artiqn"


def pytest_configure(config):
    vendor = _vendor_dir()
    if not (vendor / "cflib" / "crtp" / "udpdriver.py").is_file():
        raise pytest.UsageError(
            f"tests/cflib need Bitcraze's cflib, but {vendor / 'cflib'} is missing "
            "(expected ../shared/vendor/cflib beside the source tree, or set "
            "ARTIQN_CFLIB_VENDOR to the folder holding cflib/ and libusb_package.py)")
    sys.path.insert(0, str(vendor))
    try:
        import cflib.crtp  # noqa: F401  (the import is the check)
        import cflib.positioning.motion_commander  # noqa: F401
    except ImportError as e:
        raise pytest.UsageError(
            f"cflib in {vendor} does not import ({e}); it needs {MISSING_PACKAGES_HINT}")
    binary = _artiqn_binary()
    if not os.access(binary, os.X_OK):
        raise pytest.UsageError(
            f"the emulator binary {binary} is missing (build the artiqn target, or set "
            "ARTIQN_BIN to it)")
    config.artiqn_binary = str(binary)
    import cflib.crtp
    cflib.crtp.init_drivers()


@pytest.fixture
def artiqn_binary(request):
    return request.config.artiqn_binary


@pytest.fixture
def emulator(artiqn_binary):
    """A fresh emulated Crazyflie per test (a drone locked by one test is not the next's)."""
    from support import Emulator
    emu = Emulator(artiqn_binary)
    yield emu
    emu.stop()


@pytest.fixture
def toc_cache_dir():
    with tempfile.TemporaryDirectory(prefix="cflib-toc-") as d:
        yield d
