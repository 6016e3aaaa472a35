"""Worked learning example: train a tiny allocation policy with NumPy, then benchmark it.

``train`` runs the cross-entropy method (Rubinstein 1999; as in Szita & Lőrincz 2006)
over the weights of a :class:`~mrtabench.allocators.policy.policies.SlotPolicy`: a
shared linear (or tiny MLP) score per mission target over the masked action set,
played greedily in the PettingZoo environment ``mrtabench.envs.parallel_env`` (one
shared policy for every robot). Fitness is the mean episode return under the MinMax
reward (``-S_max`` minus the incomplete penalty), on layouts drawn from a scenario seed
that the evaluation never uses, half ideal and half Bernoulli 0.25. ``evaluate`` runs
``examples/learned_policy.toml`` (the saved policy against CBAA, DMCHBA and a random
policy) and writes the report and the paired statistics.

    nice -n 10 python examples/learn_allocation.py train --workers 2      # ~1 min on 2 cores
    nice -n 10 python examples/learn_allocation.py evaluate --workers 2   # ~1 min
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time
from multiprocessing import get_context
from pathlib import Path

import numpy as np

from mrtabench.allocators.policy.policies import SLOT_FEATURES, SlotPolicy
from mrtabench.envs import parallel_env
from mrtabench.scenarios import NOMINAL_SEED

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent
TRAIN_SEED = NOMINAL_SEED + 1  # training layouts: never the evaluation's nominal set
CHANNELS = ("ideal", "bernoulli:0.25")
#: Training episodes end (truncated, with the incomplete penalty) after this many events
#: without progress, instead of the shell's 2,000: a candidate that keeps waiting costs
#: little time. Evaluation uses the normal caps.
TRAIN_STAGNATION = 300

_envs: dict[str, object] = {}  # one environment per channel, per worker process


def _env(channel: str, hidden: int):
    if channel not in _envs:
        _envs[channel] = parallel_env(channel=channel, scenario_seed=TRAIN_SEED, n_scenarios=400, reward="minmax",
                                      max_stagnant_events=TRAIN_STAGNATION)
    return _envs[channel]


def episode_return(params: np.ndarray, hidden: int, channel: str, scenario_id: int) -> float:
    env = _env(channel, hidden)
    policy = SlotPolicy(env.layout, params, hidden)
    obs, _ = env.reset(options={"scenario_id": scenario_id})
    total = 0.0
    while env.agents:
        acting = env.acting
        obs, rewards, *_ = env.step({acting: policy(obs[acting])})
        total += rewards[acting]
    return total


def fitness(job) -> float:
    params, hidden, episodes = job
    return float(np.mean([episode_return(params, hidden, channel, sid) for channel, sid in episodes]))


def train(args) -> None:
    rng = np.random.Generator(np.random.PCG64(args.seed))
    n = SlotPolicy.n_params(args.hidden)
    mean = np.zeros(n)
    if not args.hidden:
        mean[SLOT_FEATURES.index("distance")] = -1.0  # start near "go to the nearest target"
    mean[-1] = -3.0  # waiting scores below every target at first
    std = np.full(n, args.init_std)
    n_elite = max(2, int(round(args.elite * args.population)))
    started = time.perf_counter()
    with get_context("fork").Pool(args.workers) as pool:
        for iteration in range(args.iterations):
            ids = rng.choice(400, size=args.episodes, replace=False)
            episodes = [(CHANNELS[i % len(CHANNELS)], int(sid)) for i, sid in enumerate(ids)]
            candidates = mean + std * rng.standard_normal((args.population, n))
            candidates[0] = mean  # the current mean is always scored too
            scores = np.array(pool.map(fitness, [(c, args.hidden, episodes) for c in candidates]))
            elite = candidates[np.argsort(scores)[::-1][:n_elite]]
            mean = elite.mean(axis=0)
            std = elite.std(axis=0) + args.noise * (1.0 - iteration / args.iterations)
            print(f"iteration {iteration + 1:>2}/{args.iterations}: mean-policy return {scores[0]:7.2f}, "
                  f"best {scores.max():7.2f}, elite mean {np.sort(scores)[::-1][:n_elite].mean():7.2f} "
                  f"({time.perf_counter() - started:5.0f} s)", flush=True)
    layout = _env(CHANNELS[0], args.hidden).layout
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    SlotPolicy(layout, mean, args.hidden).save(out)
    weights = ", ".join(f"{name} {w:+.2f}" for name, w in zip(SLOT_FEATURES, mean)) if not args.hidden else ""
    print(f"saved {out} ({n} parameters{'; ' + weights if weights else ''}; wait {mean[-1]:+.2f})")


def evaluate(args) -> None:
    env = dict(os.environ, PYTHONPATH=os.pathsep.join(filter(None, [str(HERE), os.environ.get("PYTHONPATH")])))
    out = Path(args.out)
    cli = [sys.executable, "-m", "mrtabench.cli"]
    steps = [
        [*cli, "run", str(HERE / "learned_policy.toml"), "--out", str(out), "--workers", str(args.workers),
         "--no-progress"],
        [*cli, "stats", str(out), "--out", str(out / "stats.csv")],
        [*cli, "report", str(out), "--out", str(out / "report.html")],
    ]
    for command in steps:
        print("$", " ".join(command[2:]), flush=True)
        subprocess.run(command, check=True, cwd=ROOT, env=env)


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("train", help="cross-entropy method on a SlotPolicy; saves an .npz")
    p.add_argument("--iterations", type=int, default=12)
    p.add_argument("--population", type=int, default=24)
    p.add_argument("--elite", type=float, default=0.25, help="elite fraction")
    p.add_argument("--episodes", type=int, default=8, help="episodes per candidate per iteration")
    p.add_argument("--hidden", type=int, default=0, help="hidden units (0: linear scorer)")
    p.add_argument("--init-std", type=float, default=1.0)
    p.add_argument("--noise", type=float, default=0.1, help="extra exploration noise, decayed to 0")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--seed", type=int, default=1)
    p.add_argument("--out", default=str(HERE / "learned" / "slot_policy.npz"))
    p.set_defaults(func=train)
    p = sub.add_parser("evaluate", help="run examples/learned_policy.toml, then the stats and the report")
    p.add_argument("--out", default="results/learned_policy")
    p.add_argument("--workers", type=int, default=2)
    p.set_defaults(func=evaluate)
    args = parser.parse_args(argv)
    args.func(args)
    return 0


if __name__ == "__main__":
    sys.exit(main())
