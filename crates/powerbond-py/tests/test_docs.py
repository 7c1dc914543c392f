"""The tour of docs/python.md runs as written (from the repository's root)."""

import os
import re

from conftest import ROOT


def test_the_tour_of_docs_python_md_runs(monkeypatch):
    text = (ROOT / "docs" / "python.md").read_text()
    tour = text.split("## A tour", 1)[1]
    code = re.search(r"```python\n(.*?)```", tour, re.S).group(1)
    monkeypatch.chdir(ROOT)
    scope = {}
    exec(compile(code, "docs/python.md", "exec"), scope)
    pb = scope["pb"]
    assert isinstance(scope["r"], pb.SimResult) and isinstance(scope["sw"], pb.SweepResult)
    assert scope["sw"].runs == 3
