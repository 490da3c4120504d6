#!/usr/bin/env python3
"""Thin entry point: ``python bringup.py --phase cruise`` (see README.md).

Runs :func:`tailsitter_bringup.cli.main`. When started by a Python that lacks the project
packages but the repository's ``.venv/`` exists, it re-executes itself with ``.venv/bin/python``.
"""
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
VENV_PYTHON = os.path.join(HERE, ".venv", "bin", "python")

try:
    from tailsitter_bringup.cli import main
except ImportError:
    if os.path.exists(VENV_PYTHON) and os.path.realpath(sys.prefix) != os.path.realpath(
        os.path.join(HERE, ".venv")
    ):
        os.execv(VENV_PYTHON, [VENV_PYTHON, os.path.abspath(__file__), *sys.argv[1:]])
    sys.stderr.write(
        "bringup.py: the project packages are not installed; run scripts/setup_venv.sh first\n"
    )
    sys.exit(2)

if __name__ == "__main__":
    sys.exit(main())
