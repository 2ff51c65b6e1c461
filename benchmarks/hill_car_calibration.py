"""Calibration of the hill-car model: track fit, energy drift, friction, engine power.

    python benchmarks/hill_car_calibration.py > docs/hill_car_calibration.md

Prints a markdown report; every number in docs/hill_car_calibration.md comes from it.
"""

import math
import sys

import numpy as np
from page import header  # benchmarks/: the import path

import diva
from diva import tasks

VALLEY = -math.pi / 6  # the quartic's minimum, pinned by the fit
P = np.polynomial.polynomial


def env_at(friction, initial_state=None, time_limit=30.0):
    return tasks.load("hill_car", "reach_top",
                      {"friction": friction, "initial_state": initial_state,
                       "time_limit": time_limit})


def track_fit(env):
    coef = env.physics.track_coefficients()
    x = np.linspace(-1.2, 0.6, 2001)
    target = 0.1 * np.sin(3 * x)
    err = P.polyval(x, coef) - target
    return np.sqrt(np.mean(err**2)) / 0.1, np.abs(err).max() / 0.1


def energy_drift(start, steps=1000):
    """Max |E - E0| over `steps` neutral control steps at zero friction, relative to the
    energy above the valley floor, and the max track-constraint error."""
    env = env_at(0.0, (start, 0.0))
    env.reset()
    physics = env.physics
    sim = diva.MuJoCoSimulator.from_env(env)
    e_floor = physics.mass() * 9.81 * physics.track_height(VALLEY)
    e0 = physics.mechanical_energy()
    drift, constraint = 0.0, 0.0
    for _ in range(steps):
        sim.step(1)  # neutral
        drift = max(drift, abs(physics.mechanical_energy() - e0))
        constraint = max(constraint, physics.constraint_error())
    return drift / (e0 - e_floor), constraint


def friction_loss(friction):
    """Measured fraction of the along-track speed lost in one control step, gravity off."""
    env = env_at(friction, (VALLEY, 1.0))
    env.reset()
    physics = env.physics
    physics.model.opt.gravity[:] = 0.0
    sim = diva.MuJoCoSimulator.from_env(env)
    speed0 = np.linalg.norm(physics.data.qvel)
    sim.step(1)
    return 1.0 - np.linalg.norm(physics.data.qvel) / speed0


def pumping(env, time_step=None):
    """Energy pumping: forward while moving forward, else backward."""
    del time_step
    return 2 if env.physics.track_speed() > 0 else 0


def pump_steps(friction, gear=None, limit=1000):
    env = env_at(friction, (VALLEY, 0.0), time_limit=limit * 0.03)
    if gear is not None:
        env.physics.model.actuator_gear[0, 0] = gear
    (episode,) = diva.evaluate(env, lambda ts: pumping(env, ts), episodes=1)
    return episode["steps"] if episode["success"] else None


def forward_only(friction=0.0, gear=None):
    """Max position reached with constant forward from rest at the valley floor."""
    env = env_at(friction, (VALLEY, 0.0))
    if gear is not None:
        env.physics.model.actuator_gear[0, 0] = gear
    env.reset()
    sim = diva.MuJoCoSimulator.from_env(env)
    best = -np.inf
    for _ in range(1000):
        sim.step(2)
        best = max(best, env.physics.track_position())
        if best >= 0.5:
            break
    return best


def direct_climb_force():
    """Smallest engine force (N) that climbs straight from the floor at zero friction."""
    lo, hi = 1.0, 4.0
    for _ in range(30):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if forward_only(0.0, mid) >= 0.5 else (mid, hi)
    return hi


def main():
    env = env_at(0.0)
    gear = float(env.physics.model.actuator_gear[0, 0])
    out = sys.stdout.write
    out(header("Hill-car calibration", "docs/hill_car_calibration.md",
               "Model: `models/hill_car.xml`; control step 0.03 s = 15 physics steps of "
               "2 ms, implicitfast."))
    rms, worst = track_fit(env)
    out("## Track\n\n")
    out(f"Quartic fit to 0.1 sin(3x) m on [-1.2, 0.6] m: RMS error {100 * rms:.1f} % of the "
        f"amplitude, max {100 * worst:.1f} %.\n\n")

    out("## Energy at zero friction, neutral action, 1,000 control steps (30 s)\n\n")
    out("Relative drift = max |E(t) - E(0)| / (E(0) - E(valley floor)). Starts at rest, "
        "chosen so the car never reaches the wall at x = -1.2 (an inelastic joint limit).\n\n")
    out("| start x (m) | max relative drift | max constraint error \\|z - p(x)\\| |\n")
    out("|---|---|---|\n")
    for start in (-1.1, -0.9, -0.3, 0.0):
        drift, constraint = energy_drift(start)
        out(f"| {start} | {100 * drift:.3f} % | {1000 * constraint:.4f} mm |\n")

    out("\n## Friction: speed lost per control step (gravity off, 1 m/s at the floor)\n\n")
    out("| friction f | measured loss |\n|---|---|\n")
    for friction in (0.005, 0.01, 0.02, 0.05):
        out(f"| {friction} | {friction_loss(friction):.5f} |\n")

    out(f"\n## Engine ({gear:g} N): energy pumping from rest at the valley floor\n\n")
    out("Controller: `forward` while dx/dt > 0, else `backward`; limit 1,000 control steps.\n\n")
    out("| friction | steps to the goal |\n|---|---|\n")
    for friction in (0.0, 0.005, 0.01, 0.015, 0.02, 0.025, 0.03):
        steps = pump_steps(friction)
        out(f"| {friction} | {'fails' if steps is None else steps} |\n")

    out("\n## Climbing straight up (constant `forward` from rest at the floor, friction 0)\n\n")
    out(f"Highest position reached at {gear:g} N: x = {forward_only():.3f} m (goal 0.5 m), so "
        "every way up needs at least one swing back. Smallest force that climbs straight: "
        f"{direct_climb_force():.3f} N.\n\n")

    out("## Engine-force window\n\n")
    out("Pumping success for friction <= 0.02 and failure at 0.03, scanned over the force:\n\n")
    out("| force (N) | f = 0 | f = 0.02 | f = 0.025 | f = 0.03 |\n|---|---|---|---|---|\n")
    for force in (1.1, 1.15, 1.2, 1.25, 1.3, 1.4, 1.5, 1.6):
        cells = [pump_steps(f, gear=force) for f in (0.0, 0.02, 0.025, 0.03)]
        out(f"| {force} | " + " | ".join("fails" if c is None else str(c) for c in cells) + " |\n")


if __name__ == "__main__":
    main()
