"""The benchmark suite's table (docs/suite.md) computed as Ray tasks, one per
row, through the `ctool` package, and compared with the committed table.

    pip install ./python ray
    python examples/python/ray_suite.py                      # local Ray
    python examples/python/ray_suite.py --address auto       # a Ray cluster
    python examples/python/ray_suite.py --local --tools single-2 dual-2   # no Ray

Every node needs the repository and the `ctool` package. Each task compiles
its tool, evaluates every scheduler column of docs/suite.json (the shipped
policy too) under the table's protocol and returns the wafers per episode and
the bounds; the script prints each row and exits 1 if a number differs from
the committed table (they are deterministic for a seed: a cluster gives the
same numbers as `ctoolc suite` on one machine). `--local` runs the same
function without Ray.
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any, Dict, List

import ctool

ROOT = Path(__file__).resolve().parents[2]


def row(root: str, committed: Dict[str, Any], protocol: Dict[str, Any]) -> Dict[str, Any]:
    """Recomputes one row of the table: bounds and every scheduler's wafers."""
    path = Path(root) / committed["path"]
    program = ctool.compile(path)
    h = protocol["horizon"]
    out: Dict[str, Any] = {"tool": committed["tool"], "bound": round(program.bound.within(h), 2), "results": []}
    for cell in committed["results"]:
        policy = str(Path(root) / cell["folder"]) if cell["policy"] == "ppo" else cell["policy"]
        e = ctool.evaluate(program if cell["policy"] != "ppo" else None, policy, episodes=protocol["episodes"],
                           dt=protocol["dt"], horizon=h, seed=protocol["first_seed"])
        out["results"].append({"policy": cell["policy"], "wafers": list(e.wafers)})
    return out


def differences(committed: Dict[str, Any], got: Dict[str, Any]) -> List[str]:
    diffs = []
    if committed["bound"] != got["bound"]:
        diffs.append(f"{got['tool']}: bound committed {committed['bound']}, now {got['bound']}")
    for c, g in zip(committed["results"], got["results"]):
        if c["wafers"] != g["wafers"]:
            diffs.append(f"{got['tool']}: {c['policy']} wafers committed {c['wafers']}, now {g['wafers']}")
    return diffs


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--table", default=str(ROOT / "docs" / "suite.json"), help="the committed table")
    ap.add_argument("--tools", nargs="*", help="only these rows (tool names)")
    ap.add_argument("--skip", nargs="*", default=[], help="leave out these schedulers (e.g. rollout: minutes per row)")
    ap.add_argument("--local", action="store_true", help="run the rows here, without Ray")
    ap.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray)")
    a = ap.parse_args()
    table = json.loads(Path(a.table).read_text())
    rows = [r for r in table["rows"] if not a.tools or r["tool"] in a.tools]
    for r in rows:
        r["results"] = [c for c in r["results"] if c["policy"] not in a.skip]
    if a.local:
        got = [row(str(ROOT), r, table["protocol"]) for r in rows]
    else:
        import ray

        ray.init(address=a.address)
        task = ray.remote(num_cpus=1)(row)
        got = ray.get([task.remote(str(ROOT), r, table["protocol"]) for r in rows])
    diffs = []
    for r, g in zip(rows, got):
        cells = ", ".join(f"{c['policy']} {sum(c['wafers']) / len(c['wafers']) * 3600 / table['protocol']['horizon']:.1f}"
                          for c in g["results"])
        print(f"{g['tool']}: bound {g['bound']}, {cells}")
        diffs += differences(r, g)
    for d in diffs:
        print(d)
    print(f"{len(rows)} rows, {len(diffs)} differences from {a.table}")
    return 1 if diffs else 0


if __name__ == "__main__":
    sys.exit(main())
