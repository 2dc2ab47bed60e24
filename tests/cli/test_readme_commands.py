"""Every ``haptic-drake ...`` command that README.md shows runs and exits with 0, and so
does every one of the pages the README's command reference moved to (docs/cli.md: the
verbs' everyday flags; docs/database.md: the committed databases' regeneration).

Commands come from these pages' ``bash`` code blocks (including those chained after
``&&``, such as the quick start's ``.venv/bin/haptic-drake ...``) and run through the
installed console script, in a scratch folder that holds a copy of ``data/`` and the
``my.yaml`` the docs show. What is not run as written, and why, is listed here:

- SKIPPED: ``--meshcat`` opens a Meshcat server, which the tests' network policy
  (``DRAKE_ALLOW_NETWORK=package_map``) forbids, and waits for Enter.
- REWRITTEN: ``models`` without ``--out`` would rewrite the installed model files, so
  it writes to the scratch folder; the ``collect`` sweeps (~9 min and ~2.5 min) run one
  object on a tiny pose set of the same kind, keeping every other flag (``--workers 2``
  included, so the spawned worker processes are exercised too); ``reproduce`` (about
  2 min) runs two trials of one cell on one object, keeping every other flag.

Relative paths (``data/...``, ``ring.csv``, ``my.yaml``) resolve in the scratch folder,
so nothing in the checkout is written.
"""

from __future__ import annotations

import re
import shlex
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[2]
README = REPO / "README.md"
PAGES = (README, REPO / "docs" / "cli.md", REPO / "docs" / "database.md")
"""The README and the pages its command reference moved to."""
CONSOLE_SCRIPT = Path(sys.executable).parent / "haptic-drake"

SKIPPED = {"--meshcat": "Meshcat needs network permission and waits for Enter"}
TINY_POSES = {"ring:360": "ring:2", "jitter:360:1": "jitter:2:1", "heldout:100:0": "heldout:2:0",
              "heldout:30:0": "heldout:2:0", "ring:120": "ring:2", "heldout:20:0": "heldout:2:0"}
"""Long sweeps run on a tiny pose set of the same kind."""


def _code_blocks(text: str, language: str) -> list[str]:
    return re.findall(rf"^```{language}\n(.*?)^```", text, flags=re.M | re.S)


def readme_commands(pages: tuple[Path, ...] = PAGES) -> list[list[str]]:
    """argv (after ``haptic-drake``) of every command in these pages' bash blocks, each
    once (a command the README and docs/cli.md both show runs once)."""
    commands: list[list[str]] = []
    for block in (b for page in pages for b in _code_blocks(page.read_text(), "bash")):
        for line in block.splitlines():
            words = shlex.split(line, comments=True)
            segments: list[list[str]] = [[]]
            for word in words:
                if word == "&&":
                    segments.append([])
                else:
                    segments[-1].append(word)
            for segment in segments:
                while segment and re.fullmatch(r"[A-Z_]+=\S*", segment[0]):  # VAR=value cmd
                    segment = segment[1:]
                if (segment and Path(segment[0]).name == "haptic-drake"
                        and segment[1:] not in commands):
                    commands.append(segment[1:])
    return commands


def _rewrite(argv: list[str], scratch: Path) -> list[str]:
    argv = list(argv)
    if argv[:1] == ["models"] and "--out" not in argv:
        argv += ["--out", str(scratch / "models")]
    if argv[:1] == ["collect"]:
        argv[argv.index("--objects") + 1] = "foam_brick"
        i = argv.index("--poses") + 1
        argv[i] = TINY_POSES[argv[i]]
        # A tiny sweep must not replace the copied databases the other commands read.
        j = argv.index("--out") + 1
        argv[j] = str(scratch / "collected" / Path(argv[j]).name)
        (scratch / "collected").mkdir(exist_ok=True)
        argv.append("--no-progress")
    if argv[:1] == ["reproduce"]:
        # The full protocol takes minutes: one object, one cell, two trials, same flags.
        argv += ["--trials", "2", "--objects", "mug", "--methods", "P", "--explorations",
                 "passive", "--likelihoods", "votes", "--no-progress"]
    return argv


def test_the_readme_shows_the_commands_this_test_expects():
    """Guards the extraction itself: a README edit cannot make this test vacuous."""
    commands = [" ".join(c) for c in readme_commands()]
    for expected in ("grasp --object mug --yaw-deg 30", "grasp --object 055_baseball --json",
                     "models", "db info data/grasps_paper5_ring120x3.npz", "db export",
                     "db subset", "collect", "identify --object mug",
                     "reproduce --paper-setting --paper-noise"):
        assert any(c.startswith(expected) for c in commands), (expected, commands)
    assert sum(c.startswith("collect") for c in commands) == 7
    assert any("--meshcat" in c for c in commands)
    assert len(commands) >= 10
    # Each page holds commands of its own: the README its quick start, everyday commands
    # and headline run; docs/cli.md the verbs' flags; docs/database.md the regeneration.
    readme, cli, database = ([" ".join(c) for c in readme_commands((page,))] for page in PAGES)
    for expected in ("identify --object mug", "grasp --object mug --yaw-deg 30",
                     "db info data/grasps_paper5_ring120x3.npz",
                     "reproduce --paper-setting --paper-noise"):
        assert any(c.startswith(expected) for c in readme), (expected, readme)
    assert any("--meshcat" in c for c in cli) and any(c.startswith("models") for c in cli)
    assert sum(c.startswith("collect") for c in database) == 7


@pytest.fixture(scope="module")
def scratch(tmp_path_factory) -> Path:
    folder = tmp_path_factory.mktemp("readme")
    shutil.copytree(REPO / "data", folder / "data")
    (config,) = [b for page in PAGES for b in _code_blocks(page.read_text(), "yaml")
                 if b.startswith("# my.yaml")]
    (folder / "my.yaml").write_text(config)
    return folder


@pytest.mark.parametrize("argv", readme_commands(), ids=" ".join)
def test_readme_command_runs(argv, scratch):
    skipped = [reason for flag, reason in SKIPPED.items() if flag in argv]
    if skipped:
        pytest.skip(skipped[0])
    assert CONSOLE_SCRIPT.is_file(), f"{CONSOLE_SCRIPT} missing: pip install -e ."
    done = subprocess.run(
        [str(CONSOLE_SCRIPT), *_rewrite(argv, scratch)],
        cwd=scratch, capture_output=True, text=True, timeout=600,
    )
    assert done.returncode == 0, done.stderr[-3000:]
    assert done.stdout.strip()


def test_a_readme_data_path_outside_the_checkout_names_the_installed_copy(tmp_path, monkeypatch,
                                                                          capsys):
    """The README's ``data/...`` paths are relative to the repository's root: from any
    other folder the error says so and where the same database is installed."""
    from haptic_drake.cli import main
    from haptic_drake.data.defaults import RING, default_path

    monkeypatch.chdir(tmp_path)
    assert main(["db", "info", f"data/{RING}"]) == 2
    err = capsys.readouterr().err
    assert "relative to the repository's root" in err and str(default_path(RING)) in err
    assert main(["identify", "--object", "mug", "--train", f"data/{RING}"]) == 2
    assert str(default_path(RING)) in capsys.readouterr().err
    assert main(["db", "info", str(default_path(RING))]) == 0
    # Any other missing file keeps the plain message.
    assert main(["db", "info", "data/mine.npz"]) == 2
    assert capsys.readouterr().err.strip().endswith("data/mine.npz: no such file")
