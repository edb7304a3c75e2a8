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
