"""The limit surfaces of docs/validation.md ("The limit surface and the critical angle"), resumable:

    python docs/studies/limit/run.py -o limit-study --workers 2                  # guided loads (the default)
    python docs/studies/limit/run.py -o limit-study-dead --workers 2 --load dead --only kendall-51-flat

Runs ``fibrillar limit`` on each scene of this folder (JKR and Kendall tips, theta0 = 51 and 60 deg, sphere
and flat, 250 fibres, 19 directions) and prints a Markdown table of the critical angles and the largest
tensile forces beside Autumn et al. 2006 (J. Exp. Biol. 209: 3569: arrays about 25 deg, single setae about 30).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from fibrillar.studies.limit import parse_angles, run_limit

HERE = Path(__file__).resolve().parent


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("-o", "--output", type=Path, default=Path("limit-study"))
    parser.add_argument("--workers", type=int, default=2)
    parser.add_argument("--angles", default="0:180:10")
    parser.add_argument("--load", choices=("guided", "dead"), default="guided")
    parser.add_argument("--only", help="run only the scenes whose name contains this (e.g. kendall)")
    args = parser.parse_args()
    angles = parse_angles(args.angles)
    print(
        "| tips | theta0 | surface | critical angle (deg) | pulled at (deg) | largest tension (uN) | pulled at (deg) |"
    )
    print("| --- | ---: | --- | ---: | ---: | ---: | ---: |")
    for scene in sorted(HERE.glob("*.toml")):
        if args.only and args.only not in scene.stem:
            continue
        law, angle, surface = scene.stem.split("-")
        s = run_limit(
            scene, args.output / scene.stem, angles, executor="local", workers=args.workers, loading=args.load
        )
        errors = [r["pull_angle_deg"] for r in s["directions"] if r["status"] != "ok"]
        if errors:
            print(f"<!-- {scene.stem}: no limit at {errors} deg -->")
        critical = "none" if s["critical_angle_deg"] is None else f"{s['critical_angle_deg']:.1f}"
        tension = f"{s['largest_tensile_force'] * 1e6:.3f} | {s['pull_angle_at_largest_tensile_force_deg']}"
        print(f"| {law} | {angle} | {surface} | {critical} | {s['pull_angle_at_critical_angle_deg']} | {tension} |")
    print("\nAutumn et al. 2006: critical angle about 25 deg for arrays, about 30 deg for single setae.")


if __name__ == "__main__":
    main()
