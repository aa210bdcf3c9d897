"""The Panda description: the URDF and meshes come from the installed example-robot-data, never the repo."""

from __future__ import annotations

import subprocess
from pathlib import Path

import coadapt_study
from coadapt_study.description.panda import find_panda_urdf


def test_urdf_comes_from_the_installed_package_not_the_repo():
    path = find_panda_urdf()
    repo = Path(coadapt_study.__file__).resolve().parent.parent
    assert path.is_file() and "example-robot-data" in str(path)
    assert "site-packages" in path.parts  # an installed distribution (a venv may live inside the checkout)
    git = subprocess.run(["git", "ls-files"], cwd=repo, capture_output=True, text=True, check=False)
    tracked = git.stdout
    assert not [f for f in tracked.splitlines() if f.endswith((".urdf", ".stl", ".dae"))]
