"""The MuJoCo bicycle beside Randløv's equations: steering response, falls, contact quality.

    python benchmarks/bicycle_model.py > docs/bicycle_model.md
"""

import sys

import mujoco
import numpy as np
from page import header  # benchmarks/: the import path

import diva
from diva import tasks
from diva.tasks.randlov import RandlovBicycle


def steering_response(steps=(1, 2, 5, 10)):
    """(θ, ω) after n steps of T = +2 N m from upright, noise off, both models."""
    env = tasks.load("bicycle", "balance", {"noise": 0.0})
    env.reset()
    _, controls = diva.action_table(env)
    rows, done = [], 0
    bike = RandlovBicycle(noise=0.0)
    for n in steps:
        for _ in range(n - done):
            env.step(controls[1])
            bike.step(1)
        done = n
        state = env.task.state_vector(env.physics)
        rows.append((n, state[0], state[1], bike.state[0], bike.state[1]))
    return rows


def median_fall(policy_name, seeds=50):
    """Median steps to the fall from upright under uniform random control or `nothing`."""
    mujoco_steps, randlov_steps = [], []
    for seed in range(seeds):
        rng = np.random.default_rng(seed)
        env = tasks.load("bicycle", "balance", {"random": seed})

        def choose(ts, rng=rng):
            return int(rng.integers(5)) if policy_name == "random" else 0

        (episode,) = diva.evaluate(env, choose, episodes=1, seed=seed)
        mujoco_steps.append(episode["steps"])
        bike, rng = RandlovBicycle(seed=seed), np.random.default_rng(seed)
        steps = 0
        while steps < 30000 and not bike.fallen():
            bike.act(int(rng.integers(5)) if policy_name == "random" else 0)
            steps += 1
        randlov_steps.append(steps)
    return float(np.median(mujoco_steps)), float(np.median(randlov_steps))


def contact_quality(seconds=300.0):
    """Penetration and contact slip over `seconds` held upright by a steering PD loop."""
    env = tasks.load("bicycle", "balance", {"random": 0, "time_limit": seconds + 1})
    env.reset()
    physics = env.physics
    model, data = physics.model.ptr, physics.data.ptr
    drive = env.task.actions["nothing"][2]
    jacp, jacr = np.zeros((3, model.nv)), np.zeros((3, model.nv))
    tyres = {model.geom("rear_tyre").id, model.geom("front_tyre").id}
    depth, slip, lost, steps = [], [], 0, round(seconds / 0.01)
    for _ in range(steps):
        theta, omega, dtheta, domega = env.task.state_vector(physics)
        torque = np.clip(20.0 * (2.0 * omega + 0.5 * domega - theta) - dtheta, -2.0, 2.0)
        env.step(np.array([torque, 0.0, drive]))
        mujoco.mj_forward(model, data)  # contacts and Jacobians of the current state
        found = 0
        for i in range(data.ncon):
            contact = data.contact[i]
            geom = contact.geom1 if contact.geom1 in tyres else contact.geom2
            if geom not in tyres:
                continue
            found += 1
            depth.append(max(0.0, -contact.dist))
            mujoco.mj_jac(model, data, jacp, jacr, contact.pos, model.geom_bodyid[geom])
            velocity = jacp @ data.qvel
            slip.append(float(np.hypot(velocity[0], velocity[1])))
        lost += found < 2
    return (np.max(depth), np.mean(depth), np.max(slip), np.mean(slip), lost, steps,
            env.task.fallen(physics))


def main():
    out = sys.stdout.write
    out(header("The MuJoCo bicycle beside Randløv's equations", "docs/bicycle_model.md",
               "Model `models/bicycle.xml`, task `diva.tasks.bicycle`; reference "
               "`diva.tasks.randlov`."))
    out("## Steering response: T = +2 N m held from upright at 10 km/h (noise off)\n\n")
    out("| steps | MuJoCo θ (rad) | MuJoCo ω (rad) | Randløv θ (rad) | Randløv ω (rad) |\n"
        "|---|---|---|---|---|\n")
    for n, th, om, rth, rom in steering_response():
        out(f"| {n} | {th:.5f} | {om:.6f} | {rth:.5f} | {rom:.6f} |\n")
    out("\n## Median steps to the fall from upright, 50 seeds (noise on d)\n\n"
        "| control | MuJoCo | Randløv |\n|---|---|---|\n")
    for name in ("random", "nothing"):
        mj, rl = median_fall(name)
        out(f"| {'uniformly random (5 actions)' if name == 'random' else '`nothing`'} | "
            f"{mj:g} | {rl:g} |\n")
    out("\nAn earlier trial (other seeds) measured 89.5 and 169 on Randløv's equations; the paper "
        "says \"about 200\" for its model.\n")
    dmax, dmean, smax, smean, lost, steps, fell = contact_quality()
    out("\n## Contact over 300 s (30,000 steps) held upright by a steering PD loop\n\n")
    out(f"| max penetration | mean penetration | max contact slip | mean contact slip | "
        f"steps with < 2 tyre contacts | fell |\n|---|---|---|---|---|---|\n"
        f"| {1000 * dmax:.3f} mm | {1000 * dmean:.3f} mm | {1000 * smax:.2f} mm/s | "
        f"{1000 * smean:.2f} mm/s | {lost} of {steps} | {fell} |\n")


if __name__ == "__main__":
    main()
