#!/usr/bin/env python3
"""The cruise limits of the source's clutch on the scooter, by hand (no clutchsim code).

The long-shoe capacity of docs/physics.md §2 (shoe moments about the pivot, the spring through
its linkage, the return spring) against the road load R = ½ρ·CdA·v² + f_w·M·g, for the source's
design (m = 0.1 kg, F_pre = 135 N) in Configurations A (shoes on the motor shaft, de-energizing
while the motor drives) and B (shoes on the driven shaft, energizing). The inputs are the
defaults listed in docs/physics.md §1 and the README's vehicle; nothing is read from the
program.

    python3 tests/peer/cruise_limits.py

It prints the contact speeds, the four limits (a slipping clutch closes at a steady speed only
above its μ_d limit; a locked one holds down to its μ_s limit) and the figures the README's
"Drive cycles" quotes for 55 km/h in A and 49 km/h in B.
"""

from math import acos, asin, cos, pi, radians, sin, sqrt

# The clutch (docs/physics.md §1), SI.
N_SHOES = 3
A_PIVOT = 0.046  # pivot to drum centre, m
R_CM = 0.046696  # the shoe's centre of mass from the drum's centre, m
C_ARM = 0.039516  # its lever arm about the pivot, m
R_S1, R_S2 = 0.050655, 0.000887  # the spring's lever arms, m
D_RETURN, F_RETURN = 0.055, 9.064  # the return spring's arm (m) and force (N)
R_DRUM = 0.0725
MU_D, MU_S = 0.1, 0.2
SPRING_TRAVEL = 4.5e-3  # preload compression, m
THETA1, THETA2 = radians(33.0), radians(93.0)  # the lining's arc

# The linkage (mm) that gives the spring's extension at contact.
A_MM, R_MM, LA, LB, AS2, L0 = 46.0, 72.5, 52.0, 12.5, 71.0, 38.0
LINING, GAP = 4.5, 0.5

# The design.
SHOE_MASS, PRELOAD = 0.1, 135.0

# The vehicle (README, "Drive cycles").
RHO, CDA, F_W, MASS, G = 1.167, 0.6, 0.02, 200.0, 9.80665
WHEEL_R, N1, N2 = 0.2364, 9.0, 5.0


def spring_extension_at_contact():
    """The spring's extension when the lining closes the gap, m (docs/physics.md §2)."""
    ab = 2 * A_MM * sin(pi / N_SHOES)
    rho0, rho1 = R_MM - LINING, R_MM - LINING + GAP
    e = sqrt(A_MM**2 + rho0**2 - 2 * A_MM * rho0 * cos(THETA2))
    phi_c = acos((A_MM**2 + e**2 - rho1**2) / (2 * A_MM * e)) - asin(rho0 * sin(THETA2) / e)
    al = acos((LB**2 + ab**2 - AS2**2) / (2 * LB * ab))
    be = acos((LA**2 + AS2**2 - L0**2) / (2 * LA * AS2))
    ga = asin(LB * sin(al) / AS2)

    def length(p):
        return sqrt(
            LA**2 + LB**2 + ab**2 + 2 * LA * LB * cos(al + be + ga)
            - 2 * ab * (LA * cos(be + ga + p) + LB * cos(al - p))
        )

    return (length(phi_c) - L0) * 1e-3


I_N = (THETA2 - THETA1) / 2 - (sin(2 * THETA2) - sin(2 * THETA1)) / 4
I_F = R_DRUM * (cos(THETA1) - cos(THETA2)) - (A_PIVOT / 2) * (sin(THETA2) ** 2 - sin(THETA1) ** 2)
K = cos(THETA1) - cos(THETA2)
F_CONTACT = PRELOAD + PRELOAD / SPRING_TRAVEL * spring_extension_at_contact()
OMEGA_CONTACT = sqrt(
    (F_CONTACT * (R_S1 + R_S2) + F_RETURN * D_RETURN) / (SHOE_MASS * R_CM * C_ARM)
)


def capacity(omega, sense, mu):
    """The clutch torque at shoe speed ω, N·m: sense +1 energizing, −1 de-energizing."""
    excess = (
        SHOE_MASS * R_CM * omega**2 * C_ARM
        - F_CONTACT * (R_S1 + R_S2)
        - F_RETURN * D_RETURN
    )
    if excess <= 0.0:
        return 0.0
    return N_SHOES * mu * R_DRUM * K * excess / (A_PIVOT * I_N - sense * mu * I_F)


def road(v_km_h):
    """The road load's torque at the driven shaft, N·m, and that shaft's speed, rad/s."""
    v = v_km_h / 3.6
    force = 0.5 * RHO * CDA * v * v + F_W * MASS * G
    return force * WHEEL_R / N2, v / WHEEL_R * N2


def limit(sense, mu):
    """The speed (km/h) at which the capacity at the driven shaft's speed meets the road load."""
    lo, hi = 20.0, 120.0
    for _ in range(100):
        mid = (lo + hi) / 2
        load, omega2 = road(mid)
        lo, hi = (mid, hi) if capacity(omega2, sense, mu) < load else (lo, mid)
    return lo


def rpm(omega):
    return omega * 30 / pi


def main():
    to_km_h = WHEEL_R * 3.6
    print(f"contact at {rpm(OMEGA_CONTACT):.0f} rpm: A at {OMEGA_CONTACT / N1 * to_km_h:.1f} km/h "
          f"(first gear), B at {OMEGA_CONTACT / N2 * to_km_h:.1f} km/h")
    print("limits, km/h (a slip closes above μ_d's; a lock holds down to μ_s's):")
    print(f"  A: μ_d {limit(-1, MU_D):.1f}, μ_s {limit(-1, MU_S):.1f}")
    print(f"  B: μ_d {limit(+1, MU_D):.1f}, μ_s {limit(+1, MU_S):.1f}")

    load, omega2 = road(55.0)
    td = capacity(omega2, -1, MU_D)
    lo, hi = omega2, 3 * omega2
    for _ in range(100):
        mid = (lo + hi) / 2
        lo, hi = (mid, hi) if capacity(mid, -1, MU_D) < load else (lo, mid)
    print(f"A at 55 km/h: drum {rpm(omega2):.0f} rpm, dynamic {td:.2f} N·m at it against "
          f"{load:.2f} N·m of road; a steady slip needs {lo - omega2:.2f} rad/s "
          f"({load * (lo - omega2):.1f} W); static {capacity(omega2, -1, MU_S):.2f} N·m")

    load, omega2 = road(49.0)
    td = capacity(omega2, +1, MU_D)
    slip = omega2 * (N1 / N2 - 1)
    print(f"B at 49 km/h, first gear: shoes {rpm(omega2):.0f} rpm, drag {td:.2f} N·m "
          f"(< {load:.2f} N·m of road: no upshift) over {slip:.1f} rad/s of slip: {td * slip:.0f} W")


if __name__ == "__main__":
    main()
