#!/usr/bin/python3
"""Writes a sample of a Lyapunov certificate's leaves (docs/verification.md,
"Certificate") for tests/verify/certificate_mpfi_test.cpp: rebuilds every box
from the splits as the checker does (bisection at 0.5 lo + 0.5 hi, the same
IEEE doubles in Python), keeps every Nth leaf of each kind, the leaves with the
largest bounds, and writes them with round-trip decimal numbers.

    sample_certificate.py CERT OUT [--proved N] [--excluded N] [--worst N]
"""
import argparse
import hashlib
import json
import sys


def leaves(lines, header):
    limits = header["leg"]["joint_limits"]
    radius = header["region"]["radius"]
    it = iter(enumerate(lines, start=3))
    for face in range(6):
        root = ([l for l, _ in limits] + [-1.0, -1.0, 0.0], [h for _, h in limits] + [1.0, 1.0, radius])
        stack = [root]
        while stack:
            lo, hi = stack.pop()
            number, line = next(it)
            kind, value = line.split()[:2]  # a proved leaf may name its form after the bound
            if kind == "s":
                d = int(value)
                m = 0.5 * lo[d] + 0.5 * hi[d]
                left = (lo[:], hi[:])
                right = (lo[:], hi[:])
                left[1][d] = m
                right[0][d] = m
                stack.append(right)
                stack.append(left)
                continue
            yield number, face, lo, hi, kind, value


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("cert")
    ap.add_argument("out")
    ap.add_argument("--proved", type=int, default=300)
    ap.add_argument("--excluded", type=int, default=40)
    ap.add_argument("--worst", type=int, default=40)
    ap.add_argument("--command", default="")
    a = ap.parse_args()
    data = open(a.cert, "rb").read()
    text = data.decode().split("\n")
    if text[-1] == "":
        text.pop()
    header = json.loads(text[1])
    all_leaves = list(leaves(text[2:], header))
    by_kind = {}
    for leaf in all_leaves:
        by_kind.setdefault(leaf[4] if leaf[4] == "p" else leaf[5], []).append(leaf)
    chosen = {}
    for kind, group in by_kind.items():
        n = a.proved if kind == "p" else a.excluded
        stride = max(1, len(group) // n)
        for leaf in group[::stride][:n]:
            chosen[leaf[0]] = leaf
    for leaf in sorted(by_kind.get("p", []), key=lambda l: -float(l[5]))[: a.worst]:
        chosen[leaf[0]] = leaf
    with open(a.out, "w") as out:
        out.write("# A sample of the leaves of the paper leg's whole-box Lyapunov certificate, written by\n")
        out.write("# tests/verify/sample_certificate.py for tests/verify/certificate_mpfi_test.cpp.\n")
        if a.command:
            out.write("# certificate: " + a.command + "\n")
        out.write("# sha256 %s of the certificate, %d lines, %d leaves (%s); %d sampled\n" % (
            hashlib.sha256(data).hexdigest(), len(text), len(all_leaves),
            ", ".join("%s %d" % (k, len(v)) for k, v in sorted(by_kind.items())), len(chosen)))
        out.write("# then: line face lo0 hi0 lo1 hi1 ... lo5 hi5 kind value (q in rad, face coordinates, rho in m)\n")
        out.write(text[0] + "\n" + text[1] + "\n")
        for number in sorted(chosen):
            _, face, lo, hi, kind, value = chosen[number]
            box = " ".join("%r %r" % (l, h) for l, h in zip(lo, hi))
            out.write("%d %d %s %s %s\n" % (number, face, box, kind, value))
    return 0


if __name__ == "__main__":
    sys.exit(main())
