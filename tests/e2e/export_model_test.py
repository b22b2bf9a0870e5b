#!/usr/bin/env python3
"""The exported models, read as their users read them: Debian's python3-onnx and numpy.

usage: export_model_test.py MCSWEEP_BINARY

For a stored agent of each algorithm (Q-learning; DQN and A2C with scaled inputs): the ONNX
graph passes onnx.checker, and its forward pass, computed here from the graph's own nodes and
initializers (no runtime), gives the actions `mcsweep play` takes at every state of an episode
and on its 100 x 100 grid of states; so does the npz archive's forward pass (the Q-table by its
bin edges). Actions differ only at ties: where the two choices' Q-values are equal to float
rounding (DQN), or by float rounding (A2C's continuous action).
"""
import json
import os
import subprocess
import sys
import tempfile

import numpy as np
import onnx
from onnx import numpy_helper

MCSWEEP = sys.argv[1]
SWEEPS = {
    "qlearning": "episodes: 300\nparameters:\n  bins: 12\n",
    "dqn": "episodes: 8\nmax_steps: 200\nparameters:\n  hidden: [16, 16]\n  batch_size: 16\n"
           "  scale_inputs: true\n",
    "a2c": "episodes: 6\nmax_steps: 300\nparameters:\n  actor_hidden: [16]\n"
           "  critic_hidden: [16]\n  scale_inputs: true\n  clip_actions: true\n",
}


