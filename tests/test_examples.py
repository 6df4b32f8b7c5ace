"""The examples run (CI runs them through this test) and print what they
promise: a verified design, an exact fuzzy rewrite, a written report."""

import re
import runpy
from pathlib import Path

import pytest

EXAMPLES = sorted((Path(__file__).parent.parent / "examples").glob("*.py"))


def _exact_rewrite(out: str) -> None:
    gap = float(re.search(r"largest state difference after 20 s: (\S+)", out).group(1))
    assert gap < 1e-6  # the fuzzy model is an exact rewrite of the nonlinear one


def _verified(out: str) -> None:
    assert re.search(r"^\S+\s+verified\s+gamma \d", out, re.M), out


def _report_written(out: str) -> None:
    _verified(out)
    assert Path(re.search(r"^report: (.+)$", out, re.M).group(1)).is_file()


def _trim(out: str) -> None:
    assert "open-loop poles:" in out and re.search(r"trim family: alpha -?\d", out)


CHECKS = {"a310_open_loop": _exact_rewrite, "closed_loop_report": _report_written,
          "compare_gs_vs_pdc": _verified, "design_from_script": _verified, "f16_trim_and_linearize": _trim}


def test_every_example_has_a_check():
    assert {p.stem for p in EXAMPLES} == set(CHECKS)


@pytest.mark.parametrize("path", EXAMPLES, ids=[p.stem for p in EXAMPLES])
def test_example_runs(path, capsys, monkeypatch, tmp_path):
    monkeypatch.setenv("TSDESIGN_SMOKE", "1")  # coarser grids, shorter flights
    monkeypatch.setattr("sys.argv", [str(path), "f16_gs_vs_pdc", str(tmp_path / "out")])
    runpy.run_path(str(path), run_name="__main__")
    CHECKS[path.stem](capsys.readouterr().out)


def test_readme_script_runs(tmp_path, monkeypatch):
    readme = (Path(__file__).parent.parent / "README.md").read_text()
    code = readme.split("```python\n", 1)[1].split("```", 1)[0]
    monkeypatch.chdir(tmp_path)
    exec(compile(code, "README.md", "exec"), {})
    lines = (tmp_path / "glide.csv").read_text().splitlines()
    assert len(lines) > 100 and "," in lines[0]  # a header and 30 s of samples at 0.05 s
