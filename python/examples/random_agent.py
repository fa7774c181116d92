"""A random agent playing against ``carrot serve``.

    carrot serve personality --listen 127.0.0.1:0      # prints the port
    python3 python/examples/random_agent.py 127.0.0.1:PORT --episodes 5 --seed 1

Prints one line per episode (its length and return) and, at the end, the
mean return as JSON.
"""

import argparse
import json
import os
import random
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from carrot_env import CarrotClient  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("address", help="HOST:PORT of the server")
    parser.add_argument("--episodes", type=int, default=5)
    parser.add_argument("--seed", type=int, default=0)
    parser.add_argument("--max-steps", type=int, default=1000)
    args = parser.parse_args()

    rng = random.Random(args.seed)
    returns = []
    with CarrotClient(args.address) as env:
        spec = env.spec()
        for episode in range(args.episodes):
            env.reset(seed=rng.randrange(2**53))
            total, steps = 0.0, 0
            while steps < args.max_steps:
                reply = env.step(rng.randrange(spec["actions"]))
                total += reply["reward"]
                steps += 1
                if reply["terminated"] or reply["truncated"]:
                    break
            returns.append(total)
            print("episode %d: %d steps, return %g" % (episode, steps, total))
    print(json.dumps({"episodes": len(returns), "mean_return": sum(returns) / max(1, len(returns))}))


if __name__ == "__main__":
    main()
