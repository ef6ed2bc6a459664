#!/usr/bin/env python3
"""Measurement tool (not the product path): METIS nested-dissection order of a node graph.

Reads the graph written by `eigen_split --export-graph FILE` (line a = neighbours of node a,
0-based) and writes the elimination order (line k = node eliminated k-th) for `eigen_split --perm`.

    .venv/bin/pip install pymetis   # not installed by `make deps`
    .venv/bin/python scripts/metis_order.py GRAPH.txt ORDER.txt
"""
import sys
import time

import numpy as np
import pymetis


def main():
    graph_path, out_path = sys.argv[1], sys.argv[2]
    adj = []
    with open(graph_path) as f:
        for line in f:
            adj.append(np.array(line.split(), dtype=np.int64))
    t = time.perf_counter()
    perm, iperm = pymetis.nested_dissection(adjacency=adj)
    dt = time.perf_counter() - t
    # pymetis: perm[k] = node eliminated k-th ("fill-reducing permutation", METIS' perm
    # maps new -> old is iperm in METIS notation); verify it is a permutation
    perm = np.asarray(perm)
    assert sorted(perm.tolist()) == list(range(len(adj)))
    np.savetxt(out_path, perm, fmt="%d")
    np.savetxt(out_path + ".inv", np.asarray(iperm), fmt="%d")
    print(f"METIS ND of {len(adj)} nodes in {dt:.3f} s -> {out_path} (and .inv)")


if __name__ == "__main__":
    main()
