"""Does the paper's scheme on the numpy engine depend on which fibres share a batch? (issue 14)

The numpy engine's paper scheme (``fibrillar.engine.paper_scheme.PaperScheme.swing``) samples the swing-back
(eq. 5.2, ``docs/model.md`` 9.6) of every fibre that detaches in the same step at one count, that of the
longest sweep of the batch; a scheme written per fibre samples each fibre's swing at its own count. This
script runs each paper-scheme scene of ``results.json`` twice on the numpy engine, as it is and with
``swing`` called one fibre at a time (each at its own count; nothing else changed), and prints the
differences by the regression test's rule (``record.differences``). A scene whose results differ is one
the port of the paper's scheme onto the per-fibre rules is expected to change: ``tests/test_regression.py``
marks it ``xfail(strict=False)`` with the figures printed here (and accepts the ``per_fibre_swing`` record
that ``record.py`` keeps, the same run as here). The patch is ``record.per_fibre_swing``.

Usage: ``python tests/regression/batch_dependence.py [NAME ...]`` (every paper-scheme scene by default).
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))

import record  # noqa: E402


def main(names: list[str]) -> int:
    runs = [r for r in record.load() if r["scene"].get("numerics", {}).get("scheme") == "paper"]
    runs = [r for r in runs if not names or r["name"] in names]
    differ = 0
    for r in runs:
        start = time.perf_counter()
        batched, _ = record.run(r["scene"])
        alone, _ = record.run(r["scene"], per_fibre=True)
        problems = record.differences(batched, alone)
        moved = {k: (alone[k] - batched[k]) / abs(batched[k]) for k in record.PEAKS + record.INTEGRALS if batched[k]}
        same_as_file = not record.differences(r, batched)
        print(f"{r['name']} ({time.perf_counter() - start:.0f} s; batched run matches results.json: {same_as_file})")
        print("  relative change, per fibre against batched: " + ", ".join(f"{k} {v:+.1e}" for k, v in moved.items()))
        for p in problems or ["no difference beyond the tolerances"]:
            print(f"  {p}")
        differ += bool(problems)
    print(f"{differ} of {len(runs)} paper-scheme scenes depend on the swing-back's batch")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
