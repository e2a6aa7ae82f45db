"""The version of the code that wrote a result: the git commit of the checkout, with '-dirty'
when tracked files have uncommitted changes, or 'unknown' outside a git checkout. Every result
file of every stage records it."""

import subprocess
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]


def code_version():
    """'<40-hex commit>[-dirty]' of the checkout, or 'unknown'."""
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], cwd=REPO, capture_output=True,
                                text=True, check=True, timeout=10).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--untracked-files=no"], cwd=REPO,
                               capture_output=True, text=True, check=True, timeout=10).stdout.strip()
        return commit + ("-dirty" if dirty else "")
    except (OSError, subprocess.SubprocessError):
        return "unknown"
