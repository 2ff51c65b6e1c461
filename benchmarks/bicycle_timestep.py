"""Fidelity and speed of larger physics timesteps on the MuJoCo bicycle (today: 2 ms).

    python benchmarks/bicycle_timestep.py [--timesteps 0.002,0.005,0.01] [--seconds 300] \
        > docs/bicycle_timestep.md

One utility (the MuJoCo default variant's, run seed 0, learned at 2 ms) plans at every
timestep, so only the physics differs. Per timestep:
- the look-ahead's leaves: from 200 states of the 2 ms episode, each action held 5
  control steps, against the 2 ms leaves (tilt and handlebar error, and how often the
  greedy action differs);
- the same action sequence: the 2 ms episode's first 3 s of actions (and its noise, same
  seed) replayed open loop, tilt and handlebar apart from the 2 ms trajectory;
- a closed-loop episode of `--seconds` (seed 0): balanced or not, the deepest tyre
  penetration, the largest sideways slip of the rear contact.
The speed of each timestep is measured by `benchmarks/lookahead.py --task bicycle --timestep`
(docs/PERFORMANCE.md).
"""

import argparse
import math
import time

import mujoco
import numpy as np
from page import header  # benchmarks/: the import path

import diva
from diva import tasks
from diva.study.bicycle import MAX_STEPS, default_variant, learn

_SPEC = mujoco.mjtState.mjSTATE_INTEGRATION


def env_at(timestep: float, seconds: float, seed: int = 0):
    return tasks.load("bicycle", "balance", {"random": seed, "timestep": timestep,
                                             "time_limit": seconds + 0.005})


def slip(physics) -> float:
    """Sideways speed of the frame's origin (the rear contact point) along the ground."""
    w, x, y, z = physics.data.qpos[3:7]
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    vx, vy = physics.data.qvel[0], physics.data.qvel[1]
    return abs(-math.sin(yaw) * vx + math.cos(yaw) * vy)


def episode(env, utility, config):
    """A closed-loop episode: states, actions, full states, worst penetration and slip."""
    policy = diva.GreedyPolicy(env, utility, depth=config.depth, hold=config.hold)
    _, controls = diva.action_table(env)
    sim = policy.simulator
    time_step = env.reset()
    states, actions, full = [diva.state_vector(env)], [], []
    penetration = worst_slip = 0.0
    start = time.perf_counter()
    while not time_step.last():
        buffer = sim.new_buffer()
        sim.save(buffer)
        full.append(buffer)
        action = policy(time_step)
        time_step = env.step(controls[action])
        actions.append(action)
        states.append(diva.state_vector(env))
        penetration = max(penetration, env.physics.contact_penetration())
        worst_slip = max(worst_slip, slip(env.physics))
    return {"states": np.array(states), "actions": actions, "full": full,
            "wall_s": time.perf_counter() - start, "penetration": penetration,
            "slip": worst_slip, "balanced": env.task.success(env.physics)}


def leaves(env, utility, config, full_states):
    """Leaf state vectors and greedy actions from each saved full state."""
    sim = diva.MuJoCoSimulator.from_env(env)
    lookahead = diva.LookAhead(sim, utility, depth=config.depth, hold=config.hold)
    out, best = [], []
    for buffer in full_states:
        mujoco.mj_setState(env.physics.model.ptr, env.physics.data.ptr, buffer, _SPEC)
        out.append(lookahead.leaf_states().copy())
        best.append(lookahead.best_action())
    return np.array(out), np.array(best)


def replay(env, actions):
    _, controls = diva.action_table(env)
    env.reset()
    states = [diva.state_vector(env)]
    for action in actions:
        time_step = env.step(controls[action])
        states.append(diva.state_vector(env))
        if time_step.last():
            break
    return np.array(states)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--timesteps", default="0.002,0.005,0.01")
    parser.add_argument("--seconds", type=float, default=300.0)
    args = parser.parse_args()
    timesteps = [float(t) for t in args.timesteps.split(",")]
    config = default_variant("mujoco", steps=MAX_STEPS)
    utility = learn(config, 0).utility
    reference = episode(env_at(0.002, args.seconds), utility, config)
    picks = np.linspace(0, len(reference["full"]) - 1, 200).astype(int)
    chosen = [reference["full"][i] for i in picks]
    ref_leaves, ref_best = leaves(env_at(0.002, args.seconds), utility, config, chosen)
    replay_steps = min(300, len(reference["actions"]))
    ref_replay = replay(env_at(0.002, args.seconds), reference["actions"][:replay_steps])

    rows = []
    for dt in timesteps:
        run = reference if dt == 0.002 else episode(env_at(dt, args.seconds), utility, config)
        leaf, best = leaves(env_at(dt, args.seconds), utility, config, chosen)
        error = np.abs(leaf - ref_leaves)
        same = replay(env_at(dt, args.seconds), reference["actions"][:replay_steps])
        n = min(len(same), len(ref_replay))
        apart = np.abs(same[:n] - ref_replay[:n])
        one_s = min(100, n - 1)
        rows.append(
            f"| {dt * 1000:g} ms | {round(0.01 / dt)} | {error[..., 1].max():.2e} | "
            f"{error[..., 0].max():.2e} | {np.mean(best != ref_best):.1%} | "
            f"{apart[one_s, 1]:.2e} / {apart[n - 1, 1]:.2e} | "
            f"{apart[one_s, 0]:.2e} / {apart[n - 1, 0]:.2e} | "
            f"{'yes' if run['balanced'] else 'no'} ({len(run['actions']):,} steps) | "
            f"{run['penetration'] * 1000:.2f} | {run['slip'] * 1000:.1f} |\n")
    print(header("Bicycle: larger physics timesteps", "docs/bicycle_timestep.md")
          + "One utility (the MuJoCo default variant's, run "
          "seed 0, learned at 2 ms) plans at every timestep; the model's timestep is "
          "2 ms. Leaves: from 200 states of the 2 ms episode, every action held 5 control "
          "steps (the default look-ahead), the largest error against the 2 ms leaves and "
          "the share of decisions whose greedy action differs. Replay: the 2 ms episode's "
          f"first {replay_steps / 100:g} s of actions, open loop with the same noise, apart "
          "from the 2 ms trajectory after 1 s / at the end (the upright bicycle is unstable "
          "open loop, so any difference grows). Episode: closed loop for "
          f"{args.seconds:g} s from upright (seed 0): deepest tyre penetration and largest "
          "sideways slip of the rear contact over the episode. Speed at each timestep: "
          "`docs/PERFORMANCE.md`.\n")
    print("| timestep | physics steps per control step | leaf tilt error (rad) | "
          "leaf handlebar error (rad) | greedy action differs | replay tilt apart (rad) | "
          "replay handlebar apart (rad) | balanced | penetration (mm) | slip (mm/s) |\n"
          "|---|---|---|---|---|---|---|---|---|---|")
    print("".join(rows), end="")


if __name__ == "__main__":
    main()
