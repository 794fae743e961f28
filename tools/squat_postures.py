"""Renders the start postures at 80, 90, 100, 110, 120 and 130% side by side (like the paper's
figure 4), each in static equilibrium, muscles coloured by their holding activation.

    python tools/squat_postures.py [docs/squat_postures.png]
"""
import sys
from pathlib import Path

import numpy as np

from jumpsim.export.render import label_image, pose_image, write_png
from jumpsim.model import build
from jumpsim.pose import start_state

PERCENTS = (80, 90, 100, 110, 120, 130)


def main(path: Path) -> None:
    model = build()
    tiles = []
    for p in PERCENTS:
        state = start_state(p, model)
        tile = pose_image(model, state, width=320, height=480)
        tiles.append(label_image(tile, f"{p}%  knee {state.knee_flexion_deg:.0f} deg  BCM {state.bcm[2]:.2f} m"))
        print(f"{p}%: knee {state.knee_flexion_deg:.1f} deg, BCM {state.bcm[2]:.3f} m", flush=True)
    path.parent.mkdir(parents=True, exist_ok=True)
    write_png(path, np.concatenate(tiles, axis=1))
    print(f"wrote {path}")


if __name__ == "__main__":
    main(Path(sys.argv[1]) if len(sys.argv) > 1 else Path("docs/squat_postures.png"))
