#!/usr/bin/python3
"""Exit 0 when two usvs bench outputs hold the same results, wall times aside.

    scripts/bench_outputs_equal.py DIR_A DIR_B

Compares results.csv (rows in any order, the wall-time column dropped) and summary.json (the
timing block and every key naming wall time or throughput dropped, at any depth); prints the
first difference otherwise (exit 1). The cluster tests use it to hold a sharded run, merged,
against a single-process run.
"""
import csv
import json
import sys


def timeless(value):
    if isinstance(value, dict):
        return {k: timeless(v) for k, v in value.items()
                if k != "timing" and "wall" not in k and "throughput" not in k and "elapsed" not in k}
    if isinstance(value, list):
        return [timeless(v) for v in value]
    return value


def rows(directory):
    with open(f"{directory}/results.csv", newline="") as f:
        reader = csv.reader(f)
        header = next(reader)
        keep = [i for i, name in enumerate(header) if "wall" not in name]
        return [header[i] for i in keep], sorted(tuple(r[i] for i in keep) for r in reader)


def main():
    a, b = sys.argv[1], sys.argv[2]
    (header_a, rows_a), (header_b, rows_b) = rows(a), rows(b)
    if header_a != header_b:
        sys.exit(f"results.csv headers differ:\n  {header_a}\n  {header_b}")
    if len(rows_a) != len(rows_b):
        sys.exit(f"results.csv: {len(rows_a)} rows in {a}, {len(rows_b)} in {b}")
    for ra, rb in zip(rows_a, rows_b):
        if ra != rb:
            sys.exit(f"results.csv rows differ:\n  {','.join(ra)}\n  {','.join(rb)}")
    summaries = [timeless(json.load(open(f"{d}/summary.json"))) for d in (a, b)]
    if summaries[0] != summaries[1]:
        sa, sb = (json.dumps(s, indent=1, sort_keys=True).splitlines() for s in summaries)
        first = next((i for i, (x, y) in enumerate(zip(sa, sb)) if x != y), min(len(sa), len(sb)))
        sys.exit(f"summary.json differs at line {first}:\n  {sa[first:first + 1]}\n  {sb[first:first + 1]}")
    print(f"{len(rows_a)} trials, identical results (wall times aside): {a} and {b}")


if __name__ == "__main__":
    main()
