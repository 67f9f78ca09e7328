"""A 20 x 20 basin of attraction of the stabilized torso walker, saved as .npz and drawn to PNG.

    python examples/basin.py [OUT_DIR]

Perturbs the torso angle and rate (th3, dth3) of the long gait on a 0.05 rad slope over
+/-0.01 rad x +/-0.1 rad/s, walks 30 steps from each point under the pole-placement stabilizer, and
counts the points that converge back to the gait. Writes ``basin.npz`` and ``basin.png`` into
OUT_DIR (default: ``$BIPEDLAB_EXAMPLES_OUT``, else a new temporary folder).
"""

import os
import sys
import tempfile
from pathlib import Path

from bipedlab.passive.analysis import basin
from bipedlab.passive.control import stabilize
from bipedlab.passive.models import TorsoWalker
from bipedlab.viz.passive_analysis import plot_basin

SLOPE = 0.05  # rad


def out_dir() -> Path:
    """The folder this example writes into: argv[1], $BIPEDLAB_EXAMPLES_OUT or a new temp folder."""
    given = sys.argv[1] if len(sys.argv) > 1 else os.environ.get("BIPEDLAB_EXAMPLES_OUT")
    path = Path(given) if given else Path(tempfile.mkdtemp(prefix="bipedlab-example-"))
    path.mkdir(parents=True, exist_ok=True)
    return path


def main() -> None:
    out = out_dir()
    model = TorsoWalker()
    stab = stabilize(model, SLOPE, "pole", poles=(0, 0.1, 0.2, 0.3, 0.4, 0.5))
    result = basin(
        model,
        SLOPE,
        stab.x_star,
        gain=stab.L,
        plane="th3,dth3",
        span="0.01,0.1",
        grid="20x20",
        steps=30,
    )
    result.save(out / "basin.npz")
    plot_basin(result, out / "basin.png", model, title="stabilized torso walker, slope 0.05 rad")
    s = result.summary()
    print(
        f"points {s['points']}, converged {s['converged']} ({s['converged_fraction']:.3f}), "
        f"survived all steps {s['survived_all']}"
    )
    print(f"wrote {out / 'basin.npz'} and {out / 'basin.png'}")


if __name__ == "__main__":
    main()
