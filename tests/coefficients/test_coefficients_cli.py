"""The coefficients stage has a command line with --help."""

import subprocess
import sys

from tests.conftest import REPO


def test_command_line_help_names_the_arguments():
    proc = subprocess.run([sys.executable, "-m", "coefficients", "--help"], cwd=REPO,
                          capture_output=True, text=True)
    assert proc.returncode == 0
    assert "trajectory" in proc.stdout and "--shear-gradient" in proc.stdout
