"""CLI conveniences (issue 16, item 6): ``designcalc cases``, ``designcalc new KIND --out FILE``,
an example in every verb's help, and ``simulate --method`` checked against the case's model kind."""

import tomllib

import pytest
from typer.testing import CliRunner

from designcalc.app import load_case, run
from designcalc.cli import _register_verbs, app, main

from conftest import CASES, shipped_cases

KINDS = ["sdof-step", "chain", "runup-sdof", "rig-sizing"]


def _error_lines(err: str) -> list[str]:
    return [line for line in err.splitlines() if line.strip()]


# ---- designcalc cases

def test_cases_lists_every_shipped_case(capsys):
    assert main(["cases"]) == 0
    out = capsys.readouterr().out.splitlines()
    expected = []
    for path in shipped_cases():
        info = tomllib.loads(path.read_text(encoding="utf-8"))["case"]
        expected.append((info["id"], info["model"], info["title"]))
    assert len(out) == len(expected)
    listed = [line.split(None, 2) for line in out]
    assert [row[0] for row in listed] == sorted(e[0] for e in expected)  # sorted by id
    assert {tuple(row) for row in listed} == set(expected)


def test_cases_skips_target_and_metrics_files(capsys):
    assert main(["cases"]) == 0
    ids = {line.split()[0] for line in capsys.readouterr().out.splitlines()}
    non_cases = [p for p in CASES.glob("*.toml") if "case" not in tomllib.loads(p.read_text(encoding="utf-8"))]
    assert non_cases  # the fit targets and measured metrics files beside the cases
    assert not ids & {p.stem for p in non_cases}


def test_cases_without_the_repository_exits_2_in_one_line(tmp_path, monkeypatch, capsys):
    from designcalc.cli import cases

    monkeypatch.setattr(cases, "cases_dir", lambda: tmp_path / "cases")
    assert main(["cases"]) == 2
    err = _error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "cases/" in err[0] and "Traceback" not in err[0]


# ---- designcalc new

@pytest.mark.parametrize("kind", KINDS)
def test_new_writes_a_commented_case_that_loads_and_runs(tmp_path, kind, capsys):
    import time

    out = tmp_path / f"my-{kind}.toml"
    assert main(["new", kind, "--out", str(out)]) == 0
    assert str(out) in capsys.readouterr().out
    text = out.read_text(encoding="utf-8")
    assert not list(tmp_path.glob(".*.tmp"))  # written atomically, no temporaries left
    doc = tomllib.loads(text)
    assert doc["case"]["model"] == kind and doc["case"]["id"] == f"my-{kind}"
    # every key line carries a comment (its meaning and unit)
    keys = [line for line in text.splitlines() if "=" in line and not line.lstrip().startswith(("#", "["))
            and not line.startswith(" ")]
    assert keys and all("#" in line for line in keys if not line.rstrip().endswith(("[", ","))), \
        [line for line in keys if "#" not in line]
    case = load_case(out)  # the written file itself, unchanged
    t0 = time.perf_counter()
    result = run(case)
    elapsed = time.perf_counter() - t0
    if elapsed >= 5.0:  # the first run in a process may include a one-off numba compile (cached on disk)
        t0 = time.perf_counter()
        result = run(case)
        elapsed = time.perf_counter() - t0
    assert elapsed < 5.0, f"the {kind} template takes {elapsed:.1f} s"
    assert result.summary()


def test_new_unknown_kind_exits_2_naming_the_kinds(tmp_path, capsys):
    out = tmp_path / "x.toml"
    assert main(["new", "sdof", "--out", str(out)]) == 2
    err = _error_lines(capsys.readouterr().err)
    assert len(err) == 1 and all(k in err[0] for k in KINDS)
    assert not out.exists()


def test_new_refuses_to_overwrite_unless_forced(tmp_path, capsys):
    out = tmp_path / "case.toml"
    out.write_text("mine\n")
    assert main(["new", "chain", "--out", str(out)]) == 2
    err = _error_lines(capsys.readouterr().err)
    assert len(err) == 1 and str(out) in err[0] and "--force" in err[0]
    assert out.read_text() == "mine\n"
    assert main(["new", "chain", "--out", str(out), "--force"]) == 0
    assert tomllib.loads(out.read_text())["case"]["model"] == "chain"


