"""What the Kendall law's two modelling choices do to an array (docs/model.md, section 4).

    python benchmarks/kendall_choices.py          # 40 fibres of examples/fig5-kendall.toml, ~2 min

The peel angle read from the force or from the shaft (docs/model.md §4, Kendall), and the shear limits of a
compressed spatula (the paper gives none): the peak compression while loading, the maximum
adhesion and the drag means, for each of the four combinations.
"""

import tomllib
from pathlib import Path

from fibrillar.engine.select import simulate
from fibrillar.scene.files import scene_from_dict

ROOT = Path(__file__).resolve().parents[1]


def main(count: int = 40) -> None:
    print(f"{count} fibres of examples/fig5-kendall.toml\n")
    print("| peel_angle | compression_shear | peak compression, load | max adhesion | mean normal, drag", end="")
    print(" | mean shear, drag |")
    print("| --- | --- | ---: | ---: | ---: | ---: |")
    for peel_angle in ("force", "shaft"):
        for compression_shear in ("peel", "max"):
            data = tomllib.loads((ROOT / "examples" / "fig5-kendall.toml").read_text())
            data["array"]["count"] = count
            data["tip"].update(peel_angle=peel_angle, compression_shear=compression_shear)
            result = simulate(scene_from_dict(data))
            s, t = result.summary, result.trace
            compression = t.normal_force[t.phase == 0].max()
            print(
                f"| {peel_angle} | {compression_shear} | {compression * 1e9:.0f} nN | {s['max_adhesion'] * 1e9:.0f} nN "
                f"| {s['mean_normal_drag'] * 1e9:.0f} nN | {s['mean_shear_drag'] * 1e9:.0f} nN |",
                flush=True,
            )


if __name__ == "__main__":
    main()
