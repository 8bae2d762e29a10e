"""What `pip install` gives: `loopdyn --version` is the project's version, and `--help` names the
model-format document at a path that exists in the installed package (not the source tree)."""
import re
import shutil
import subprocess
import sys
import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _loopdyn(site, *argv) -> str:
    env = {"PYTHONPATH": str(site), "PATH": "/usr/bin:/bin", "HOME": str(site)}
    done = subprocess.run([sys.executable, "-m", "loopdyn.cli", *argv], capture_output=True, text=True, env=env,
                          cwd=site, timeout=120)
    assert done.returncode == 0, done.stderr
    return done.stdout


def test_installed_package_has_its_version_and_format_document(tmp_path):
    source = tmp_path / "source"              # a copy: building leaves build/ and *.egg-info behind
    shutil.copytree(ROOT / "src", source / "src", ignore=shutil.ignore_patterns("__pycache__", "*.egg-info"))
    for name in ("pyproject.toml", "README.md"):
        shutil.copy(ROOT / name, source / name)
    site = tmp_path / "site"
    subprocess.run([sys.executable, "-m", "pip", "install", "--quiet", "--no-deps", "--target", str(site),
                    str(source)], check=True, capture_output=True, timeout=600)
    version = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["version"]
    assert _loopdyn(site, "--version").strip() == f"loopdyn {version}"
    named = Path(re.search(r"its format: (\S+)\)", _loopdyn(site, "--help")).group(1))
    assert named.is_relative_to(site) and named.is_file()
    assert named.read_text() == (ROOT / "src" / "loopdyn" / "model-format.md").read_text()
    assert (ROOT / "docs" / "model-format.md").read_text() == named.read_text()     # the repository's link to it
