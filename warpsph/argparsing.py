"""The argument parser of the command lines (python -m warpsph, ... study): a usage error is one
line and exit code 2, like every other bad input."""

from __future__ import annotations

import argparse


def empty_value(parser: argparse.ArgumentParser, namespace: argparse.Namespace) -> str | None:
    """The one-line complaint about the first option or argument given as an empty (or blank)
    string, None if there is none. An empty ``--out ''`` or ``--device ''`` would otherwise mean
    the default silently, as if the option had not been given."""
    for action in parser._actions:
        value = getattr(namespace, action.dest, None)
        values = value if isinstance(value, list) else [value]
        if any(isinstance(v, str) and not v.strip() for v in values):
            if action.option_strings:
                name = action.option_strings[-1]
                usage = f"{name} {action.metavar or action.dest.upper()}"
            else:
                name = usage = action.metavar or action.dest
            return f"{name}: an empty value is not allowed; {usage}: {(action.help or '').replace('%%', '%')}"
    return None


class OneLineParser(argparse.ArgumentParser):
    def error(self, message):  # one line, exit 2, no usage dump
        self.exit(2, f"warpsph: error: {message}\n")

    def parse_args(self, args=None, namespace=None):
        namespace = super().parse_args(args, namespace)
        message = empty_value(self, namespace)
        if message:
            self.error(message)
        return namespace
