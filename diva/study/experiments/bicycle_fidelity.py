"""Is the passive MuJoCo bicycle self-stable where the Whipple benchmark bicycle is? One
stored row per speed: the rider held at the centre, no noise, no steering torque, the
drive servo holding the speed, from a 0.01 rad tilt."""

from __future__ import annotations

import numpy as np

from diva.study.experiments.base import Context, Experiment, Protocol, stored_parts
from diva.study.runs.jobs import StoredJob

SWEEP = "bicycle-fidelity"
PAGE = "bicycle_fidelity.md"
SPEEDS = (1.0, 2.0, 2.78, 3.5, 4.0, 4.2, 4.5, 4.8, 5.0, 6.0, 7.0, 8.0, 10.0, 12.0)  # m/s


def passive_run(speed: float, seconds: float, seed: int = 0) -> dict:
    """The passive bicycle at `speed` for up to `seconds`: how it ends (the page's
    outcome), its time, its peak and last absolute tilt and the tilt's sign changes."""
    from diva import tasks

    del seed  # no noise: nothing is drawn
    env = tasks.load("bicycle", "balance", {"noise": 0.0, "speed": speed,
                                            "initial_state": [0.0, 0.01, 0.0, 0.0],
                                            "time_limit": seconds + 0.005})
    nothing = env.task.actions["nothing"]
    time_step = env.reset()
    tilts = [env.physics.tilt()]
    while not time_step.last():
        time_step = env.step(nothing)
        tilts.append(env.physics.tilt())
    tilts = np.array(tilts)
    crossings = int(np.sum(np.diff(np.sign(tilts)) != 0))
    peak, last = float(np.max(np.abs(tilts))), float(abs(tilts[-1]))
    weave = crossings >= 4
    if env.task.fallen(env.physics):
        outcome = "falls (weave)" if crossings >= 2 else "falls"
    elif last < 1e-3:
        outcome = "self-stable (damped weave)" if weave else "self-stable"
    elif last > 0.01:
        outcome = "growing weave" if weave else "slow capsize"
    else:
        outcome = "stays up, decaying"
    return {"steps": len(tilts) - 1, "success": outcome.startswith("self-stable"),
            "outcome": outcome, "time_s": (len(tilts) - 1) * 0.01, "peak_tilt": peak,
            "last_tilt": last, "crossings": crossings}


def jobs(protocol: Protocol) -> list[StoredJob]:
    """One run per speed, `protocol.fidelity_seconds` long."""
    return [StoredJob("bicycle/passive", f"{__name__}:passive_run",
                      (("speed", speed), ("seconds", protocol.fidelity_seconds)))
            for speed in SPEEDS]


def render(context: Context) -> str:
    """The page from the stored rows."""
    protocol = context.protocol
    rows = context.rows(jobs(protocol), SWEEP)
    lines = [f"| {speed:g} | {m['outcome']} | {m['time_s']:.2f} | {m['peak_tilt']:.3g} | "
             f"{m['last_tilt']:.3g} | {m['crossings']} |\n"
             for speed, m in zip(SPEEDS, (row["metrics"] for row in rows), strict=True)]
    return (
        "# Bicycle: fidelity\n\n"
        + context.made_by("bicycle-fidelity") + ", one stored row per speed.\n\n"
        "The passive MuJoCo bicycle: rider held at the centre, no noise, no steering "
        "torque, the drive servo holding the speed; start tilt 0.01 rad, up to "
        f"{protocol.fidelity_seconds:g} s. The Whipple benchmark bicycle (Meijaard et al. "
        "2007) is self-stable between its weave speed ~4.3 m/s and capsize speed ~6.0 m/s; "
        "this model's geometry is the benchmark's, its masses Randløv's, so its band can "
        "differ.\n\n| speed m/s | outcome | time s | max abs tilt (rad) | abs tilt at the "
        "end (rad) | tilt sign changes |\n|---|---|---|---|---|---|\n" + "".join(lines))


_parts = stored_parts("bicycle fidelity", "bicycle fidelity page", SWEEP, jobs,
                      lambda context: {PAGE: render(context)})
EXPERIMENT = Experiment(
    "bicycle-fidelity", "bicycle", "Is the passive MuJoCo bicycle self-stable where the "
    "Whipple bicycle is?", (PAGE,), _parts, jobs)
