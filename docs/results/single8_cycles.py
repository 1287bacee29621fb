#!/usr/bin/env python3
"""The 1-unit cycles of suite/single-8.ctool, worked out without the simulator
(docs/results.md, "Where the bound stays loose").

For each order of the five transfers (LP->PM1, PM1->PM2, ..., PM4->LP; the
cycle starts at LP->PM1) it prints:

* `cycle`: the steady seconds per wafer of a deterministic model of the
  schedule `cyclic` runs (the robot repeats the order, skips a transfer whose
  wafer is missing or whose next stage is full, waits for a processing wafer
  only when its stage is full, takes the oldest finished wafer, places into
  the nearest free chamber), at process times 36, 40 and 44 s;
* `relaxed`: the order-aware relaxation: every leg and approach at its
  cheapest crossing, and each stage's chambers empty at most 2T - (P + 2h)
  per wafer (P = 40 s) from a pick to the next place into the stage.

    python3 docs/results/single8_cycles.py
"""
import itertools
import math

H = 2.0  # handling, s
POS = {"LP": (0, 0)}
for name, xy in zip(
    ["PM1.1", "PM1.2", "PM2.1", "PM2.2", "PM3.1", "PM3.2", "PM4.1", "PM4.2"],
    [(1460, 1308), (1941, 1109), (2309, 741), (2508, 260), (2508, -260), (2309, -741), (1941, -1109), (1460, -1308)],
):
    POS[name] = xy
STAGE = {0: ["LP"], 5: ["LP"], **{s: [f"PM{s}.1", f"PM{s}.2"] for s in range(1, 5)}}
CHAMBERS = [m for s in range(1, 5) for m in STAGE[s]]


def d(a, b):
    """Crossing in seconds at 1000 mm/s."""
    (x1, y1), (x2, y2) = POS[a], POS[b]
    return math.hypot(x1 - x2, y1 - y2) / 1000


def cycle(order, process, wafers=150):
    ready = {m: None for m in CHAMBERS}
    placed = {m: 0 for m in CHAMBERS}
    at, t, seq, done = "LP", 0.0, 0, []
    while len(done) < wafers and t < 50_000:
        for k in order:
            src, dst = k - 1, k
            free = [m for m in STAGE[dst] if dst == 5 or ready[m] is None]
            if not free:
                continue
            if src == 0:
                a = "LP"
            else:
                held = [m for m in STAGE[src] if ready[m] is not None]
                if not held:
                    continue
                finished = [m for m in held if ready[m] <= t + d(at, m)]
                if finished:
                    a = min(finished, key=lambda m: placed[m])
                elif len(held) == len(STAGE[src]):
                    a = min(held, key=lambda m: ready[m])
                else:
                    continue
            b = "LP" if dst == 5 else min(free, key=lambda m: (d(a, m), m))
            t += d(at, a)
            if src:
                t = max(t, ready[a])
                ready[a] = None
            t += 2 * H + d(a, b)
            if dst == 5:
                done.append(t)
            else:
                seq += 1
                ready[b], placed[b] = t + process, seq
            at = b
    return (done[-1] - done[-101]) / 100


def cheapest(s, u):
    return min(d(a, b) for a in STAGE[s] for b in STAGE[u] if a != b or a == "LP")


def relaxed(order, occupied=40.0 + 2 * H):
    n = len(order)
    load = {k: cheapest(k - 1, k) for k in range(1, 6)}
    empty = lambda j, k: cheapest(j, k - 1)  # place into stage j, then pick from stage k - 1
    robot = sum(2 * H + load[k] for k in order) + sum(empty(order[i], order[(i + 1) % n]) for i in range(n))
    worst = robot
    for s in range(1, 5):
        # From the pick at s (transfer s + 1) to the next place into s (transfer s).
        j = order.index(s + 1)
        w = load[s + 1] + H
        while True:
            nxt = (j + 1) % n
            w += empty(order[j], order[nxt])
            if order[nxt] == s:
                w += H + load[s]
                break
            w += 2 * H + load[order[nxt]]
            j = nxt
        worst = max(worst, (w + occupied) / 2)
    return worst


rows = []
for rest in itertools.permutations([2, 3, 4, 5]):
    order = [1, *rest]
    rows.append((cycle(order, 40.0), [cycle(order, p) for p in (36.0, 44.0)], relaxed(order), order))
rows.sort()
print("order            cycle at 36 / 40 / 44 s   relaxed")
for c40, (c36, c44), r, order in rows[:8]:
    print(f"{'-'.join(map(str, order)):16s} {c36:6.2f} {c40:6.2f} {c44:6.2f}        {r:6.2f}")
print(f"least relaxed: {min(r[2] for r in rows):.2f} s per wafer")
