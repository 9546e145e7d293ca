"""`cmake --install` puts a package that imports and runs outside the build tree."""
import os
import subprocess
import sys

from conftest import PYTHON_DIR


def test_cmake_install_gives_an_importable_package(tmp_path):
    build_dir = os.path.dirname(os.path.abspath(PYTHON_DIR)) if PYTHON_DIR else None
    assert build_dir and os.path.exists(os.path.join(build_dir, "CMakeCache.txt")), \
        f"ARTIQN_PYTHON_DIR must be BUILD/python, got {PYTHON_DIR!r}"
    subprocess.run(["cmake", "--install", build_dir, "--prefix", str(tmp_path), "--component",
                    "python"], check=True, capture_output=True)
    site = tmp_path / "lib" / f"python{sys.version_info.major}.{sys.version_info.minor}" / "dist-packages"
    code = ("import artiqn, sys; o, i = artiqn.NavEnv(scenario='eval', n_obs=2).reset(seed=4); "
            "print(artiqn.__file__); print(len(o))")
    out = subprocess.run([sys.executable, "-c", code], env=dict(os.environ, PYTHONPATH=str(site)),
                         cwd=tmp_path, check=True, capture_output=True, text=True).stdout.split()
    assert out[0].startswith(str(site)) and out[1] == "7"
