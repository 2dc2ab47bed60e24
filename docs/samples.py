"""Write every sample output in the docs from a fresh run of its command.

A sample is a ``text`` block in README.md or docs/*.md that follows the marker line
``<!-- sample (docs/samples.py) -->`` and starts with the command, ``$ haptic-drake ...``;
the rest of the block is what that command prints on stdout (progress on stderr is not
shown). A marker that says ``the last column varies`` (wall times) has that column left
out of every comparison. Commands run from the repository's root (their ``data/`` paths
are the committed databases), with ``DRAKE_ALLOW_NETWORK=package_map`` as the tests.

    python docs/samples.py            # rerun every sample, rewrite the blocks that changed
    python docs/samples.py --check    # rerun, rewrite nothing, exit 1 if a block differs
    python docs/samples.py --only identify --skip physics   # a subset, by command text

``tests/test_doc_samples.py`` compares the committed blocks with fresh runs (the physics
ones on their first grasps only, to keep the suite fast).
"""

from __future__ import annotations

import argparse
import os
import re
import shlex
import subprocess
import sys
from dataclasses import dataclass
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
DOCS = ("README.md", "docs/*.md")
MARKER = "<!-- sample (docs/samples.py)"
VARIES = "the last column varies"
_BLOCK = re.compile(
    r"^(?P<marker><!-- sample \(docs/samples\.py\)(?P<options>[^\n]*?)-->)\n"
    r"```text\n\$ haptic-drake (?P<command>[^\n]+)\n(?P<output>.*?)^```$",
    flags=re.M | re.S,
)


@dataclass(frozen=True)
class Sample:
    """One sample block: where it is, its command and the output it shows."""

    path: Path
    command: str
    """The words after ``haptic-drake``, as written (shell quoting)."""
    output: str
    """The block's lines after the command, each ending in a newline."""
    last_column_varies: bool
    span: tuple[int, int]
    """Character span of the output in the file's text."""

    @property
    def argv(self) -> list[str]:
        return shlex.split(self.command)

    @property
    def where(self) -> str:
        return f"{self.path.relative_to(REPO)}: $ haptic-drake {self.command}"


def doc_files() -> list[Path]:
    return sorted({p for pattern in DOCS for p in REPO.glob(pattern)})


def samples(path: Path) -> list[Sample]:
    """The sample blocks of one file; a marker not followed by a well-formed block is an
    error (it would otherwise be skipped without a word)."""
    text = path.read_text(encoding="utf-8")
    found = [
        Sample(path, m["command"].strip(), m["output"], VARIES in m["options"],
               m.span("output"))
        for m in _BLOCK.finditer(text)
    ]
    if text.count(MARKER) != len(found):
        raise SystemExit(f"{path}: a '{MARKER} -->' line must be followed by a ```text block "
                         "whose first line is '$ haptic-drake ...'")
    return found


def all_samples() -> list[Sample]:
    return [s for path in doc_files() for s in samples(path)]


def run(argv: list[str], timeout: float = 900.0) -> str:
    """stdout of ``haptic-drake ARGV`` run from the repository's root (exit 0, 1 or 3: a
    decision, a spent budget and "unknown" are all outputs; anything else is an error)."""
    env = dict(os.environ)
    env.setdefault("DRAKE_ALLOW_NETWORK", "package_map")
    done = subprocess.run(
        [sys.executable, "-c", "import sys; from haptic_drake.cli import main; "
         "sys.exit(main(sys.argv[1:]))", *argv],
        cwd=REPO, env=env, capture_output=True, text=True, timeout=timeout,
    )
    if done.returncode not in (0, 1, 3):
        raise RuntimeError(f"haptic-drake {shlex.join(argv)} exited {done.returncode}:\n"
                           f"{done.stderr[-3000:]}")
    return done.stdout


def comparable(output: str, last_column_varies: bool) -> list[str]:
    """The output's lines as compared: trailing spaces dropped and, where the last column
    varies, its value on every table row (a line starting with a number) masked."""
    lines = [line.rstrip() for line in output.splitlines()]
    if last_column_varies:
        lines = [re.sub(r"\S+$", "*", line) if re.match(r"\s*\d", line) else line
                 for line in lines]
    return lines


def differs(sample: Sample, fresh: str) -> bool:
    return comparable(sample.output, sample.last_column_varies) != comparable(
        fresh, sample.last_column_varies)


def rewrite(path: Path, fresh: dict[tuple[int, int], str]) -> None:
    """Put fresh outputs in place of the blocks at these spans (atomically)."""
    from haptic_drake.fileio import atomic_write_text

    text = path.read_text(encoding="utf-8")
    for (start, end), output in sorted(fresh.items(), reverse=True):
        text = text[:start] + output + text[end:]
    atomic_write_text(path, text)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__,
                                     formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--check", action="store_true",
                        help="rewrite nothing; exit 1 if a committed block differs")
    parser.add_argument("--only", action="append", default=[], metavar="TEXT",
                        help="only samples whose command contains TEXT (repeatable: all)")
    parser.add_argument("--skip", action="append", default=[], metavar="TEXT",
                        help="leave out samples whose command contains TEXT")
    args = parser.parse_args(argv)
    chosen = [s for s in all_samples()
              if all(t in s.command for t in args.only)
              and not any(t in s.command for t in args.skip)]
    changed: dict[Path, dict[tuple[int, int], str]] = {}
    stale = 0
    for sample in chosen:
        print(f"running {sample.where}", file=sys.stderr, flush=True)
        fresh = run(sample.argv)
        if not fresh.endswith("\n"):
            fresh += "\n"
        if differs(sample, fresh):  # a varying column alone rewrites nothing
            stale += 1
            print(f"  differs; now:\n{fresh}", file=sys.stderr)
            changed.setdefault(sample.path, {})[sample.span] = fresh
    print(f"{len(chosen)} samples, {stale} differ", file=sys.stderr)
    if args.check:
        return 1 if stale else 0
    for path, fresh in changed.items():
        rewrite(path, fresh)
        print(f"rewrote {path.relative_to(REPO)}", file=sys.stderr)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
