#!/usr/bin/python3
"""A speed-up model of `verify lyapunov --certify` over N MPI ranks from a
certificate's tree (docs/commands/verify.md, "Over many ranks"): every rank
encloses the breadth-first start alike (the six roots' levels until at least
FRONTIER boxes are pending or START_BOXES, 2048, are enclosed), then the frontier's subtrees
are dealt round-robin (subtree i to rank i mod N). A rank's work is its
subtrees' box counts; the run's is the start plus the largest rank's. Counts
tree nodes only (trial bisections scale with them) and ignores the rounds'
gathers.

    certify_rank_model.py CERT [--frontier 256] [--start-boxes 2048] [--ranks 1,2,4,...]
"""
import argparse


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cert")
    ap.add_argument("--frontier", type=int, default=256)
    ap.add_argument("--ranks", default="1,2,4,8,16,32,64,128,256")
    ap.add_argument("--start-boxes", type=int, default=2048, help="the breadth-first start's cap (kFrontierBoxes)")
    a = ap.parse_args()
    with open(a.cert) as f:
        lines = f.read().split("\n")[2:]
    if lines and lines[-1] == "":
        lines.pop()
    # Depth of each node (preorder, two children per split) and, backwards,
    # the size of its subtree.
    depth_of = [0] * len(lines)
    stack = []  # [children still to come, depth] of the open splits
    for i, line in enumerate(lines):
        while stack and stack[-1][0] == 0:
            stack.pop()
        if stack:
            stack[-1][0] -= 1
            depth_of[i] = stack[-1][1] + 1
        if line.startswith("s"):
            stack.append([2, depth_of[i]])
    size = [1] * len(lines)
    sizes = []
    for i in range(len(lines) - 1, -1, -1):
        if lines[i].startswith("s"):
            size[i] = 1 + sizes.pop() + sizes.pop()
        sizes.append(size[i])
    # The breadth-first start, level by level.
    by_depth = {}
    for i, d in enumerate(depth_of):
        by_depth.setdefault(d, []).append(i)
    enclosed, depth = 0, 0
    while True:
        level = by_depth.get(depth, [])
        if len(level) >= a.frontier or enclosed >= a.start_boxes or not level:
            break
        enclosed += len(level)
        depth += 1
    frontier = by_depth.get(depth, [])
    subtrees = [size[i] for i in frontier]
    total = len(lines)
    print("tree %d boxes; breadth-first start %d boxes to depth %d; %d frontier subtrees, largest %d boxes (%.2f %%)"
          % (total, enclosed, depth, len(subtrees), max(subtrees), 100.0 * max(subtrees) / total))
    print("ranks  largest rank's boxes  speed-up  efficiency")
    for n in [int(x) for x in a.ranks.split(",")]:
        load = [0] * n
        for k, s in enumerate(subtrees):
            load[k % n] += s
        span = enclosed + max(load)
        print("%5d  %20d  %8.2f  %9.2f" % (n, span, total / span, total / span / n))


if __name__ == "__main__":
    main()
