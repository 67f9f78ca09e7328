"""Stabilize the torso walker's unstable gait and walk 50 steps from a perturbed start (paper 000).

    python examples/stabilize_walk.py

A torque between torso and stance leg, held during each step, ``u_k = -L (x_k - x*)``, with ``L`` by
pole placement at the paper's poles (0, 0.1, ..., 0.5). From a 1e-3 rad torso perturbation the
closed loop returns to the gait; the passive walker, whose largest eigenvalue is 68.9, falls within
a few steps. Writes no files.
"""

from bipedlab.passive.control import closed_loop_walk, stabilize
from bipedlab.passive.models import TorsoWalker

SLOPE = 0.05  # rad
PERTURBATION = (0.0, 0.0, 1e-3, 0.0, 0.0, 0.0)  # torso angle th3 + 1 mrad (stays on the section)


def main() -> None:
    model = TorsoWalker()
    stab = stabilize(model, SLOPE, "pole", poles=(0, 0.1, 0.2, 0.3, 0.4, 0.5))
    print("B =", " ".join(f"{v:.5f}" for v in stab.B.ravel()))
    print("L =", " ".join(f"{v:.5f}" for v in stab.L.ravel()))
    moduli = " ".join(f"{abs(e):.5f}" for e in stab.closed_loop_eigenvalues)
    print("closed-loop eigenvalues (moduli):", moduli)
    for name, controller in (("stabilized", stab), ("passive", "none")):
        walk = closed_loop_walk(model, SLOPE, 50, controller=controller, perturbation=PERTURBATION)
        end = f"fell ({walk.fall.reason})" if walk.fall is not None else "walked all 50"
        print(
            f"{name}: steps walked {walk.steps_walked}, {end}; |x_k - x*| at start "
            f"{walk.errors[0]:.2e}, at end {walk.errors[-1]:.2e}; "
            f"max |u| {abs(walk.torques).max():.3f} N m"
        )


if __name__ == "__main__":
    main()
