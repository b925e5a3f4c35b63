"""``raapwaste``: the command line of RaapWaste (run a trial, launch a graph, ...)."""

from __future__ import annotations

import argparse
import sys
from collections.abc import Sequence


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog='raapwaste', description=__doc__)
    sub = parser.add_subparsers(dest='command')
    sub.add_parser('run', help='run the default sorting trial (the main job)')
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if args.command is None:
        parser.print_help()
        return 0
    print(f'error: {args.command}: not available yet', file=sys.stderr)
    return 1
