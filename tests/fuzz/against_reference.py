#!/usr/bin/env python3
"""Random overrides of the drive-cycle scenes, each ride against its own tight reference.

    python3 tests/fuzz/against_reference.py [--runs 100] [--seed 1] [--bin target/release/clutchsim]

Each draw overrides one to three of the vehicle's, the rider's and the clutch's keys (the ranges
of tests/fuzz/overrides.py, none of the solver's) and runs the ride twice: at the scene's own
tolerances, and as the reference, Verner's 9(8) pair at a relative tolerance of 1e-12. It
reports the rides whose events differ from the reference's (a different list of kinds: an
event pair lost or gained), counts apart those that say their events may not be reproducible
(`reversals_at_release_s`: the slip reversed at the shoes' release speed), and, over the rides with the same list, the worst event time and the
worst energy residual (of the largest energy flow). docs/physics.md (Dips inside a step) quotes it.
Not part of CI (minutes on 2 cores).
"""
import argparse
import json
import random
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from overrides import ANY, CYCLE_KEYS, REPO, VEHICLE_KEYS, draw  # noqa: E402

SCENES = sorted((REPO / "scenes").glob("wmtc*.toml"))
KEYS = [k for k in ANY if not k[0].startswith("sim.")] + VEHICLE_KEYS + CYCLE_KEYS
REFERENCE = ["--set", 'sim.method="vern9"', "--set", "sim.relative_tolerance=1e-12"]


def ride(binary, scene, sets, out):
    """The ride's summary, or None with the reason where it does not run to its end."""
    cmd = [binary, "run", str(scene), "-q", *sets, "--summary-json", str(out)]
    try:
        p = subprocess.run(cmd, capture_output=True, text=True, timeout=300)
    except subprocess.TimeoutExpired:
        return None, "over 300 s"
    if p.returncode != 0:
        return None, (p.stderr.strip().splitlines() or ["exit %d" % p.returncode])[-1]
    return json.loads(out.read_text()), None


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--runs", type=int, default=100)
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--bin", default=str(REPO / "target/release/clutchsim"))
    args = ap.parse_args()
    rng = random.Random(args.seed)
    compared, differ, refused, unresolved = 0, [], 0, []
    worst_dt, worst_energy = (0.0, None), (0.0, None)
    with tempfile.TemporaryDirectory() as tmp:
        a_json, r_json = Path(tmp) / "a.json", Path(tmp) / "r.json"
        for _ in range(args.runs):
            scene = rng.choice(SCENES)
            sets = []
            for key, low, high, how in rng.sample(KEYS, rng.randint(1, 3)):
                v = draw(rng, low, high, how)
                sets += ["--set", f"{key}={v!r}" if how != "choice" else f'{key}="{v}"']
            label = f"{scene.name} {' '.join(sets)}"
            a, why = ride(args.bin, scene, sets, a_json)
            if a is None:
                refused += 1
                continue
            r, why = ride(args.bin, scene, sets + REFERENCE, r_json)
            if r is None:
                print(f"reference failed where the ride ran: {label}\n    {why}", flush=True)
                differ.append(label)
                continue
            # A ride that says its events may not be reproducible (the slip reversed at the
            # shoes' release speed) is counted apart, with its own times: not as a difference.
            said = a.get("reversals_at_release_s") or r.get("reversals_at_release_s")
            if said:
                unresolved.append(label)
                print(f"said unresolved (reversals at {said[0]:.3f} s): {label}", flush=True)
                continue
            compared += 1
            kinds = [e["kind"] for e in a["events"]], [e["kind"] for e in r["events"]]
            if kinds[0] != kinds[1]:
                differ.append(label)
                print(
                    f"events differ ({len(kinds[0])} against the reference's {len(kinds[1])}): "
                    f"{label}",
                    flush=True,
                )
                continue
            dt = max(
                (abs(x["t_s"] - y["t_s"]) for x, y in zip(a["events"], r["events"])), default=0.0
            )
            # Of the largest flow: a ride rolled back down a grade has a negative input work.
            e = a["energy_j"]
            flow = max(abs(e[k]) for k in ("input", "load", "brake", "clutch_heat"))
            energy = abs(e["residual"]) / max(flow, 1e-30)
            worst_dt = max(worst_dt, (dt, label), key=lambda w: w[0])
            worst_energy = max(worst_energy, (energy, label), key=lambda w: w[0])
    print(f"{compared} rides compared with their references ({refused} refused by the model or the ranges)")
    print(f"{len(unresolved)} more that say their events after a time may not be reproducible (not compared)")
    print(f"{len(differ)} with events that differ from the reference's")
    print(f"worst event time: {worst_dt[0]:.2e} s ({worst_dt[1]})")
    print(f"worst energy residual: {worst_energy[0]:.1e} of the largest flow ({worst_energy[1]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
