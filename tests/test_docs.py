"""The documentation a user reads is true to the repository: every relative link and
image in README.md and docs/ resolves (anchors included), every command the README shows
(its two commands and its five-minute tour) is one the CLI accepts, the configuration reference is the one the
settings classes generate, and no page tells the history of how something came about."""

from __future__ import annotations

import os
import re
import shlex
import subprocess
import sys
from pathlib import Path

import pytest

from scripts import gen_config_docs

REPO = Path(__file__).resolve().parents[1]
README = REPO / "README.md"
PAGES = [README, *sorted((REPO / "docs").glob("*.md"))]

FENCE = re.compile(r"^(```|~~~)[^\n]*\n.*?^\1[ \t]*$", re.M | re.S)
CODE_SPAN = re.compile(r"(`+)(?!`).+?(?<!`)\1(?!`)", re.S)
LINK = re.compile(r"!?\[(?:[^\]\\]|\\.)*\]\(\s*<?([^)\s>]+)>?(?:\s+\"[^\"]*\")?\s*\)")
HTML_REF = re.compile(r"<(?:img|a)\b[^>]*?\b(?:src|href)=\"([^\"]+)\"", re.I)
HEADING = re.compile(r"^(#{1,6})[ \t]+(.+?)[ \t#]*$", re.M)


def prose(text: str) -> str:
    """The page without its code: fenced blocks and inline code spans hold no links."""
    return CODE_SPAN.sub("", FENCE.sub("", text))


def slug(heading: str) -> str:
    """GitHub's anchor for a heading: the rendered text, lowercased, punctuation dropped,
    spaces to hyphens."""
    text = re.sub(r"!?\[([^\]]*)\]\([^)]*\)", r"\1", heading)  # a link's text only
    text = re.sub(r"<[^>]+>", "", text).replace("`", "").strip().lower()
    text = re.sub(r"[^\w\- ]", "", text)
    return text.replace(" ", "-")


def anchors(page: Path) -> set[str]:
    found: set[str] = set()
    counts: dict[str, int] = {}
    for m in HEADING.finditer(FENCE.sub("", page.read_text())):
        base = slug(m[2])
        n = counts.get(base, 0)
        counts[base] = n + 1
        found.add(base if n == 0 else f"{base}-{n}")
    return found


def references(page: Path) -> list[str]:
    text = prose(page.read_text())
    return [m[1] for m in LINK.finditer(text)] + [m[1] for m in HTML_REF.finditer(text)]


def test_the_link_checker_sees_what_github_renders() -> None:
    assert slug("Zones and obstacles") == "zones-and-obstacles"
    assert slug("World file: `[camera.effects]`") == "world-file-cameraeffects"
    assert slug("TLS behind a reverse proxy") == "tls-behind-a-reverse-proxy"
    assert slug("The agent's link (GCS ⇄ agent)") == "the-agents-link-gcs--agent"
    text = "see [a](a.md#b) and ![i](images/x.png); `[not](code.md)`\n```\n[no](fence.md)\n```\n"
    assert [m[1] for m in LINK.finditer(prose(text))] == ["a.md#b", "images/x.png"]


@pytest.mark.parametrize("page", PAGES, ids=lambda p: str(p.relative_to(REPO)))
def test_every_relative_link_and_image_resolves(page: Path) -> None:
    broken = []
    for target in references(page):
        if re.match(r"^[a-z][a-z0-9+.-]*:", target, re.I):  # http:, https:, mailto:
            continue
        path_part, _, fragment = target.partition("#")
        resolved = (page.parent / path_part).resolve() if path_part else page
        if not resolved.exists():
            broken.append(f"{target}: no such file")
        elif fragment and resolved.suffix == ".md" and fragment not in anchors(resolved):
            broken.append(f"{target}: no heading #{fragment} in {resolved.name}")
        elif not resolved.is_relative_to(REPO):
            broken.append(f"{target}: outside the repository")
    assert not broken, f"{page.name}: {broken}"


def readme_commands() -> list[list[str]]:
    """The commands of the README's fenced ``sh`` blocks (the two commands and the
    five-minute tour): continuation lines joined, comments and ``VAR=value`` prefixes
    dropped, the last stage of a pipe."""
    commands: list[list[str]] = []
    for block in re.findall(r"^[ \t]*```sh\n(.*?)^[ \t]*```", README.read_text(), re.M | re.S):
        for line in block.replace("\\\n", " ").splitlines():
            words = shlex.split(line, comments=True)
            if "|" in words:
                words = words[len(words) - words[::-1].index("|") :]
            while words and re.match(r"^[A-Z_][A-Z0-9_]*=", words[0]):
                words = words[1:]
            if words:
                commands.append(words)
    return commands


def test_the_readme_shows_the_two_commands_and_a_tour() -> None:
    commands = readme_commands()
    assert ["make", "demo"] in commands
    assert ["make", "test"] in commands
    assert re.search(r"^## [^\n]*tour", README.read_text(), re.M | re.I), "no five-minute tour"


@pytest.mark.parametrize("words", readme_commands(), ids=shlex.join)
def test_every_command_the_readme_shows_is_one_the_cli_accepts(words: list[str]) -> None:
    program, *args = words
    name = Path(program).name
    if name == "make":
        targets = re.findall(r"^([\w-]+):", (REPO / "Makefile").read_text(), re.M)
        assert args and all(a in targets for a in args), f"make targets {args} not in {targets}"
        return
    if name in ("python", "python3") and args[:1] == ["-m"]:
        argv = [sys.executable, *args]
    elif name.startswith("skydrop-"):
        argv = [str(Path(sys.executable).with_name(name)), *args]
    else:
        pytest.fail(f"{shlex.join(words)}: the README shows only make, skydrop-* and python -m")
    done = subprocess.run([*argv, "--help"], cwd=REPO, capture_output=True, text=True, timeout=120)
    assert done.returncode == 0 and "usage:" in done.stdout, (
        f"{shlex.join(words)} --help: exit {done.returncode}\n{done.stdout}{done.stderr}"
    )


def test_the_configuration_reference_is_current() -> None:
    expected = gen_config_docs.render()
    current = gen_config_docs.OUTPUT.read_text() if gen_config_docs.OUTPUT.exists() else ""
    assert current == expected, f"docs/configuration.md is stale: run `{gen_config_docs.COMMAND}`"


def test_the_readme_is_a_landing_page() -> None:
    lines = README.read_text().splitlines()
    assert len(lines) <= 160, f"README.md has {len(lines)} lines; move detail into docs/"


SOURCES = (".py", ".md", ".ts")
SKIPPED = {".git", ".venv", "node_modules", "dist", "data", "test-artifacts", "build"}


def sources() -> list[Path]:
    found = []
    for root, dirs, files in os.walk(REPO):
        dirs[:] = [d for d in dirs if d not in SKIPPED and not d.endswith(".egg-info")]
        found += [Path(root, f) for f in files if f.endswith(SOURCES)]
    return found


def test_no_page_or_comment_tells_the_history_of_sessions() -> None:
    """What is true now lives in the repository; how it came about lives in git."""
    hits = []
    for path in sources():
        if path == Path(__file__):
            continue
        for n, line in enumerate(path.read_text(errors="replace").splitlines(), 1):
            if re.search(r"\bsessions? \d+", line, re.I):
                hits.append(f"{path.relative_to(REPO)}:{n}: {line.strip()[:80]}")
    assert not hits, "\n".join(hits)
