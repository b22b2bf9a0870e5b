#!/usr/bin/env python3
"""The PyTorch peers of mcsweep's DQN and A2C training steps, on one thread.

The same networks, batch and optimiser as tests/bench/trainer_bench.cc's BM_DqnTrainStep and
BM_A2cTrainStep (the paper's shapes), written as a PyTorch user would: DQN 2-24-48-3 (ReLU), a
batch of 120 transitions sampled from a 20,000-transition replay memory, targets from the same
network, MSE, Adam; A2C an actor 2-40-40-2 and a critic 2-400-400-1 (ELU), one environment step
and one update of each (Adam) per step, the one-step TD error as the advantage. Written for speed
as a careful PyTorch user would: Adam with foreach=True, the Gaussian's log density by hand (no
torch.distributions object a step). Prints one JSON
object: steps per second of each, measured for about `--seconds` each after a warm-up.

Installs nothing: without PyTorch (Debian's python3-torch) it says so and exits 77.
"""
import argparse
import json
import math
import sys
import time

try:
    import torch
    from torch import nn
except ImportError:
    print("torch_peers: PyTorch is not installed (apt-get install python3-torch)", file=sys.stderr)
    sys.exit(77)


def rate(step, seconds):
    """Steps per second of `step`, called repeatedly for about `seconds` after a warm-up."""
    for _ in range(50):
        step()
    n, start = 0, time.perf_counter()
    while True:
        for _ in range(20):
            step()
        n += 20
        elapsed = time.perf_counter() - start
        if elapsed >= seconds:
            return n / elapsed


def dqn_step_fn():
    torch.manual_seed(1)
    net = nn.Sequential(nn.Linear(2, 24), nn.ReLU(), nn.Linear(24, 48), nn.ReLU(), nn.Linear(48, 3))
    opt = torch.optim.Adam(net.parameters(), lr=1e-3, foreach=True)
    size, batch, gamma = 20000, 120, 0.99
    s = torch.stack([torch.empty(size).uniform_(-1.2, 0.6), torch.empty(size).uniform_(-0.07, 0.07)], 1)
    s2 = s + torch.tensor([0.01, 0.0])
    a = torch.randint(0, 3, (size, 1))
    r = torch.full((size,), -1.0)
    done = torch.zeros(size)

    def step():
        i = torch.randint(0, size, (batch,))
        with torch.no_grad():
            target = r[i] + gamma * (1 - done[i]) * net(s2[i]).max(1).values
        q = net(s[i]).gather(1, a[i]).squeeze(1)
        loss = nn.functional.mse_loss(q, target)
        opt.zero_grad()
        loss.backward()
        opt.step()

    return step


class Car:
    """MountainCarContinuous-v0's step, as Gymnasium writes it."""

    def __init__(self):
        self.position, self.velocity = -0.5, 0.0

    def step(self, action):
        force = min(max(action, -1.0), 1.0)
        self.velocity += force * 0.0015 - 0.0025 * math.cos(3 * self.position)
        self.velocity = min(max(self.velocity, -0.07), 0.07)
        self.position += self.velocity
        self.position = min(max(self.position, -1.2), 0.6)
        if self.position == -1.2 and self.velocity < 0:
            self.velocity = 0.0
        done = self.position >= 0.45 and self.velocity >= 0
        reward = (100.0 if done else 0.0) - 0.1 * action * action
        if done:
            self.position, self.velocity = -0.5, 0.0
        return reward, done


def a2c_step_fn():
    torch.manual_seed(1)
    actor = nn.Sequential(nn.Linear(2, 40), nn.ELU(), nn.Linear(40, 40), nn.ELU(), nn.Linear(40, 2))
    critic = nn.Sequential(nn.Linear(2, 400), nn.ELU(), nn.Linear(400, 400), nn.ELU(), nn.Linear(400, 1))
    actor_opt = torch.optim.Adam(actor.parameters(), lr=1e-4, foreach=True)
    critic_opt = torch.optim.Adam(critic.parameters(), lr=5e-3, foreach=True)
    car, gamma = Car(), 0.99

    def step():
        s = torch.tensor([[car.position, car.velocity]])
        head = actor(s)
        mean, std = head[0, 0], nn.functional.softplus(head[0, 1]) + 0.001
        with torch.no_grad():
            action = mean + std * torch.randn(())
        reward, done = car.step(float(action))
        s2 = torch.tensor([[car.position, car.velocity]])
        values = critic(torch.cat([s, s2]))
        target = reward + (0.0 if done else gamma) * values[1, 0].detach()
        delta = target - values[0, 0]
        critic_opt.zero_grad()
        (delta * delta).backward()
        critic_opt.step()
        actor_opt.zero_grad()
        # The Gaussian's log density at the action, its constant left out.
        log_prob = -((action - mean) ** 2) / (2 * std * std) - torch.log(std)
        (-log_prob * delta.detach()).backward()
        actor_opt.step()

    return step


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seconds", type=float, default=2.0)
    args = parser.parse_args()
    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    out = {
        "torch": torch.__version__,
        "dqn_steps_per_second": rate(dqn_step_fn(), args.seconds),
        "a2c_steps_per_second": rate(a2c_step_fn(), args.seconds),
    }
    print(json.dumps(out))


if __name__ == "__main__":
    main()
