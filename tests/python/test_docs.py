"""docs/python.md: its `python` blocks run, in order, in one session, from a folder where
data/ is the repository's (their outputs go to that temporary folder)."""
import os
import re

import pytest

SRC = os.path.abspath(os.environ.get("ARARAT_SOURCE_DIR", os.path.join(os.path.dirname(__file__), "..", "..")))
DOC = os.path.join(SRC, "docs", "python.md")


def test_python_md_examples_run(tmp_path, monkeypatch, capsys):
    pytest.importorskip("xarray")
    with open(DOC, encoding="utf-8") as f:
        blocks = re.findall(r"^```python\n(.*?)^```", f.read(), flags=re.S | re.M)
    assert len(blocks) >= 8
    os.symlink(os.path.join(SRC, "data"), tmp_path / "data")
    monkeypatch.chdir(tmp_path)
    session = {"__name__": "docs_python_md"}
    for i, code in enumerate(blocks):
        exec(compile(code, f"{DOC} (python block {i + 1})", "exec"), session)
    out = capsys.readouterr().out
    # a few of the results the page shows in its comments
    assert "40.0 0.05 (0.0, 20.0, 40.0, 60.0)" in out
    assert "sun.zenith_deg must be in [0, 90) degrees (got 95.000000)" in out
    assert "unknown key 'sun.zenit_deg' (did you mean 'zenith_deg'?)" in out
    assert "job.toml 2 scene.objects: file not found: ./nothere.obj" in out
    assert "brf bidirectional reflectance factor" in out
    assert os.path.getsize(tmp_path / "out" / "python-doc" / "pp.png") > 1000
    assert os.path.exists(tmp_path / "out" / "python-doc" / "canopy.nc")
    # scenes from numpy, generators, structure, plots
    assert "<ararat.Scene 'two-layer discs': 1 triangles, 2000 discs, 1 planes; 50 clones, 4 materials>" in out
    assert "9549 2.9999" in out and "144 0.919" in out and "0.919 41.7" in out
    assert os.path.getsize(tmp_path / "out" / "python-doc" / "polar.png") > 1000
    assert os.path.exists(tmp_path / "out" / "python-doc" / "scene" / "discs.matlib")
