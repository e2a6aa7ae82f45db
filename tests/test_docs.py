"""README.md and docs/*.md cannot go stale.

- Their tables are what docs/tables.py writes from the committed results (summaries, outlet tables,
  benchmark tables) and the scene files: a result or a code change that moves a number fails here
  until the script is rerun and the docs committed with it.
- Every repository path and every `module.function` they name exists, and every link into a
  document lands on one of its headings.
- The README stays a front page (about 200 lines), and the equation index of docs/model.md covers
  the paper's equations.
"""

import fnmatch
import importlib
import importlib.util
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parent.parent
DOCS = [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]
PACKAGES = ("continuum", "common", "coefficients", "dem", "benchmarks", "tests")
CODE_SPAN = re.compile(r"`([^`\n]+)`")
FENCE = re.compile(r"^```[^\n]*\n(.*?)^```", re.M | re.S)
LINK = re.compile(r"\]\(([^)\s]+)\)")
DOTTED = re.compile(rf"^(?:{'|'.join(PACKAGES)})(?:\.[A-Za-z_][A-Za-z0-9_]*)+$")
HEADING = re.compile(r"^#{1,6} +(.+?) *$", re.M)


def load_tables():
    spec = importlib.util.spec_from_file_location("docs_tables", REPO / "docs" / "tables.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


@pytest.fixture(scope="module")
def tables():
    return load_tables()


@pytest.fixture(scope="module")
def rendered(tables):
    return tables.render(REPO)


def test_documents_are_the_ones_the_table_script_lists(tables):
    assert sorted(tables.TABLES) == sorted(str(p.relative_to(REPO)) for p in DOCS
                                           if tables.MARKER.search(p.read_text()))


def test_every_table_has_its_sources_and_its_marker(rendered):
    _, report = rendered
    assert report == [], "\n".join(report)


@pytest.mark.parametrize("name", [str(p.relative_to(REPO)) for p in DOCS
                                  if "<!-- table:" in p.read_text()])
def test_committed_tables_are_what_the_script_writes(rendered, name):
    files, _ = rendered
    old, new = files[name]
    assert old == new, (f"{name}: its tables differ from the results; run "
                        f"`.venv/bin/python docs/tables.py` and commit {name}\n"
                        + first_difference(old, new))


def first_difference(old, new):
    for i, (a, b) in enumerate(zip(old.splitlines(), new.splitlines())):
        if a != b:
            return f"line {i + 1}:\n  committed: {a}\n  written:   {b}"
    return "(the files differ in length)"


def test_rewriting_is_idempotent(tables, rendered):
    files, _ = rendered
    for name, (_, new) in files.items():
        report = []
        assert tables.rewrite(new, tables.TABLES[name], str(REPO), report) == new, name


def test_rewrite_replaces_only_between_markers(tables):
    text = ("before\n<!-- table:a -->\nold a\n<!-- /table:a -->\nmiddle\n"
            "<!-- table:b -->\nold b\n<!-- /table:b -->\nafter\n")

    def missing(root):
        raise tables.Missing("results/nothing.csv")

    report = []
    new = tables.rewrite(text, {"a": lambda root: "new a\n", "b": missing, "c": lambda root: ""},
                         "/nowhere", report)
    assert new == ("before\n<!-- table:a -->\nnew a\n<!-- /table:a -->\nmiddle\n"
                   "<!-- table:b -->\nold b\n<!-- /table:b -->\nafter\n")
    assert report == ["table 'b' kept: results/nothing.csv is missing", "no marker for table 'c'"]


# -- names ---------------------------------------------------------------------------------------
def code_spans(text):
    """Every inline code span and every whitespace-separated word of a fenced block."""
    spans = CODE_SPAN.findall(FENCE.sub("", text))
    for block in FENCE.findall(text):
        spans.extend(block.split())
    return spans


def top_level():
    return {p.name for p in REPO.iterdir() if not p.name.startswith(".") or p.name == ".gitignore"}


def path_tokens(text):
    """Repository paths named in a document: words of its code spans whose first part is a
    top-level file or folder of the repository (placeholders <x> stand for any name)."""
    tops = top_level()
    for span in code_spans(text):
        for word in span.split():
            word = word.strip(",;:()'\"").split("=")[-1]
            first = word.split("/")[0]
            if first in tops and ("/" in word or (REPO / word).is_file()):
                yield word


def ignored_by_git(path):
    """Whether .gitignore keeps `path` out of git (a file that only a run writes): git's own answer
    in a checkout, the patterns of .gitignore matched by hand in an export without .git."""
    if shutil.which("git") and (REPO / ".git").exists():
        return subprocess.run(["git", "check-ignore", "-q", path], cwd=REPO).returncode == 0
    for pattern in (REPO / ".gitignore").read_text().splitlines():
        pattern = pattern.strip()
        if not pattern or pattern.startswith("#"):
            continue
        if pattern.endswith("/"):
            if path.startswith(pattern) or f"/{pattern}" in path:
                return True
        elif fnmatch.fnmatch(path, pattern.replace("**/", "*")) or \
                fnmatch.fnmatch(Path(path).name, pattern):
            return True
    return False


def path_exists(word):
    pattern = re.sub(r"<[^>]+>", "*", word).rstrip("/")
    if any(REPO.glob(pattern)) or (REPO / pattern).exists():
        return True
    return ignored_by_git(re.sub(r"<[^>]+>", "x", word).replace("*", "x"))   # written by a run


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_named_paths_exist(doc):
    text = doc.read_text()
    missing = sorted({w for w in path_tokens(text) if not path_exists(w)})
    for target in LINK.findall(text):
        target = target.split("#")[0]
        if target and not re.match(r"[a-z]+:", target) and not (doc.parent / target).exists():
            missing.append(target)
    assert missing == [], f"{doc.name} names paths that do not exist: {missing}"


def resolve(dotted):
    """The object a dotted name stands for: the longest importable module, then attributes."""
    parts = dotted.split(".")
    for cut in range(len(parts), 0, -1):
        try:
            obj = importlib.import_module(".".join(parts[:cut]))
        except ModuleNotFoundError:
            continue
        for name in parts[cut:]:
            obj = getattr(obj, name)
        return obj
    raise ModuleNotFoundError(dotted)


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_named_functions_exist(doc):
    names = sorted({s for s in CODE_SPAN.findall(doc.read_text()) if DOTTED.match(s)})
    missing = []
    for name in names:
        try:
            resolve(name)
        except (ImportError, AttributeError):
            missing.append(name)
    assert missing == [], f"{doc.name} names functions that do not exist: {missing}"


def slug(heading):
    """GitHub's anchor of a heading."""
    text = re.sub(r"[^\w\- ]", "", heading.strip().lower().replace("`", ""))
    return text.replace(" ", "-")


@pytest.mark.parametrize("doc", DOCS, ids=lambda p: str(p.relative_to(REPO)))
def test_links_to_headings_land(doc):
    bad = []
    for target in LINK.findall(doc.read_text()):
        if "#" not in target or re.match(r"[a-z]+:", target):
            continue
        path, anchor = target.split("#", 1)
        linked = (doc.parent / path) if path else doc
        if linked.suffix == ".md" and linked.exists():
            if anchor not in {slug(h) for h in HEADING.findall(linked.read_text())}:
                bad.append(target)
    assert bad == [], f"{doc.name} links to headings that do not exist: {bad}"


# -- shape ---------------------------------------------------------------------------------------
def test_readme_is_a_front_page():
    lines = (REPO / "README.md").read_text().splitlines()
    assert len(lines) <= 200, f"README.md has {len(lines)} lines: move detail into docs/"


def test_equation_index_covers_the_paper():
    """Each of the paper's equations has a row with a function in docs/model.md's index."""
    text = (REPO / "docs" / "model.md").read_text()
    rows = [r for r in text.splitlines()
            if r.startswith("| ") and any(DOTTED.match(s) for s in CODE_SPAN.findall(r.split("|")[-2]))]
    required = ["eq 1", "eq 2", "eq 2a", "eq 2b", "eq 3", "eqs 4, 5", "free-fall", "Janssen",
                "slice balance", "Drucker-Prager", "transition band", "segregation fluxes",
                "flux field", "avalanche", "outlet control"]
    absent = [key for key in required if not any(key in r for r in rows)]
    assert absent == [], f"docs/model.md's index has no function for: {absent}"
