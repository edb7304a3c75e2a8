"""The command line: every command and option says what it does."""

from __future__ import annotations

import argparse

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
