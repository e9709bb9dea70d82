"""The table of the paper's claims with shearopt's verdicts (claim, where, how, verdict,
numbers), as Markdown and JSON.

    python studies/claims.py [--quick] [--out results]
"""

from __future__ import annotations

import argparse
import json
import sys
from collections.abc import Sequence
from pathlib import Path

from shearopt._atomic import atomic_write_text
from shearopt.cache import cached_json
from shearopt.validate import claims, table_rows


def main(argv: Sequence[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("--quick", action="store_true")
    ap.add_argument("--out", default="results")
    ns = ap.parse_args(argv)
    out = Path(ns.out)
    data = cached_json(
        out / "cache",
        "claims",
        {"quick": ns.quick, "v": 1},
        lambda: [c.to_dict() for c in claims(ns.quick)],
    )
    from shearopt.validate import Claim

    rows = table_rows([Claim(**d) for d in data])
    lines = ["| # | claim | where | how | verdict | numbers |", "|---|---|---|---|---|---|"]
    lines += ["| " + " | ".join(r) + " |" for r in rows]
    out.mkdir(parents=True, exist_ok=True)
    atomic_write_text(out / "claims.md", "\n".join(lines) + "\n")
    atomic_write_text(out / "claims.json", json.dumps(data, indent=1, default=float))
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
