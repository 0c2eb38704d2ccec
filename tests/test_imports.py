"""Every module of the package imports, and every source file is tracked by git: a module that exists
only in a developer's tree (say, one that .gitignore hid) would break a fresh clone, not this checkout."""

from __future__ import annotations

import importlib
import pkgutil
import subprocess
from pathlib import Path

import softbot

SRC = Path(softbot.__file__).resolve().parent


def test_every_module_imports():
    names = [m.name for m in pkgutil.walk_packages([str(SRC)], prefix="softbot.")]
    assert len(names) > 80
    for name in names:
        importlib.import_module(name)


def test_no_source_file_is_ignored_by_git():
    root = SRC.parents[1]
    if not (root / ".git").exists():
        return  # an installed copy, not a checkout
    files = [str(p.relative_to(root)) for p in SRC.rglob("*") if p.suffix in (".py", ".toml", ".csv")
             and "__pycache__" not in p.parts]
    ignored = subprocess.run(["git", "check-ignore", "--no-index", *files], cwd=root, capture_output=True, text=True)
    assert ignored.stdout.strip() == "", f"ignored by .gitignore: {ignored.stdout.split()}"
