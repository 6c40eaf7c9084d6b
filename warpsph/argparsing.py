"""The argument parser of the command lines (python -m warpsph, ... study): a usage error is one
line and exit code 2, like every other bad input."""

from __future__ import annotations

import argparse


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        self.exit(2, f"warpsph: error: {message}\n")
