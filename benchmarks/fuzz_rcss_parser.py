"""Fuzz `rcss_bridge.protocol.parse.parse_message` with a seeded mutation loop.

    python benchmarks/fuzz_rcss_parser.py --cases 200000 --seed 0

Every case must parse to a message or raise `ProtocolError`. Cases come from the recorded
transcripts in tests/fixtures/rcss, mutated as text (truncate, delete, duplicate, insert odd
tokens or random unicode) or as parse trees (replace, delete, duplicate or insert subtrees),
plus random S-expressions under protocol heads and random bytes. Prints the counts; a crash is
any other exception, a "net" case a ProtocolError that parse_message's last-resort handler made
out of an unexpected exception (a parser bug all the same). Exits 1 if either happened.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

from rcss_bridge.fuzzing import ODD_TOKENS, WORDS, judge
from rcss_bridge.protocol.sexp import Quoted, SExpr, parse_sexp, to_text

FIXTURES = Path(__file__).resolve().parents[1] / "tests" / "fixtures" / "rcss"


COUNTERS = {"message": "messages", "protocol_error": "protocol_errors", "net": "net"}


def received_lines() -> list[str]:
    lines = []
    for path in sorted(FIXTURES.glob("*.txt")):
        for line in path.read_text(encoding="utf-8").splitlines():
            if line and not line.startswith(("#", ">")):
                lines.append(line)
    return lines


def random_text(rng: random.Random, size: int) -> str:
    """Mostly protocol characters, some arbitrary code points (surrogates included)."""
    pool = '() "-.e0123456789abcfglprtk_'
    chars = [
        rng.choice(pool) if rng.random() < 0.8 else chr(rng.randrange(0x110000))
        for _ in range(size)
    ]
    return "".join(chars)


def random_atom(rng: random.Random) -> SExpr:
    kind = rng.randrange(6)
    if kind == 0:
        return rng.randint(-(10**20), 10**20) if rng.random() < 0.1 else rng.randint(-200, 200)
    if kind == 1:
        return rng.choice([rng.uniform(-200, 200), float("nan"), float("inf"), 1e-300, -0.0])
    if kind == 2:
        return Quoted(random_text(rng, rng.randrange(6)))
    if kind == 3:
        return random_text(rng, rng.randint(1, 5))
    return rng.choice(WORDS)


def random_tree(rng: random.Random, budget: int = 30) -> SExpr:
    """A random S-expression with at most about `budget` nodes (built without recursion)."""
    root: list[SExpr] = []
    open_lists = [root]
    for _ in range(rng.randrange(budget)):
        target = rng.choice(open_lists)
        if rng.random() < 0.3:
            child: list[SExpr] = []
            target.append(child)
            open_lists.append(child)
        else:
            target.append(random_atom(rng))
    return root if rng.random() < 0.8 else random_atom(rng)


def mutate_text(rng: random.Random, text: str) -> str:
    for _ in range(rng.randint(1, 4)):
        start = rng.randint(0, len(text))
        end = rng.randint(start, min(len(text), start + 40))
        operation = rng.randrange(4)
        if operation == 0:
            text = text[:start]
        elif operation == 1:
            text = text[:start] + text[end:]
        elif operation == 2:
            text = text[:end] + text[start:end] + text[end:]
        else:
            inserted = rng.choice(ODD_TOKENS) if rng.random() < 0.6 else random_text(rng, 3)
            text = text[:start] + inserted + text[start:]
    return text


def mutate_tree(rng: random.Random, text: str) -> str:
    expr = parse_sexp(text)
    for _ in range(rng.randint(1, 3)):
        node = expr
        while node and rng.random() < 0.6:
            child = rng.choice(node)
            if not isinstance(child, list):
                break
            node = child
        if not node:
            continue
        index = rng.randrange(len(node))
        operation = rng.randrange(4)
        if operation == 0:
            node[index] = random_tree(rng)
        elif operation == 1:
            del node[index]
        elif operation == 2:
            node.insert(index, node[index])
        else:
            node.insert(index, random_tree(rng))
    return to_text(expr)


def make_case(rng: random.Random, lines: list[str]) -> str | bytes:
    roll = rng.random()
    if roll < 0.4:
        return mutate_text(rng, rng.choice(lines))
    if roll < 0.75:
        return mutate_tree(rng, rng.choice(lines))
    if roll < 0.9:
        return to_text([rng.choice(WORDS), *(random_tree(rng) for _ in range(rng.randrange(8)))])
    if roll < 0.95:
        return bytes(rng.randrange(256) for _ in range(rng.randrange(80)))
    return random_text(rng, rng.randrange(80))


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--cases", type=int, default=100_000)
    parser.add_argument("--seed", type=int, default=0)
    args = parser.parse_args()
    rng = random.Random(args.seed)
    lines = received_lines()
    counts = {"messages": 0, "protocol_errors": 0, "net": 0, "crashes": 0}
    examples: list[str] = []
    start = time.perf_counter()
    for _ in range(args.cases):
        case = make_case(rng, lines)
        try:
            outcome, error = judge(case)
        except Exception as crash:  # counting exactly these is the point
            counts["crashes"] += 1
            examples.append(f"crash {type(crash).__name__}: {case!r:.300}")
            continue
        counts[COUNTERS[outcome]] += 1
        if outcome == "net":
            assert error is not None
            examples.append(f"net {type(error.__cause__).__name__}: {case!r:.300}")
    elapsed = time.perf_counter() - start
    print(f"cases: {args.cases} (seed {args.seed}, {args.cases / elapsed:.0f} cases/s)")
    for name, count in counts.items():
        print(f"{name}: {count}")
    for example in examples[:10]:
        print(example)
    return 1 if counts["crashes"] or counts["net"] else 0


if __name__ == "__main__":
    sys.exit(main())
