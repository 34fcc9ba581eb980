"""The docs a reader arrives at: README short, written for today (no tracker numbers outside
CHANGELOG.md), and every command they document names a module, an executable and a
subcommand that exist."""
from __future__ import annotations

import importlib.util
import re
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = [ROOT / "README.md", *sorted((ROOT / "docs").glob("*.md"))]
# a tracker reference: the word, a space, a number (built in pieces so this file passes too)
TRACKER = re.compile(r"\b[Ii]ssues?" + r" #?[0-9]+")


def _tracked_text_files() -> list[Path]:
    out = subprocess.run(["git", "ls-files"], cwd=ROOT, capture_output=True, text=True, check=True).stdout
    keep = (".py", ".md", ".sh", ".yaml", ".cfg", ".toml", ".txt", ".json", ".xml")
    return [ROOT / f for f in out.split() if f.endswith(keep) and f != "CHANGELOG.md" and (ROOT / f).is_file()
            and not f.startswith("docs/results/")]


def test_no_tracker_numbers_outside_the_changelog():
    hits = []
    for f in _tracked_text_files():
        for n, line in enumerate(f.read_text(errors="replace").splitlines(), 1):
            if TRACKER.search(line):
                hits.append(f"{f.relative_to(ROOT)}:{n}: {line.strip()[:80]}")
    assert not hits, "history belongs in CHANGELOG.md:\n" + "\n".join(hits)


def test_the_readme_is_short_and_names_the_two_commands_and_where_to_go():
    text = (ROOT / "README.md").read_text()
    assert len(text.splitlines()) <= 150
    assert "`make demo`" in text and "`make test`" in text
    for doc in re.findall(r"\bdocs/[A-Z]+\.md\b", text) + ["CHANGELOG.md"]:
        assert (ROOT / doc).is_file(), doc
    assert "make test" in (ROOT / ".ci" / "run").read_text()     # CI runs the README's test command


def _documented(pattern: str) -> set[str]:
    return {m for doc in DOCS for m in re.findall(pattern, doc.read_text())}


def test_every_documented_python_module_exists():
    mods = _documented(r"python -m (roleswitch_[a-z_]+(?:\.[a-z_]+)*)")
    assert "roleswitch_sim.world.run" in mods          # the pattern finds what the docs hold
    missing = sorted(m for m in mods if importlib.util.find_spec(m) is None)
    assert not missing, f"documented but not importable: {missing}"


def _executable(pkg: str, exe: str) -> Path:
    from ament_index_python.packages import get_package_prefix
    return Path(get_package_prefix(pkg)) / "lib" / pkg / exe


def _entry_points(pkg: str) -> dict[str, str]:
    """{executable: "module:function"} of a package's setup.py."""
    text = (ROOT / "ros_ws" / "src" / pkg / "setup.py").read_text()
    return dict(re.findall(r'"([a-z_]+) = ([a-z_.]+:[a-z_]+)"', text))


def test_every_documented_executable_and_subcommand_exists(capsys):
    """`rs_run PKG EXE [SUB]`: EXE is installed, and SUB is among what `EXE --help` lists
    (each main called in this process with --help: no process start per executable)."""
    uses = _documented(r"rs_run (roleswitch_[a-z_]+) ([a-z_]+)(?: ([a-z_]+))?")
    assert ("roleswitch_sim", "experiments", "all") in uses
    subs: dict[tuple[str, str], set[str]] = {}
    for pkg, exe, sub in uses:
        assert _executable(pkg, exe).is_file(), f"documented `rs_run {pkg} {exe}` is not installed"
        assert exe in _entry_points(pkg), f"{exe} is not an entry point of {pkg}"
        if sub:
            subs.setdefault((pkg, exe), set()).add(sub)
    for (pkg, exe), want in sorted(subs.items()):
        if exe in ("sim_info", "msg_echo", "palette_calibrate"):    # nodes and tools that take no subcommand
            continue
        module, func = _entry_points(pkg)[exe].split(":")
        capsys.readouterr()
        try:
            code = getattr(importlib.import_module(module), func)(["--help"])
        except SystemExit as end:      # argparse's --help; some mains turn it into a return value
            code = end.code
        assert code in (0, None), f"{exe} --help exited {code}"
        text = capsys.readouterr().out
        unknown = sorted(s for s in want if not re.search(rf"\b{s}\b", text))
        assert not unknown, f"documented `rs_run {pkg} {exe} {unknown[0]}`, not in its --help"


@pytest.mark.parametrize("doc", ["TUTORIAL", "HOWTO", "REFERENCE"])
def test_the_readers_docs_exist_and_point_at_real_files(doc):
    text = (ROOT / "docs" / f"{doc}.md").read_text()
    paths = set(re.findall(r"`((?:scripts|policies|examples|tests)/[A-Za-z0-9_./-]+\.(?:sh|py|yaml))`", text))
    missing = sorted(p for p in paths if not (ROOT / p).exists())
    assert not missing, f"docs/{doc}.md names files that do not exist: {missing}"