# ---- examples in the help

def _verbs():
    _register_verbs()
    import typer.main

    group = typer.main.get_command(app)
    paths = []
    for name, cmd in group.commands.items():
        paths.append([name])
        paths.extend([name, sub] for sub in getattr(cmd, "commands", {}))
    return paths


def test_every_verb_is_checked():
    names = {" ".join(p) for p in _verbs()}
    assert {"simulate", "size", "modal", "runup", "report", "sweep", "diagnose", "fit", "damper",
            "damper fit", "damper plot", "cases", "new"} <= names


@pytest.mark.parametrize("verb", [" ".join(p) for p in _verbs()])
def test_every_verb_help_has_an_example(verb):
    result = CliRunner().invoke(app, [*verb.split(), "--help"], terminal_width=200)
    assert result.exit_code == 0, result.output
    assert "Example" in result.output
    line = next(ln for ln in result.output.splitlines() if "Example" in ln)
    assert "designcalc " in line
    # value columns as click prints them (PATH, INTEGER, a metavar), not typer's <bool>, <list[Path]>
    import re

    assert not re.search(r"<(bool|path|int|float|str|list\[\w+\])>", result.output, re.I), result.output


@pytest.mark.parametrize("verb", [" ".join(p) for p in _verbs()])
def test_brackets_in_help_texts_are_printed_not_taken_for_markup(verb):
    """'[deg]', '[rig]' in a help text are units and case tables: printed as written (issue 26: rich
    markup ate them, "columns 'angle '")."""
    import re

    import typer.main

    command = typer.main.get_command(app)
    for name in verb.split():
        command = command.commands[name]
    texts = [p.help or "" for p in command.params] + [command.help or ""]
    tokens = {t for text in texts for t in re.findall(r"\[[a-z][^\[\]\s]*\]", text)}
    output = CliRunner().invoke(app, [*verb.split(), "--help"], terminal_width=400).output
    for token in tokens:
        assert token in output, (verb, token)
    assert "\\[" not in output  # no escape left visible


def test_damper_fit_help_names_the_loop_columns_with_units():
    output = CliRunner().invoke(app, ["damper", "fit", "--help"], terminal_width=400).output
    assert "'angle [deg]'" in output, output
    assert "[rig]" in CliRunner().invoke(app, ["size", "--help"], terminal_width=400).output


def test_examples_name_shipped_cases():
    import re

    for verb in _verbs():
        output = CliRunner().invoke(app, [*verb, "--help"], terminal_width=400).output
        for name in re.findall(r"cases/([\w.-]+\.toml)", output):
            assert (CASES / name).is_file(), (verb, name)


# ---- simulate --method by model kind

def test_simulate_method_help_says_which_kind():
    output = CliRunner().invoke(app, ["simulate", "--help"], terminal_width=400).output
    assert "sdof-step:" in output and "chain:" in output


@pytest.mark.parametrize("case, method", [("saleh2015-a1-3dof", "regularized"), ("krak2016-single", "bogus"),
                                          ("li2015-truck-sdof", "exact")])
def test_simulate_refuses_a_method_that_does_not_apply(tmp_path, capsys, case, method):
    out = tmp_path / "out"
    assert main(["simulate", str(CASES / f"{case}.toml"), "--method", method, "--out", str(out)]) == 2
    err = _error_lines(capsys.readouterr().err)
    assert len(err) == 1 and "'--method'" in err[0]
    assert not out.exists()  # refused before the output directory is touched


def test_simulate_exact_on_a_chain_says_it_has_no_energy_balance(tmp_path, capsys):
    assert main(["simulate", str(CASES / "saleh2015-a1-3dof.toml"), "--method", "exact", "--out", str(tmp_path)]) == 0
    assert "no energy balance" in capsys.readouterr().err
