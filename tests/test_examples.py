import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("[0-9][0-9]_*.py"))


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.name for p in EXAMPLES])
def test_example_runs_headless(path, monkeypatch, tmp_path):
    monkeypatch.chdir(tmp_path)
    module = runpy.run_path(str(path))
    needs = module.get("NEEDS")
    if needs is not None and not Path(needs).exists():
        pytest.skip(f"{needs} is absent (../shared/data is not beside this checkout)")
    kwargs = {"n_frames": 20} if "real" in path.name else {}
    module["main"](**kwargs)
