#!/usr/bin/python3
"""Optuna 3.1's samplers on ZDT1, ZDT2 and ZDT3 (10 variables in [0, 1], both objectives
minimised), the peer of mcsweep_search_quality: the hypervolume below (1.1, 11) of the front
each finds within the same budget, for each of the seeds given. Prints one line per run:
FUNCTION SAMPLER SEED HYPERVOLUME.

usage: /usr/bin/python3 tests/bench/optuna_zdt.py [TRIALS=200] [SEEDS=10]
"""
import math
import sys

import optuna

optuna.logging.set_verbosity(optuna.logging.WARNING)
N = 10


def zdt(name, x):
    f1 = x[0]
    g = 1 + 9 * sum(x[1:]) / (len(x) - 1)
    if name == "zdt1":
        return f1, g * (1 - math.sqrt(f1 / g))
    if name == "zdt2":
        return f1, g * (1 - (f1 / g) ** 2)
    return f1, g * (1 - math.sqrt(f1 / g) - f1 / g * math.sin(10 * math.pi * f1))


def hypervolume(points, ref=(1.1, 11.0)):
    """The area the minimised points dominate below `ref`, by a sweep over the first objective."""
    inside = sorted(p for p in points if p[0] < ref[0] and p[1] < ref[1])
    area, best = 0.0, ref[1]
    for i, (f1, f2) in enumerate(inside):
        best = min(best, f2)
        right = inside[i + 1][0] if i + 1 < len(inside) else ref[0]
        area += (right - f1) * (ref[1] - best)
    return area


def run(name, sampler, trials):
    study = optuna.create_study(directions=["minimize", "minimize"], sampler=sampler)
    study.optimize(lambda t: zdt(name, [t.suggest_float("x%d" % i, 0, 1) for i in range(N)]),
                   n_trials=trials)
    return hypervolume([tuple(t.values) for t in study.trials])


def main():
    trials = int(sys.argv[1]) if len(sys.argv) > 1 else 200
    seeds = int(sys.argv[2]) if len(sys.argv) > 2 else 10
    for name in ("zdt1", "zdt2", "zdt3"):
        for seed in range(1, seeds + 1):
            samplers = {"random": optuna.samplers.RandomSampler(seed=seed),
                        "tpe": optuna.samplers.TPESampler(seed=seed),
                        "nsga2": optuna.samplers.NSGAIISampler(population_size=20, seed=seed)}
            for label, sampler in samplers.items():
                print(name, label, seed, "%.6f" % run(name, sampler, trials), flush=True)


if __name__ == "__main__":
    main()
