"""The README is one screen that tells the truth: its commands are `pcvg`'s, its links and picture exist; the
pages of docs/ are listed in docs/README.md and docs/layout.md's tree is the tree."""
import argparse
import re
import subprocess
from pathlib import Path

import pytest

from pcvg_fmu.cli import build_parser

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
DOCS = ROOT / "docs"
#: What CI (.ci/run) and new users paste: the README's first two code blocks, word for word.
SETUP_COMMANDS = (
    'python3 -m venv .venv && . .venv/bin/activate && pip install -e . && pcvg demo',
    'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]" && python -m pytest',
)
LINK = re.compile(r"\]\(([^)\s]+)\)")


def _subcommands():
    parser = build_parser()
    (sub,) = [a for a in parser._actions if isinstance(a, argparse._SubParsersAction)]
    return set(sub.choices)


def _table_commands(text: str):
    """The subcommands named in the first column of a markdown table's rows (`` `pcvg NAME ...` ``)."""
    return set(re.findall(r"^\| `pcvg ([a-z0-9-]+)[ `]", text, flags=re.M))


def test_the_readme_is_one_screen_and_starts_with_the_two_commands():
    text = README.read_text(encoding="utf-8")
    assert len(text.encode("utf-8")) <= 8 * 1024
    blocks = re.findall(r"```bash\n(.*?)\n```", text, flags=re.S)
    assert tuple(blocks[:2]) == SETUP_COMMANDS
    assert text.index("```bash") < text.index("## ")


def test_ci_runs_the_readmes_test_command_and_the_slow_tests():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    commands = [line.strip() for line in ci.splitlines() if line.strip().startswith("python -m pytest")]
    assert commands[0] == SETUP_COMMANDS[1].rpartition("&& ")[2]
    assert any(c.split()[3:5] == ["-m", "slow"] for c in commands[1:]), commands


def test_the_readmes_command_table_is_every_subcommand_once():
    text = README.read_text(encoding="utf-8")
    rows = re.findall(r"^\| `pcvg ([a-z0-9-]+)` \|", text, flags=re.M)
    assert len(rows) == len(set(rows)), rows
    assert set(rows) == _subcommands()


def test_the_commands_page_covers_every_subcommand():
    assert _table_commands((DOCS / "commands.md").read_text(encoding="utf-8")) == _subcommands()


@pytest.mark.parametrize("page", [README] + sorted(DOCS.glob("*.md")), ids=lambda p: str(p.relative_to(ROOT)))
def test_relative_links_point_at_files_that_exist(page):
    text = page.read_text(encoding="utf-8")
    for target in LINK.findall(text):
        if re.match(r"[a-z]+:", target) or target.startswith("#"):
            continue
        path = (page.parent / target.split("#")[0]).resolve()
        assert path.exists(), f"{page.name} links to {target}, which does not exist"


def test_the_readmes_picture_is_committed_and_small():
    text = README.read_text(encoding="utf-8")
    pictures = re.findall(r"!\[[^]]*\]\(([^)]+)\)", text)
    assert pictures
    for picture in pictures:
        assert picture.startswith("docs/"), picture            # not results/: git-ignored, absent in a clone
        assert (ROOT / picture).stat().st_size < 200_000
        tracked = subprocess.run(["git", "ls-files", "--error-unmatch", picture], cwd=ROOT, capture_output=True)
        if tracked.returncode == 128 and b"not a git repository" in tracked.stderr:
            continue                                            # an unpacked source tree, not a clone
        assert tracked.returncode == 0, f"{picture} is not committed"


def test_the_docs_index_lists_every_page():
    index = (DOCS / "README.md").read_text(encoding="utf-8")
    listed = {t.split("#")[0] for t in LINK.findall(index) if t.endswith(".md") or ".md#" in t}
    pages = {p.name for p in DOCS.glob("*.md")} - {"README.md"}
    assert pages <= listed, sorted(pages - listed)


def _layout_tree():
    """docs/layout.md's tree: its text, and {top-level folder: the folders on lines indented under it}."""
    text = (DOCS / "layout.md").read_text(encoding="utf-8")
    block = re.search(r"```\n(pcvg_fmu/.*?)```", text, flags=re.S).group(1)
    tree, top = {}, None
    for line in block.splitlines():
        if m := re.match(r"(\S+/)\s", line + " "):
            top = m.group(1)
            tree[top] = set()
        elif (m := re.match(r"  (\S+/)\s", line + " ")) and top is not None:
            tree[top].add(m.group(1))
    return block, tree


def _folders(path: Path):
    """The folders under ``path`` that hold a file (caches aside)."""
    return {p.name + "/" for p in path.iterdir()
            if p.is_dir() and not p.name.startswith((".", "__"))
            and any(f.is_file() for f in p.rglob("*") if "__pycache__" not in f.parts)}


def test_the_layout_tree_names_every_folder_that_exists_and_no_other():
    block, tree = _layout_tree()
    assert set(tree) == {".ci/", "build_scripts/", "docs/", "pcvg_fmu/", "plant_models/", "tests/"}
    assert set(tree) - {".ci/"} == _folders(ROOT) - {"dist/", "results/", "build/"} - {
        n for n in _folders(ROOT) if n.endswith(".egg-info/")}
    for top in ("pcvg_fmu/", "plant_models/"):
        for name in _folders(ROOT / top):
            assert re.search(rf"(?<![\w/]){re.escape(name)}", block), f"docs/layout.md does not name {top}{name}"
        for name in tree[top]:
            assert (ROOT / top / name).is_dir(), f"docs/layout.md names {top}{name}, which does not exist"
