#!/usr/bin/env python3
"""Rewrite the generated tables of docs/parameters.md from the code, in place.

    python tools/parameter_docs.py

The page's prose stays as written; each table (a run of lines starting with "| parameter |")
is replaced, in order, by the node's parameter table and then one body's
(sph_ros.bridge.parameters.markdown_table, sph_ros.bridge.body_parameters.markdown_table).
test/test_tools.py fails while the page and the code disagree.
"""
import argparse
from pathlib import Path

from sph_ros.bridge import body_parameters
from sph_ros.bridge.parameters import markdown_table

PAGE = Path(__file__).resolve().parents[1] / "docs" / "parameters.md"


def main(argv=None) -> int:
    argparse.ArgumentParser(description=__doc__.split("\n")[0]).parse_args(argv)
    tables = iter([markdown_table(), body_parameters.markdown_table()])
    lines, out = PAGE.read_text().split("\n"), []
    i = 0
    while i < len(lines):
        if lines[i].startswith("| parameter |"):
            out.append(next(tables))
            while i < len(lines) and lines[i].startswith("|"):
                i += 1
            continue
        out.append(lines[i])
        i += 1
    PAGE.write_text("\n".join(out))
    print(f"rewrote the tables of {PAGE}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
