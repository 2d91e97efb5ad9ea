"""Every notebook runs top to bottom as a script."""

from __future__ import annotations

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
    runpy.run_path(str(notebook), run_name="__main__")
    written = [p for p in tmp_path.rglob("*") if p.is_file()]
    assert written, f"{notebook.name} wrote no outputs"
    assert any(p.suffix == ".png" for p in written), f"{notebook.name} wrote no pictures"
