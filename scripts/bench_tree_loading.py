"""How fast big tree files load and validate: seconds per MB, XML and YAML.

    .venv/bin/python scripts/bench_tree_loading.py [--mb 10] [--repeat 1]

Writes generated trees of about ``--mb`` MB to a temporary folder (a Sequence of many ``Log``
nodes; the XML also once on a single line) and prints, for each, the load and validation time
and seconds per MB. Loading should be roughly linear in the size.
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path


def _xml(n: int) -> str:
    body = "".join(f'      <Log name="log{i}" message="step {i} of the long patrol"/>\n' for i in range(n))
    return (
        f'<root BTCPP_format="4" main_tree_to_execute="Main">\n  <BehaviorTree ID="Main">\n    <Sequence>\n'
        f"{body}    </Sequence>\n  </BehaviorTree>\n</root>\n"
    )


def _yaml(n: int) -> str:
    body = "".join(f'          - Log: {{name: log{i}, message: "step {i} of the long patrol"}}\n' for i in range(n))
    return f"main_tree: Main\ntrees:\n  Main:\n    root:\n      Sequence:\n        children:\n{body}"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mb", type=float, default=10.0, help="size of each tree file in MB (default 10)")
    parser.add_argument("--repeat", type=int, default=1, help="runs per file; the fastest counts (default 1)")
    args = parser.parse_args()

    from capermoma_bt.app.cli_tree import _catalog
    from capermoma_bt.framework.treefile import load_tree
    from capermoma_bt.framework.validate import validate

    folder = Path(tempfile.mkdtemp(prefix="capermoma-bench-"))
    n_xml = int(args.mb * 1e6 / 68)
    n_yaml = int(args.mb * 1e6 / 75)
    files = {"wide.xml": _xml(n_xml), "wide.yaml": _yaml(n_yaml), "one-line.xml": _xml(n_xml).replace("\n", "")}
    catalog = _catalog()
    for name, text in files.items():
        path = folder / name
        path.write_text(text)
        mb = os.path.getsize(path) / 1e6
        best_load = best_validate = float("inf")
        for _ in range(args.repeat):
            t0 = time.perf_counter()
            doc = load_tree(path)
            t1 = time.perf_counter()
            validate(doc, catalog, [])
            t2 = time.perf_counter()
            best_load, best_validate = min(best_load, t1 - t0), min(best_validate, t2 - t1)
        print(
            f"{name:13s} {mb:6.2f} MB  load {best_load:6.2f} s ({best_load / mb:.2f} s/MB)  "
            f"validate {best_validate:5.2f} s ({best_validate / mb:.2f} s/MB)",
            flush=True,
        )


if __name__ == "__main__":
    main()
