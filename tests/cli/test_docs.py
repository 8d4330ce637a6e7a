"""The README's commands exist, with the flags it shows."""

import re

import pytest

from cubispec.cli.main import build_parser


def _readme_commands(root, page="README.md"):
    text = (root / page).read_text()
    blocks = re.findall(r"```sh\n(.*?)```", text, re.S)
    return [ln.split("#")[0].strip() for b in blocks for ln in b.splitlines() if ln.startswith("cubispec ")]


def _subparsers():
    ap = build_parser()
    action = next(a for a in ap._actions if getattr(a, "choices", None) and "fit" in a.choices)
    return action.choices


def test_readme_shows_both_make_commands(root):
    text = (root / "README.md").read_text()
    first_screen = "\n".join(text.splitlines()[:20])
    assert "make demo" in first_screen and "make test" in first_screen


@pytest.mark.parametrize("page, least", [("README.md", 8), ("docs/proof.md", 3), ("docs/formal.md", 3)])
def test_readme_commands_exist_with_their_flags(root, page, least):
    commands = _readme_commands(root, page)
    subs = _subparsers()
    assert len(commands) >= least
    for cmd in commands:
        name = cmd.split()[1]
        assert name in subs, cmd
        known = {opt for a in subs[name]._actions for opt in a.option_strings}
        for flag in re.findall(r"(?<![\w-])--?[a-z][\w-]*", cmd):
            assert flag in known, (cmd, flag)


def test_every_subcommand_is_in_the_readme(root):
    shown = {cmd.split()[1] for cmd in _readme_commands(root)}
    assert set(_subparsers()) <= shown


@pytest.mark.parametrize("target", ["setup", "demo", "test", "bench", "lint", "docs", "lock"])
def test_makefile_targets(root, target):
    assert re.search(rf"^{target}:", (root / "Makefile").read_text(), re.M)
    if target in ("docs", "lock"):
        assert f"make {target}" in (root / "README.md").read_text()


def test_setup_installs_exactly_the_lock_and_follows_it(root):
    make = (root / "Makefile").read_text()
    # the stamp depends on the lock, so a new lock means a new install
    assert re.search(r"^\$\(STAMP\): .*\$\(LOCK\)", make, re.M)
    assert "--no-deps -r $(LOCK)" in make and "LOCK   := requirements.lock" in make


def test_the_default_scenes_cost_table_is_measured(root):
    """docs/scenes.md's table of the default scene in each structure, from the cost rule and the golden model."""
    from dataclasses import replace
    from cubispec.hw.cost import unit_cost
    from cubispec.model.scene import load_scene, plan
    from cubispec.report.synthesis import whole_range_error
    text = (root / "docs/scenes.md").read_text()
    scene = load_scene(root / "scenes/default.toml")
    assert plan(scene).cfg.structure == "direct"            # "the scene's" row
    for structure in ("direct", "horner", "shifted"):
        p = plan(replace(scene, datapath={**scene.datapath, "structure": structure}))
        c = unit_cost(p.unit)
        row = re.search(rf"^\| {structure}[^|]* \| (\d+) \| (\d+) \| (\d+) \| ([\d.]+) \|$", text, re.M)
        assert row, structure
        assert [int(v) for v in row.groups()[:3]] == [c["dsp18"], c["latency"], c["register_bits"]], structure
        assert row.group(4) == f"{whole_range_error(p):.5f}", structure
