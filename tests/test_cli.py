"""The command line: every command and option says what it does."""

from __future__ import annotations

import argparse

import pandas as pd

from cosim import cli


def test_every_command_and_option_has_help():
    subparsers = next(a for a in cli.parser()._actions if isinstance(a, argparse._SubParsersAction))
    helps = {c.dest: c.help for c in subparsers._choices_actions}
    assert set(helps) == set(subparsers.choices)
    for name, sub in subparsers.choices.items():
        assert helps[name], name
        for action in sub._actions:
            if isinstance(action, argparse._HelpAction):
                continue
            assert action.help, f"cosim {name} {'/'.join(action.option_strings) or action.dest}: no help"
            # a default worth knowing is said in the help
            if action.default not in (None, False, "", 0, argparse.SUPPRESS) and not action.choices:
                assert "default" in action.help, f"cosim {name} {action.dest}: default {action.default!r} not said"


def test_worker_count_and_a_closed_standard_output(tmp_path, capsys):
    """--workers takes 1 or more (left out: one per core); a reader that closes standard output early
    (`cosim check | head -1`) ends the command with one line naming it, exit 1, and no traceback."""
    import os
    import subprocess
    import sys

    from conftest import ROOT

    for n in ("0", "-1"):
        assert (
            cli.main(["batch", str(ROOT / "scenarios" / "fars310.toml"), "--workers", n, "--out", str(tmp_path)]) == 2
        )
        assert capsys.readouterr().err == f"cosim: error: --workers: expected at least 1, got {n}\n"
    assert not any(tmp_path.iterdir())
    code = "import sys; from cosim.cli import main; sys.exit(main(sys.argv[1:]))"
    env = os.environ | {"PYTHONUNBUFFERED": "1"}  # a line at a time: the next line finds no reader
    proc = subprocess.Popen([sys.executable, "-c", code, "check"], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, env=env)  # fmt: skip
    assert proc.stdout.readline().startswith("ok     ")
    proc.stdout.close()
    err = proc.stderr.read()
    assert proc.wait(timeout=60) == 1 and err == "cosim: error: standard output: Broken pipe (its reader closed it)\n"


def test_a_run_whose_reader_closes_early_still_writes_the_folder_summary(tmp_path):
    """`cosim run ... | head -1`: the run's folder summary and report are written before anything is
    printed, so a reader that leaves early leaves them whole (when it left before the table's last write,
    the folder kept the summary of the runs before, or none)."""
    import os
    import subprocess
    import sys

    from conftest import ROOT

    out = tmp_path / "out"
    code = "import sys; from cosim.cli import main; sys.exit(main(sys.argv[1:]))"
    args = ["run", "scenarios/ncap_cbna.toml", "--controller", "hoclf", "--no-figures", "--out", str(out)]
    env = os.environ | {"PYTHONUNBUFFERED": "1"}
    proc = subprocess.Popen([sys.executable, "-c", code, *args], cwd=ROOT, stdout=subprocess.PIPE,
                            stderr=subprocess.DEVNULL, text=True, env=env)  # fmt: skip
    proc.stdout.close()  # before anything is printed: the first line printed finds no reader
    assert proc.wait(timeout=120) == 1
    summary = pd.read_csv(out / "summary.csv")
    assert list(summary.controller) == ["hoclf"] and list(summary.status) == ["ok"]
    assert (out / "report.md").exists()


def test_gui_without_a_usable_display_fails_at_once(tmp_path, monkeypatch, capfd):
    """sumo-gui that cannot open its display ends before TraCI connects: the run fails after one start,
    with one line of SUMO's and cosim's own (traci had started it again 60 times, a minute and 60 lines)."""
    from conftest import ROOT

    monkeypatch.setenv("DISPLAY", ":99")  # set, but no X server behind it
    args = ["run", str(ROOT / "scenarios" / "ncap_cbna.toml"), "--gui", "--controller", "hoclf", "--no-figures"]
    assert cli.main([*args, "--out", str(tmp_path)]) == 1
    err = capfd.readouterr().err
    assert err.count("openDisplay") == 1, err
    status = pd.read_csv(tmp_path / "summary.csv").status[0]
    assert "sumo-gui ended before it took the TraCI connection" in status


def test_odd_values_of_scheduler_replay_and_network_names_are_one_line(tmp_path, capsys):
    """An empty --scheduler (a local cluster started silently), a file given to replay (it said "no such
    run folder") and a network name longer than the OS takes ("File name too long", exit 1): exit 2, one
    line each, naming what is wrong."""
    from conftest import NETWORKS, SCENARIOS

    cases = [
        (["batch", str(SCENARIOS / "path_tracking.toml"), "--scheduler", "", "--out", str(tmp_path / "o")],
         "--scheduler: expected an address or a scheduler file, got an empty string"),
        (["replay", str(SCENARIOS / "path_tracking.toml")], f"{SCENARIOS / 'path_tracking.toml'}: not a folder"),
        (["networks", "list", "n" * 300, "--dir", str(NETWORKS)], "networks list: NAME is at most 255 bytes, got 300"),
    ]  # fmt: skip
    for args, message in cases:
        assert cli.main(args) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and message in err[0], err
    assert not (tmp_path / "o").exists()
