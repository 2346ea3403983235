#!/usr/bin/python3
"""A speed-up model of `verify lyapunov --certify` over N MPI ranks from a
certificate's tree (docs/commands/verify.md, "Boxes per second and a model for
many ranks"). It replays the search of verify/certify.cpp on the tree, which
does not depend on the rank count: every rank encloses the breadth-first start
alike (the six roots' levels until at least FRONTIER boxes are pending or
START_BOXES, 2048, are enclosed); the frontier's subtrees are the first
pieces, dealt round-robin (piece i to rank i mod N); in round k every
unfinished piece encloses at most min(32 * 2^k, 1024) boxes depth first, in
batches of up to 2048 from the top of its stack; after each round, while fewer
than 8192 pieces are unfinished, each unfinished piece in turn hands off every
pending box of its stack but the top one as a new piece, dealt to the rank with
the fewest unfinished pieces. A round lasts as long as its busiest rank; the
run, the start plus its rounds. `--static` models the deal before the
rebalancing (no hand-offs, rounds of 32 * 2^k boxes). Counts tree nodes only
(trial bisections scale with them) and ignores the gathers (one a round, and
one of the handed-off boxes).

    certify_rank_model.py CERT [--frontier 256] [--start-boxes 2048] [--ranks 1,2,4,...] [--static]
"""
import argparse

BATCH = 2048  # kBatch
ROUND_BOXES, ROUND_BOXES_MAX = 32, 1024  # kRoundBoxes, kRoundBoxesMax
MAX_PIECES = 8192  # kMaxPieces


def read_tree(path):
    """The nodes in preorder: whether each is a split, and its subtree's size."""
    with open(path) as f:
        lines = f.read().split("\n")[2:]
    if lines and lines[-1] == "":
        lines.pop()
    split = [line.startswith("s") for line in lines]
    size = [1] * len(lines)
    sizes = []
    for i in range(len(lines) - 1, -1, -1):
        if split[i]:
            size[i] = 1 + sizes.pop() + sizes.pop()
        sizes.append(size[i])
    return split, size


def breadth_first_start(split, size, frontier, start_boxes):
    pending, i = [], 0
    while i < len(split):  # the roots
        pending.append(i)
        i += size[i]
    enclosed = 0
    while pending and len(pending) < frontier and enclosed < start_boxes:
        enclosed += len(pending)
        pending = [c for p in pending if split[p] for c in (p + 1, p + 1 + size[p + 1])]
    return enclosed, pending


def replay(split, size, roots, static):
    """The rounds of the search, rank-independent: for each round the boxes each
    piece enclosed, which pieces were unfinished after it, and the pieces made."""
    stacks = [[r] for r in roots]
    finished = [False] * len(stacks)
    rounds = []  # (enclosed per piece, unfinished after the round, pieces made)
    k = 0
    while not all(finished):
        cap = ROUND_BOXES << min(k, 30)
        if not static:
            cap = min(cap, ROUND_BOXES_MAX)
        enclosed = {}
        for u, s in enumerate(stacks):
            if finished[u]:
                continue
            left, n_u = cap, 0
            while left > 0 and s:
                n = min(len(s), BATCH, left)
                taken = s[len(s) - n:]
                del s[len(s) - n:]
                left -= n
                n_u += n
                for b in taken:
                    if split[b]:
                        s.append(b + 1 + size[b + 1])
                        s.append(b + 1)
            enclosed[u] = n_u
            finished[u] = not s
        unfinished = [u for u in range(len(stacks)) if not finished[u]]
        made = 0
        count = len(unfinished)
        for u in ([] if static else unfinished):
            if count >= MAX_PIECES:
                break
            s = stacks[u]
            if len(s) < 2:
                continue
            for b in s[:-1]:
                stacks.append([b])
                finished.append(False)
            made += len(s) - 1
            count += len(s) - 1
            del s[:-1]
        rounds.append((enclosed, unfinished, made))
        k += 1
    return rounds, len(stacks)


def span(rounds, first_pieces, n):
    """Boxes enclosed by the busiest rank, round by round, on n ranks."""
    owner = [i % n for i in range(first_pieces)]
    total = 0
    for enclosed, unfinished, made in rounds:
        load = [0] * n
        for u, boxes in enclosed.items():
            load[owner[u]] += boxes
        total += max(load)
        on = [0] * n
        for u in unfinished:
            on[owner[u]] += 1
        for _ in range(made):
            r = on.index(min(on))
            on[r] += 1
            owner.append(r)
    return total


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cert")
    ap.add_argument("--frontier", type=int, default=256)
    ap.add_argument("--ranks", default="1,2,4,8,16,32,64,128,256")
    ap.add_argument("--start-boxes", type=int, default=2048, help="the breadth-first start's cap (kFrontierBoxes)")
    ap.add_argument("--static", action="store_true", help="the deal without rebalancing")
    a = ap.parse_args()
    split, size = read_tree(a.cert)
    total = len(split)
    enclosed, frontier = breadth_first_start(split, size, a.frontier, a.start_boxes)
    subtrees = [size[i] for i in frontier]
    rounds, pieces = replay(split, size, frontier, a.static)
    print("tree %d boxes; breadth-first start %d boxes; %d frontier subtrees, largest %d boxes (%.2f %%); "
          "%d rounds, %d pieces" % (total, enclosed, len(subtrees), max(subtrees), 100.0 * max(subtrees) / total,
                                    len(rounds), pieces))
    print("ranks  busiest rank's boxes  speed-up  efficiency")
    for n in [int(x) for x in a.ranks.split(",")]:
        busiest = enclosed + span(rounds, len(frontier), n)
        print("%5d  %20d  %8.2f  %9.2f" % (n, busiest, total / busiest, total / busiest / n))


if __name__ == "__main__":
    main()
