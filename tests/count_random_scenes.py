"""Count the outcomes of N random scenes (the property of ``test_random_scenes.py``) without stopping at the first.

    python tests/count_random_scenes.py 1000 [--self-affine] [--jsonl out.jsonl]

The scenes are hypothesis's derandomized draws of ``strategies.scenes.scenes`` (the same N every time, on any
machine), run on the compiled engine; ``--self-affine`` draws random self-affine profiles too (a quarter of the
scenes, ``strategies.scenes.SURFACES``), a different set of scenes. Prints how many hit a bound, how many break the N-tip tension bound where
it applies (docs/model.md 9.15) and how many give a non-finite value, and lists the scenes that did.
"""

from __future__ import annotations

import argparse
import json
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
from hypothesis import HealthCheck, Phase, given, settings
from tqdm import tqdm

sys.path.insert(0, str(Path(__file__).resolve().parent))

from strategies.scenes import SURFACES, scenes  # noqa: E402
from test_random_scenes import outcome  # noqa: E402


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("count", type=int, nargs="?", default=1000)
    parser.add_argument("--jsonl", type=Path, help="write each scene's outcome as a JSON line")
    parser.add_argument("--self-affine", action="store_true", help="draw random self-affine profiles too")
    args = parser.parse_args(argv)
    totals: Counter = Counter()
    rows: list[dict] = []
    bar = tqdm(total=args.count, unit="scene")
    started = time.perf_counter()

    @settings(
        max_examples=args.count,
        derandomize=True,
        database=None,
        phases=[Phase.generate],
        deadline=None,
        suppress_health_check=list(HealthCheck),
    )
    @given(scenes(engine="compiled", surfaces=SURFACES + ("self_affine",) if args.self_affine else SURFACES))
    def run(scene):
        try:
            with np.errstate(all="raise"):  # as tests/conftest.py runs every test
                out = outcome(scene)
        except Exception as exc:  # noqa: BLE001 - counted and listed, not raised: the count goes on
            out = {
                "bounds": {},
                "tension": None,
                "limit": None,
                "finite": False,
                "error": f"{type(exc).__name__}: {exc}",
            }
        totals["scenes"] += 1
        totals["bound"] += bool(out["bounds"])
        totals["tension checked"] += out["limit"] is not None
        totals["tension broken"] += out["limit"] is not None and out["tension"] > out["limit"]
        totals["non-finite"] += not out["finite"]
        bad = bool(out["bounds"]) or not out["finite"] or (out["limit"] is not None and out["tension"] > out["limit"])
        if bad or args.jsonl:
            rows.append({"scene": scene.model_dump(mode="json"), **out, "bad": bad})
        bar.update(1)

    run()
    bar.close()
    print(f"{totals['scenes']} scenes in {time.perf_counter() - started:.0f} s: {totals['bound']} hit a bound, "
          f"{totals['tension broken']} of {totals['tension checked']} checked break the tension bound, "
          f"{totals['non-finite']} non-finite")  # fmt: skip
    for row in rows:
        if row["bad"]:
            s = row["scene"]
            print(json.dumps({k: s[k] for k in ("seed", "array", "tip", "surface", "path", "effects", "numerics")}),
                  row["bounds"], row["error"] or "", flush=True)  # fmt: skip
    if args.jsonl:
        args.jsonl.write_text("".join(json.dumps(r) + "\n" for r in rows))
    return 0


if __name__ == "__main__":
    sys.exit(main())
