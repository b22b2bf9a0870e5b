#!/usr/bin/env python3
"""A trainer of one's own, swept by mcsweep: REINFORCE with a linear softmax policy on
CartPole-v1, in Python with numpy. Nothing of mcsweep's C++ is used: the worker starts this
program once per job and talks to it through its stdin and stdout (docs/programs.md), with the
mcsweep.trainer helper doing the reading and writing.

The environment is written out here with Gymnasium's rules and limits (gymnasium/envs/
classic_control/cartpole.py): the same physics (Euler steps of 0.02 s), a pole that falls past
12 degrees or a cart past 2.4 ends the episode, +1 for every step, cut at 500 steps; a start
state drawn uniformly in [-0.05, 0.05]^4. CartPole-v1 counts as solved at a mean of 475.

Run it by hand to see the protocol:
    echo '{"version": 1, "job_id": 1, "sweep_id": 1, "seed": 0, "episodes": 3,
           "params": {"lr": 0.01, "gamma": 0.99}, "resume": null, "checkpoint_dir": "."}' |
      PYTHONPATH=client/python python3 deploy/examples/cartpole/cartpole.py

Deterministic: every draw comes from one numpy Generator seeded with the job's seed, and its
state is in every checkpoint, so a job resumed from one goes on exactly as it would have.
"""
import json
import math
import os
import sys

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", "..", "..",
                                "client", "python"))
from mcsweep import trainer  # noqa: E402

GRAVITY, MASS_CART, MASS_POLE, HALF_LENGTH = 9.8, 1.0, 0.1, 0.5
TOTAL_MASS = MASS_CART + MASS_POLE
POLE_MASS_LENGTH = MASS_POLE * HALF_LENGTH
FORCE, TAU = 10.0, 0.02
THETA_LIMIT, X_LIMIT = 12 * 2 * math.pi / 360, 2.4
MAX_STEPS = 500


def step(state, action):
    """One Euler step of Gymnasium's CartPole; returns the next state and whether it ended."""
    x, x_dot, theta, theta_dot = state
    force = FORCE if action == 1 else -FORCE
    cos, sin = math.cos(theta), math.sin(theta)
    temp = (force + POLE_MASS_LENGTH * theta_dot * theta_dot * sin) / TOTAL_MASS
    theta_acc = (GRAVITY * sin - cos * temp) / (
        HALF_LENGTH * (4.0 / 3.0 - MASS_POLE * cos * cos / TOTAL_MASS))
    x_acc = temp - POLE_MASS_LENGTH * theta_acc * cos / TOTAL_MASS
    x, x_dot = x + TAU * x_dot, x_dot + TAU * x_acc
    theta, theta_dot = theta + TAU * theta_dot, theta_dot + TAU * theta_acc
    ended = x < -X_LIMIT or x > X_LIMIT or theta < -THETA_LIMIT or theta > THETA_LIMIT
    return (x, x_dot, theta, theta_dot), ended


def episode(weights, rng):
    """Plays one episode with the policy; returns its states, actions and the steps."""
    state = tuple(rng.uniform(-0.05, 0.05, 4))
    w = (weights[:, 1] - weights[:, 0]).tolist()  # logit of action 1 over action 0
    states, actions = [], []
    for _ in range(MAX_STEPS):
        features = state + (1.0,)
        z = sum(a * b for a, b in zip(w, features))
        p1 = 1.0 / (1.0 + math.exp(-z)) if z > -500 else 0.0
        action = 1 if rng.random() < p1 else 0
        states.append(features)
        actions.append(action)
        state, ended = step(state, action)
        if ended:
            break
    return np.array(states), np.array(actions), len(actions)


def update(weights, states, actions, lr, gamma):
    """REINFORCE with normalised returns: one gradient step; returns the policy's entropy."""
    steps = len(actions)
    returns = np.empty(steps)
    g = 0.0
    for t in range(steps - 1, -1, -1):
        g = 1.0 + gamma * g
        returns[t] = g
    if steps > 1:
        returns = (returns - returns.mean()) / (returns.std() + 1e-8)
    logits = states @ weights
    logits -= logits.max(axis=1, keepdims=True)
    probs = np.exp(logits)
    probs /= probs.sum(axis=1, keepdims=True)
    chosen = np.zeros_like(probs)
    chosen[np.arange(steps), actions] = 1.0
    gradient = states.T @ ((chosen - probs) * returns[:, None])
    weights += lr * gradient
    entropy = float(-(probs * np.log(probs + 1e-12)).sum(axis=1).mean())
    return entropy, float(np.linalg.norm(gradient) / steps)


def save(path, weights, rng, next_episode):
    with open(path + ".tmp", "w") as f:
        json.dump({"weights": weights.tolist(), "rng": rng.bit_generator.state,
                   "next": next_episode}, f)
    os.replace(path + ".tmp", path)  # complete before it is announced


def main():
    job = trainer.job()
    lr = float(job.params.get("lr", 0.01))
    gamma = float(job.params.get("gamma", 0.99))
    rng = np.random.Generator(np.random.PCG64(job.seed))
    weights = np.zeros((5, 2))
    first = 0
    if job.resume:
        with open(job.resume) as f:
            saved = json.load(f)
        weights = np.array(saved["weights"])
        rng.bit_generator.state = saved["rng"]
        first = saved["next"]
    last = first - 1  # the last episode run
    for i in range(first, job.episodes):
        last = i
        states, actions, steps = episode(weights, rng)
        entropy, grad_norm = update(weights, states, actions, lr, gamma)
        trainer.report(i, float(steps), steps, entropy=entropy, grad_norm=grad_norm)
        if trainer.checkpoint_due(i):
            path = os.path.join(job.checkpoint_dir, "checkpoint-%d.json" % i)
            save(path, weights, rng, i + 1)
            trainer.saved(path, i)
        if trainer.stop_here(i):
            break
    # The trained policy, what the sweep keeps of the job (mcsweep export-model JOB --out F):
    # its weights as numpy's .npy, the action argmax over [state, 1] @ weights.
    with open("policy.npy.tmp", "wb") as f:
        np.save(f, weights)
    os.replace("policy.npy.tmp", "policy.npy")
    trainer.artifact("policy.npy", last)


if __name__ == "__main__":
    main()
