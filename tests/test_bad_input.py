"""Bad input at the command line: one clear line naming the thing, exit code 2,
no traceback, no output written.  A table: command, expected fragment."""

from __future__ import annotations

import pytest

from tsdesign.cli import main

CASES = [
    (["trim", "f16", "--airspeed", "150", "--altitude", "3000", "--gamma-deg", "89"],
     "needs throttle 1.126, beyond its position limits"),
    (["trim", "f16", "--airspeed", "490", "--altitude", "0"], "Mach 1.440, beyond the thrust tables"),
    (["trim", "f16", "--airspeed", "5"], "--altitude is required"),
    (["trim", "f16", "--airspeed", "150", "--altitude", "3000", "--gear-height", "5"], "--gear-height does not apply"),
    (["trim", "nope"], "known: a310, f16 (in"),
    (["validate", "f16", "--out", "{tmp}/v"], "is a 'f16' plant, not 'a310'"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}", "--time-scale", "0"], "--time-scale"),
    (["simulate", "f16_gs_vs_pdc", "{tmp}"], "missing ['controller.npz'"),
    (["polytope", "f16_mrc_hinf", "--out", "{tmp}/file"], "is an existing file"),
    (["table", "{tmp}"], "no such results file"),
]


@pytest.mark.parametrize("argv, fragment", CASES, ids=[" ".join(c[0][:2]) + f" #{k}" for k, c in enumerate(CASES)])
def test_bad_input_is_one_line_and_exit_2(argv, fragment, tmp_path, capsys):
    (tmp_path / "file").write_text("x")
    before = sorted(p.name for p in tmp_path.iterdir())
    assert main([a.replace("{tmp}", str(tmp_path)) for a in argv]) == 2
    cap = capsys.readouterr()
    assert fragment in cap.err, cap.err
    assert cap.err.count("\n") == 1 and "Traceback" not in cap.err
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # nothing written
