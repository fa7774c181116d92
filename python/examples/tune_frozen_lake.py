"""Ray Tune searches Q-learning's learning rate and epsilon schedule.

Each trial learns FrozenLake-v1 with carrot and reports the exact value of
the learned greedy policy (``summary["grade"]["policy_value"]``: the
probability of reaching the goal within the 100-step limit, computed from
the model, not sampled) as Tune's metric. Needs the Ray extra::

    pip install "./python[ray]"
    python python/examples/tune_frozen_lake.py [--samples 16] [--episodes 5000]
"""

import argparse

from ray import tune

import carrot

ENV = "FrozenLake-v1"


def objective(config):
    learned = carrot.learn(
        ENV,
        episodes=config["episodes"],
        seed=config["seed"],
        alpha=config["alpha"],
        epsilon="exp:1:%r:%r" % (config["epsilon_decay"], config["epsilon_min"]),
        eval_episodes=0,
    )
    grade = learned.summary["grade"]
    return {"policy_value": grade["policy_value"], "ratio": grade["ratio"]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=16)
    ap.add_argument("--episodes", type=int, default=5000)
    args = ap.parse_args()
    space = {
        "alpha": tune.loguniform(0.01, 0.8),
        "epsilon_decay": tune.uniform(0.99, 0.9999),
        "epsilon_min": tune.choice([0.01, 0.05, 0.1]),
        "episodes": args.episodes,
        "seed": tune.randint(0, 2**31),
    }
    tuner = tune.Tuner(
        objective,
        param_space=space,
        tune_config=tune.TuneConfig(metric="policy_value", mode="max", num_samples=args.samples),
    )
    best = tuner.fit().get_best_result()
    print("best:", {k: best.config[k] for k in ("alpha", "epsilon_decay", "epsilon_min", "seed")})
    print("policy_value %.4f (ratio %.3f of the optimum)" % (best.metrics["policy_value"], best.metrics["ratio"]))


if __name__ == "__main__":
    main()
