#!/usr/bin/env python3
"""Random overrides of the shipped scenes, each value inside its key's documented range.

    python3 tests/fuzz/overrides.py [--runs 3000] [--seed 1] [--bin target/release/clutchsim]
                                    [--always KEY=VALUE ...]

Every run must end with exit 0, or exit 2 only for a rule between keys (a preload too stiff for
the geometry, say), or exit 1 naming a reason of the model (the operating range, a grade the
drive cannot climb); never a panic, a hang (60 s), a step-size failure or a non-finite value.
Prints each failure with its command, and a tally. Not part of CI (minutes on 2 cores).
"""
import argparse
import random
import subprocess
import sys
from pathlib import Path

REPO = Path(__file__).resolve().parent.parent.parent
SCENES = sorted((REPO / "scenes").glob("*.toml"))
VEHICLE = {"scooter", "wmtc"}

# (key, low, high, how to draw): the documented ranges (README, scene table); for a choice,
# the allowed values in place of low.
ANY = [
    ("clutch.shoe_mass_kg", 1e-3, 10, "log"),
    ("clutch.spring_preload_n", 0, 1e5, "log0"),
    ("clutch.spring_rate_n_per_mm", 0, 1e5, "log0"),
    ("clutch.geo_scale", 0.5, 2, "lin"),
    ("clutch.mu_dynamic", 0.01, 0.1, "log"),
    ("clutch.mu_static", 0.1, 0.7, "lin"),
    ("clutch.rubber_block_force_n", 0, 1e4, "log0"),
    ("clutch.lining_gap_mm", 0, 4.4, "lin"),
    ("clutch.carrier_inertia_kg_m2", 0, 1, "log0"),
    ("clutch.drum_inertia_kg_m2", 0, 1, "log0"),
    ("gearbox.first_ratio", 1.01, 100, "log"),
    ("gearbox.second_ratio", 0.1, 1.0, "lin"),
    ("gearbox.input_inertia_kg_m2", 1e-5, 100, "log"),
    ("gearbox.driven_inertia_kg_m2", 1e-5, 100, "log"),
    ("gearbox.configuration", ("A", "B"), None, "choice"),
    ("sim.relative_tolerance", 1e-12, 1e-7, "log"),
    ("sim.absolute_tolerance", 1e-12, 1e-5, "log"),
    ("sim.max_step_s", 1e-3, 100, "log"),
    ("thermal.ambient_c", -40, 60, "lin"),
    ("thermal.drum_mass_kg", 0.05, 100, "log"),
    ("thermal.drum_specific_heat_j_per_kg_k", 100, 1e4, "log"),
    ("thermal.shoe_specific_heat_j_per_kg_k", 100, 1e4, "log"),
    ("thermal.heat_to_drum_fraction", 0, 1, "lin"),
    ("thermal.contact_conductance_w_per_k", 0, 100, "log0"),
    ("thermal.drum_cooling_still_w_per_k", 0, 100, "log0"),
    ("thermal.shoe_cooling_still_w_per_k", 0, 100, "log0"),
    ("wear.specific_wear_mm3_per_j", 0, 1, "log0"),
    ("wear.doubling_per_k", 2, 1000, "log"),
    ("sim.method", ("dopri5", "dop853", "vern9"), None, "choice"),
]
VEHICLE_KEYS = [
    ("load.vehicle_mass_kg", 10, 5000, "log"),
    ("load.grade_deg", -44.9, 44.9, "lin"),
    ("load.rear_wheel_radius_mm", 50, 2000, "log"),
    ("load.air_density_kg_m3", 0, 10, "lin"),
    ("load.drag_area_m2", 0, 10, "lin"),
    ("load.rolling_coefficient", 0, 1, "lin"),
    ("load.gravity_m_s2", 0, 30, "lin"),
    ("load.motor_inertia_kg_m2", 0, 100, "log0"),
    ("load.rear_wheel_inertia_kg_m2", 0, 100, "log0"),
]
CYCLE_KEYS = [
    ("load.driver_kp_per_km_h", 0, 10, "lin"),
    ("load.driver_ki_per_m", 0, 10, "lin"),
    ("load.driver_preview_s", 0, 10, "lin"),
    ("load.brake_max_torque_nm", 1, 1e4, "log"),
    ("load.trace_tolerance_km_h", 0.01, 100, "log"),
]
FAILURES = ("panicked", "step size", "steps by", "non-finite", "cannot settle", "stops rather")


def draw(rng, low, high, how):
    """A value in [low, high]: an end a fifth of the time, else log- or linearly uniform."""
    if how == "choice":
        return rng.choice(low)
    if rng.random() < 0.2:
        return rng.choice([low, high])
    if how == "lin":
        return rng.uniform(low, high)
    if how == "log0" and rng.random() < 0.2:
        return low
    lo = max(low, high * 1e-6) if how == "log0" else low
    return lo * (high / lo) ** rng.random()


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=3000)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bin", default=str(REPO / "target/release/clutchsim"))
    ap.add_argument(
        "--always",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="an override every run gets, after the random ones (sim.method=\"vern9\", say)",
    )
    args = ap.parse_args()
    rng = random.Random(args.seed)
    tally = {}
    for i in range(args.runs):
        scene = rng.choice(SCENES)
        keys = list(ANY)
        if any(scene.stem.startswith(v) for v in VEHICLE):
            keys += VEHICLE_KEYS
        if scene.stem.startswith("wmtc"):
            keys += CYCLE_KEYS
        sets = []
        for key, low, high, how in rng.sample(keys, rng.randint(1, 3)):
            v = draw(rng, low, high, how)
            sets += ["--set", f"{key}={v!r}" if how != "choice" else f'{key}="{v}"']
        for kv in args.always:
            sets += ["--set", kv]
        cmd = [args.bin, "run", str(scene), "-q", *sets]
        try:
            p = subprocess.run(cmd, capture_output=True, text=True, timeout=60)
            code, err = p.returncode, p.stderr.strip()
        except subprocess.TimeoutExpired:
            code, err = "hang", "over 60 s"
        bad = code not in (0, 1, 2) or any(f in err for f in FAILURES) or code == "hang"
        kind = "FAIL" if bad else f"exit {code}"
        tally[kind] = tally.get(kind, 0) + 1
        if bad or code == 1:
            print(f"{kind}: {' '.join(cmd[1:])}\n    {err.splitlines()[-1] if err else ''}", flush=True)
    print("tally:", tally)
    return 1 if tally.get("FAIL") else 0


if __name__ == "__main__":
    sys.exit(main())
