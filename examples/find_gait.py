"""Find the torso walker's period-1 gaits on a 0.05 rad slope and print their stability (paper 000).

    python examples/find_gait.py

The long gait is the paper's: period 0.718 s, step 0.489 m, eigenvalues 68.89246,
-0.05672 +/- 0.64713i, 0.14375, 0.00898 and 0 (the section's), so it is unstable. Writes no files.
"""

from bipedlab.passive.analysis import find_gait
from bipedlab.passive.models import TorsoWalker

SLOPE = 0.05  # rad


def main() -> None:
    model = TorsoWalker()  # Table 1 of paper 000: m_u = m_h = 10 kg, m_l = 5 kg, legs 1 m
    for family in ("long", "short"):
        gait = find_gait(model, SLOPE, gait=family)  # no guess: scan, then continue to SLOPE
        print(f"{family} gait on slope {SLOPE} rad")
        print("  state x* (rad, rad/s):", " ".join(f"{v:.6f}" for v in gait.state))
        print(
            f"  period {gait.period:.5f} s, step length {gait.step_length:.5f} m, "
            f"speed {gait.speed:.4f} m/s"
        )
        print("  eigenvalues:", ", ".join(f"{e.real:.5f}{e.imag:+.5f}j" for e in gait.eigenvalues))
        print(
            f"  max |eigenvalue| {gait.max_abs_eigenvalue:.5f}: "
            f"{'stable' if gait.stable else 'unstable'}"
        )


if __name__ == "__main__":
    main()
