#!/usr/bin/env python3
"""Picks the committed corpus of a target under a byte budget (docs/fuzzing.md, Corpus).

    cd fuzz
    T=mcap; B=target/x86_64-unknown-linux-gnu/release/$T
    mkdir -p /tmp/merged && $B -merge=1 -use_counters=0 -merge_control_file=/tmp/cf_$T \
        /tmp/merged corpus_full/$T
    python3 trim_corpus.py /tmp/cf_$T 160000 seed_ finding > /tmp/keep_$T.txt
    rm corpus/$T/*; xargs -a /tmp/keep_$T.txt cp -t corpus/$T/

The files whose names start with one of the given prefixes are always kept; then, greedily, the
file that adds the most coverage edges not yet covered per byte, while the budget [bytes] lasts.
Reads libFuzzer's merge control file (its COV lines: the edges each file covers); prints the kept
paths, and the edges kept on stderr.
"""
import os
import sys


def main():
    control, budget, keep = sys.argv[1], int(sys.argv[2]), sys.argv[3:]
    lines = open(control).read().split("\n")
    n = int(lines[0])
    files = lines[2 : 2 + n]
    cov = {}
    for line in lines[2 + n :]:
        p = line.split()
        if p and p[0] == "COV":
            cov[int(p[1])] = set(p[2:])
    sizes = [os.path.getsize(f) for f in files]
    every = set().union(*cov.values())
    chosen = [i for i, f in enumerate(files) if os.path.basename(f).startswith(tuple(keep))]
    have = set().union(*(cov.get(i, set()) for i in chosen)) if chosen else set()
    used = sum(sizes[i] for i in chosen)
    rest = [i for i in range(n) if i not in chosen]
    while True:
        best, score = None, 0.0
        for i in rest:
            new = len(cov.get(i, set()) - have)
            if new and new / max(sizes[i], 64) > score and used + sizes[i] <= budget:
                best, score = i, new / max(sizes[i], 64)
        if best is None:
            break
        chosen.append(best)
        rest.remove(best)
        have |= cov[best]
        used += sizes[best]
    print(f"{len(chosen)} files, {used} bytes, {len(have)} of {len(every)} edges", file=sys.stderr)
    for i in chosen:
        print(files[i])


if __name__ == "__main__":
    main()
