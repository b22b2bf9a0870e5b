#!/usr/bin/python3
"""Optuna 3.1's samplers (Debian's python3-optuna) on the functions of
tests/bench/single_objective_quality.cc, at the same budget and startup: random search, TPE
(n_startup_trials as given, 24 candidates, univariate: Optuna's defaults) and CMA-ES (its
defaults: the mean at the space's centre, sigma a sixth of it, 4 + floor(3 ln n) a generation).
Prints one line per run, FUNCTION SAMPLER SEED REGRET, as mcsweep_single_quality does.

usage: optuna_single.py [TRIALS=60] [SEEDS=10] [STARTUP=10]"""
import math
import sys
import warnings

import optuna

optuna.logging.set_verbosity(optuna.logging.WARNING)
warnings.filterwarnings("ignore")

HARTMANN_A = [[10, 3, 17, 3.5, 1.7, 8], [0.05, 10, 17, 0.1, 8, 14], [3, 3.5, 1.7, 10, 17, 8],
              [17, 8, 0.05, 10, 0.1, 14]]
HARTMANN_P = [[0.1312, 0.1696, 0.5569, 0.0124, 0.8283, 0.5886],
              [0.2329, 0.4135, 0.8307, 0.3736, 0.1004, 0.9991],
              [0.2348, 0.1451, 0.3522, 0.2883, 0.3047, 0.6650],
              [0.4047, 0.8828, 0.8732, 0.5743, 0.1091, 0.0381]]
HARTMANN_ALPHA = [1.0, 1.2, 3.0, 3.2]


def branin(trial):
    x1, x2 = trial.suggest_float("x1", -5, 10), trial.suggest_float("x2", 0, 15)
    b, c, t = 5.1 / (4 * math.pi ** 2), 5 / math.pi, 1 / (8 * math.pi)
    return (x2 - b * x1 ** 2 + c * x1 - 6) ** 2 + 10 * (1 - t) * math.cos(x1) + 10


def hartmann6(trial):
    x = [trial.suggest_float("x%d" % (j + 1), 0, 1) for j in range(6)]
    return -sum(HARTMANN_ALPHA[i] * math.exp(-sum(HARTMANN_A[i][j] * (x[j] - HARTMANN_P[i][j]) ** 2
                                                  for j in range(6))) for i in range(4))


def lr_width(trial):
    lr = trial.suggest_float("lr", 1e-5, 1e-1, log=True)
    width = trial.suggest_int("width", 1, 100)
    return (math.log10(lr) + 3) ** 2 + (width - 37) ** 2 / 100


FUNCTIONS = [("branin", branin, 0.397887), ("hartmann6", hartmann6, -3.32237),
             ("lr_width", lr_width, 0.0)]

trials = int(sys.argv[1]) if len(sys.argv) > 1 else 60
seeds = int(sys.argv[2]) if len(sys.argv) > 2 else 10
startup = int(sys.argv[3]) if len(sys.argv) > 3 else 10
samplers = [("random", lambda s: optuna.samplers.RandomSampler(seed=s)),
            ("tpe", lambda s: optuna.samplers.TPESampler(n_startup_trials=startup, seed=s)),
            ("cmaes", lambda s: optuna.samplers.CmaEsSampler(seed=s))]
for name, function, minimum in FUNCTIONS:
    for sampler, make in samplers:
        for seed in range(1, seeds + 1):
            study = optuna.create_study(sampler=make(seed))
            study.optimize(function, n_trials=trials)
            print("%s\t%s\t%d\t%.17g" % (name, sampler, seed, study.best_value - minimum))
