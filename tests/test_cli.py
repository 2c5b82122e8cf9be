"""The ``ocp`` command: the section registry names real examples, a section runs its example
and reports the example's numbers, its verdict follows the example's checks (a failing or
crashing example fails the section), skips, and the error exits (nothing ran, bad names,
no examples folder). Only ``ocp.cli`` is imported: tests never import the demo package."""

import ast
import importlib.metadata
import re
from pathlib import Path

import pytest

from ocp.cli import SECTIONS, main

EXAMPLES = Path(__file__).resolve().parents[1] / "examples"


def test_every_section_names_examples_with_a_main():
    assert len(SECTIONS) == len(set(SECTIONS)) >= 10
    for name, section in SECTIONS.items():
        assert section.title and section.examples, name
        for stem, kwargs in section.examples:
            tree = ast.parse((EXAMPLES / f"{stem}.py").read_text())
            main_def = next(n for n in tree.body
                            if isinstance(n, ast.FunctionDef) and n.name == "main")
            params = [a.arg for a in main_def.args.args + main_def.args.kwonlyargs]
            assert params[0] == "outdir" and set(kwargs) <= set(params), (stem, kwargs)


def test_list_prints_the_sections(capsys):
    assert main(["demo", "--list"]) == 0
    assert capsys.readouterr().out.split() == list(SECTIONS)


def test_a_section_runs_its_example_and_reports_its_numbers(tmp_path, capsys):
    assert main(["demo", "--only", "arm_falling", "--out", str(tmp_path)]) == 0
    out = capsys.readouterr().out
    # the example's own figures, written where the demo was told
    assert sorted(p.name for p in tmp_path.glob("*.png")) == ["arm_falling_joints.png",
                                                              "arm_falling_path.png"]
    # the example's numbers, printed: the energy drift of the fall (< 1e-6 for CVODES at
    # 1e-10, conservation of T + V) and the kinetic energy released (tens of J for a PUMA)
    drift = float(re.search(r"puma_falling: relative energy drift = (\S+)", out).group(1))
    kinetic = float(re.search(r"puma_falling: max kinetic energy \[J\] = (\S+)", out).group(1))
    assert 0 <= drift < 1e-6 and kinetic > 1.0
    assert "1 of 1 sections passed" in out


def _fake_examples(folder: Path, body: str) -> None:
    folder.mkdir()
    (folder / "puma_falling.py").write_text(
        '"""A stand-in example."""\n\n\ndef main(outdir, **kwargs):\n' + body)


@pytest.mark.parametrize("body, verdict, code", [
    ('    return {"value": 1.5, "checks": {"goal reached": False}}\n',
     "check goal reached: FAILED", 1),
    ('    raise RuntimeError("boom")\n', "crashed", 1),
    ('    return {"value": 1.5, "checks": {}}\n', "value = 1.5", 1),       # nothing checked
    ('    return {"value": 1.5, "checks": {"goal reached": True}}\n', "check goal reached: ok",
     0),
])
def test_the_verdict_follows_the_examples_checks(tmp_path, capsys, monkeypatch, body, verdict,
                                                 code):
    _fake_examples(tmp_path / "examples", body)
    monkeypatch.setenv("OCP_EXAMPLES", str(tmp_path / "examples"))
    assert main(["demo", "--only", "arm_falling", "--out", str(tmp_path / "out")]) == code
    out = capsys.readouterr().out
    assert verdict in out
    assert ("PASS" in out) == (code == 0) and ("FAIL" in out) == (code == 1)


def test_missing_optional_package_is_a_skip_and_nothing_run_is_an_error(tmp_path, capsys,
                                                                         monkeypatch):
    real = importlib.metadata.distribution

    def without_robot_data(name):
        if name == "example-robot-data":
            raise importlib.metadata.PackageNotFoundError(name)
        return real(name)

    monkeypatch.setattr(importlib.metadata, "distribution", without_robot_data)
    assert main(["demo", "--only", "wbid", "--out", str(tmp_path)]) == 1
    captured = capsys.readouterr()
    assert "SKIPPED (needs the Solo12 URDF" in captured.out
    assert "0 of 0 sections passed, 1 skipped (wbid)" in captured.out
    assert "no section ran" in captured.err
    assert not list(tmp_path.glob("*.png"))


def test_unknown_section_is_refused():
    with pytest.raises(SystemExit, match="unknown section"):
        main(["demo", "--only", "nonsense"])


def test_no_examples_folder_is_an_error_exit(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("OCP_EXAMPLES", str(tmp_path / "nowhere"))
    assert main(["demo", "--only", "arm_falling", "--out", str(tmp_path)]) == 1
    assert "pip install -e ." in capsys.readouterr().err
