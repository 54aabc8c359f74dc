#!/usr/bin/python3
"""Print the table of bad inputs and their messages that the tests assert (markdown), from
the parametrized bad-input tests themselves, so that doc/reliability.md and the tests
cannot disagree.  Run from the repository root:  tools/fuzz/bad_input_table.py"""
import importlib
import inspect
import os
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "..", "unittest", "python"))

MODULES = ["test_atom_style", "test_rbsn", "test_fictitious", "test_fracture",
           "test_cleavage_split", "test_fix_point_load", "test_grain_timestep", "test_stability",
           "test_graded",
           "test_voronoi_cli"]


def cell(v):
    if callable(v):
        return "(edited data file)"
    if isinstance(v, (list, tuple)):
        v = " ".join(str(a) for a in v)
    return "`" + str(v).replace("\n", " / ").replace("|", "\\|") + "`"


def main():
    print("| test | input | message (regular expression or substring) |")
    print("|---|---|---|")
    n = 0
    for name in MODULES:
        mod = importlib.import_module(name)
        for fname, fn in inspect.getmembers(mod, inspect.isfunction):
            if not fname.startswith("test_"):
                continue
            for mark in getattr(fn, "pytestmark", []):
                if mark.name != "parametrize":
                    continue
                argnames = [a.strip() for a in mark.args[0].split(",")]
                if "message" not in argnames:
                    continue
                values = mark.args[1]
                if isinstance(values, dict):
                    values = [(k,) + tuple(v) for k, v in values.items()]
                for row in values:
                    row = dict(zip(argnames if len(argnames) == len(row) else ["case", "edit", "message"], row))
                    inp = row.get("line", row.get("args", row.get("consts", row.get("text", row.get("case")))))
                    print(f"| {name}.{fname} | {cell(inp)} | {cell(row['message'])} |")
                    n += 1
            # a dict of cases used through one parametrized name
            if fname == "test_bad_input" and hasattr(mod, "BAD") and isinstance(mod.BAD, dict):
                for case, (_, msg) in sorted(mod.BAD.items()):
                    print(f"| {name}.{fname} | {case} | {cell(msg)} |")
                    n += 1
    print(f"\n{n} cases.")


if __name__ == "__main__":
    main()
