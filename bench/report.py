#!/usr/bin/env python3
"""Assembles docs/benchmarks.md: the prose of bench/report/*.md, in name order, with each line
"@@ NAME" replaced by the table NAME.md that bench/run_all.sh's tools wrote to TABLES (or by a
line saying it was not measured, and why, where the file is missing).

Usage: bench/report.py REPORT_FOLDER TABLES_FOLDER > docs/benchmarks.md
"""
import os
import sys


def main():
    report, tables = sys.argv[1], sys.argv[2]
    parts = sorted(f for f in os.listdir(report) if f.endswith(".md"))
    out = []
    for part in parts:
        with open(os.path.join(report, part)) as f:
            for line in f:
                if not line.startswith("@@ "):
                    out.append(line)
                    continue
                name = line[3:].strip()
                path = os.path.join(tables, name + ".md")
                if os.path.exists(path):
                    with open(path) as t:
                        out.append(t.read().strip("\n") + "\n")
                else:
                    out.append(f"(Not measured in this run: {name}.md is missing; see "
                               "bench/run_all.sh for what it needs.)\n")
        if out and out[-1].strip():
            out.append("\n")
    sys.stdout.write("".join(out).rstrip("\n") + "\n")


if __name__ == "__main__":
    main()