def run(*args):
    r = subprocess.run([MCSWEEP] + list(args), capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, (args, r.stderr)
    return r.stdout


def onnx_forward(model, states):
    """Every node of the graph, in order, on `states` (float32 [N, 2])."""
    values = {init.name: numpy_helper.to_array(init) for init in model.graph.initializer}
    values["state"] = states.astype(np.float32)
    for node in model.graph.node:
        attrs = {a.name: onnx.helper.get_attribute_value(a) for a in node.attribute}
        x = [values[i] for i in node.input]
        op = node.op_type
        if op == "Gemm":
            b = x[1].T if attrs.get("transB", 0) else x[1]
            y = (x[0] @ b + x[2]).astype(np.float32)
        elif op == "Relu":
            y = np.maximum(x[0], 0)
        elif op == "Elu":
            y = np.where(x[0] > 0, x[0], attrs.get("alpha", 1.0) * np.expm1(x[0])).astype(np.float32)
        elif op == "Tanh":
            y = np.tanh(x[0])
        elif op == "Clip":
            y = np.clip(x[0], x[1], x[2])
        elif op == "Add":
            y = (x[0] + x[1]).astype(np.float32)
        elif op == "Div":
            y = (x[0] / x[1]).astype(np.float32)
        elif op == "Gather":
            y = np.take(x[0], x[1], axis=attrs.get("axis", 0))
        elif op == "ArgMax":
            y = np.argmax(x[0], axis=attrs["axis"])
            if attrs.get("keepdims", 1):
                y = np.expand_dims(y, attrs["axis"])
        elif op == "Identity":
            y = x[0]
        else:
            raise AssertionError("an operator this test does not know: " + op)
        values[node.output[0]] = y
    return {o.name: values[o.name] for o in model.graph.output}


def npz_forward(z, name, states):
    x = states.astype(np.float32)
    if "input_offset" in z.files:
        # The graph's dtypes: float32 throughout, the scaling too.
        assert z["input_offset"].dtype == np.float32 and z["input_divisor"].dtype == np.float32
        x = (x + z["input_offset"]) / z["input_divisor"]
    activations = z[name + ".activations"]
    # One entry per layer, as the weights are.
    assert activations.shape == (sum(f.startswith(name + ".") and f.endswith(".weight")
                                     for f in z.files),), (name, activations)
    for l, act in enumerate(activations.tolist()):
        x = (x @ z["%s.%d.weight" % (name, l)].T + z["%s.%d.bias" % (name, l)]).astype(np.float32)
        if act == "relu":
            x = np.maximum(x, 0)
        elif act == "elu":
            x = np.where(x > 0, x, np.expm1(x)).astype(np.float32)
    return x


def table_actions(z, states):
    low, scale = z["bin_low"], z["bin_scale"]
    bins = z["q"].shape[0]
    b = np.clip(np.floor((states - low) * scale).astype(int), 0, bins - 1)
    # The edges say the same as the scale.
    assert np.allclose(z["position_edges"][:-1], low[0] + np.arange(bins) / scale[0])
    return np.argmax(z["q"][b[:, 0], b[:, 1]], axis=1)


def compare(algorithm, ours, theirs, q=None):
    """`ours` (play's) and `theirs` agree but at ties; returns the ties seen."""
    ties = 0
    for i, (a, b) in enumerate(zip(ours, theirs)):
        if algorithm == "a2c":
            assert abs(a - b) <= 1e-4 * (1 + abs(a)), (i, a, b)
        elif a != b:
            assert q is not None and abs(q[i][int(a)] - q[i][int(b)]) <= 1e-4 * (1 + abs(q[i]).max()), \
                (algorithm, i, a, b, q[i] if q is not None else None)
            ties += 1
    return ties


def check(tmp, algorithm):
    spec, db = os.path.join(tmp, algorithm + ".yaml"), os.path.join(tmp, algorithm + ".db")
    with open(spec, "w") as f:
        f.write("name: %s\nalgorithm: %s\nseeds: [1]\nmodels: all\n" % (algorithm, algorithm) +
                SWEEPS[algorithm])
    run("run", spec, "--db", db)
    view = json.loads(run("play", "1", "--db", db, "--seed", "3", "--format", "json"))
    # The states actions were taken in (every step's but the last) and the map's grid.
    episode = np.array([view["positions"][:-1], view["velocities"][:-1]]).T
    episode_actions = view["actions"][1:]
    grid = np.array([[p, v] for v in view["map"]["velocities"] for p in view["map"]["positions"]])
    grid_actions = view["map"]["actions"]
    assert len(grid_actions) == 100 * 100
    # An agent that varies its action over the grid, so that agreeing says something.
    assert len(set(grid_actions)) > 1, (algorithm, "the same action everywhere")

    npz = os.path.join(tmp, algorithm + ".npz")
    run("export-model", "1", "--db", db, "--format", "npz", "--out", npz)
    z = np.load(npz)
    assert str(z["algorithm"]) == algorithm
    ties = 0
    for states, actions in ((episode, episode_actions), (grid, grid_actions)):
        if algorithm == "qlearning":
            ties += compare(algorithm, actions, table_actions(z, states))
        elif algorithm == "dqn":
            q = npz_forward(z, "q", states)
            ties += compare(algorithm, actions, np.argmax(q, axis=1), q)
        else:
            mean = npz_forward(z, "actor", states)[:, 0]
            ties += compare(algorithm, actions, np.clip(mean, -1, 1))
    if algorithm == "qlearning":
        return "qlearning: npz as play on %d states" % (len(episode) + len(grid))
    path = os.path.join(tmp, algorithm + ".onnx")
    run("export-model", "1", "--db", db, "--format", "onnx", "--out", path)
    model = onnx.load(path)
    onnx.checker.check_model(model)
    assert [o.version for o in model.opset_import] == [13]
    assert [i.name for i in model.graph.input] == ["state"]
    for states, actions in ((episode, episode_actions), (grid, grid_actions)):
        out = onnx_forward(model, states)
        if algorithm == "dqn":
            ties += compare(algorithm, actions, out["action"][:, 0], out["q"])
        else:
            ties += compare(algorithm, actions, out["action"][:, 0])
            value = npz_forward(z, "critic", states)[:, 0]
            assert np.allclose(out["value"][:, 0], value, rtol=1e-5, atol=1e-6)
    return "%s: onnx and npz as play on %d states, %d ties" % (
        algorithm, len(episode) + len(grid), ties)


def main():
    tmp = tempfile.mkdtemp()
    for algorithm in SWEEPS:
        print("export-model test, " + check(tmp, algorithm))
    print("export-model test: ok")


if __name__ == "__main__":
    main()
