"""Every notebook runs top to bottom as a script."""

from __future__ import annotations

import os
import runpy
from pathlib import Path

import pytest

NOTEBOOKS = sorted((Path(__file__).resolve().parents[2] / "notebooks").glob("*.py"))


def test_there_are_notebooks():
    assert NOTEBOOKS


@pytest.mark.parametrize("notebook", NOTEBOOKS, ids=lambda p: p.stem)
def test_notebook_runs(notebook, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    monkeypatch.setenv("LAUNDRY_NOTEBOOK_TEST", "1")
    namespace = runpy.run_path(str(notebook), run_name="__main__")
    assert os.listdir(tmp_path), f"{notebook.name} wrote no outputs"
    assert namespace.get("scenario") is not None
