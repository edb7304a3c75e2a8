"""The README's example files are files cosim accepts: the scenario of "Writing a scenario" and the sweep
of "Sweeps", each checked as `cosim check` checks it (a sweep: every variant, its scene built)."""

from __future__ import annotations

import re

from conftest import ROOT

from cosim import cli

README = ROOT / "README.md"


def _toml_block(after_heading: str) -> str:
    """The first ```toml block of the README section with this heading."""
    text = README.read_text(encoding="utf-8")
    section = text[text.index(f"\n## {after_heading}\n") :]
    return re.search(r"```toml\n(.*?)```", section, re.S).group(1)


def test_readme_scenario_and_sweep_examples_pass_check(workspace, capsys):
    scenario = workspace / "scenarios" / "readme_example.toml"
    scenario.write_text(_toml_block("Writing a scenario"), encoding="utf-8")
    sweep = workspace / "scenarios" / "sweeps" / "readme_example.toml"  # its base is "../ncap_cbna.toml"
    sweep.write_text(_toml_block("Sweeps"), encoding="utf-8")
    assert cli.main(["check", str(scenario), str(sweep)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert f"ok     {scenario}\n" in out and f"ok     {sweep} (a sweep: 160 variants)" in out, out
    assert out.endswith("2 of 2 scenario and sweep files are valid\n"), out
