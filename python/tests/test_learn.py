"""Learning and grading: the CLI's runs, bit for bit, on models and on Gymnasium environments."""

import json
import os
import signal
import subprocess
import sys
import time

import gymnasium
import mdptoolbox.example
import numpy as np
import pandas
import pytest
from gymnasium import spaces

import carrot


def cli_q(carrot_bin, tmp_path, args):
    out = tmp_path / "q.npy"
    subprocess.run([carrot_bin, "learn", *args, "--out", str(out), "--eval-episodes", "0"], check=True,
                   stdout=subprocess.DEVNULL)
    return np.load(out)


@pytest.mark.parametrize(
    "env,args,kw",
    [
        ("FrozenLake8x8-v1", ["--episodes", "3000", "--seed", "3"], {"episodes": 3000, "seed": 3}),
        (
            "CliffWalking-v1",
            ["--algorithm", "sarsa", "--epsilon", "const:0.1", "--alpha", "0.5", "--episodes", "200", "--seed", "7"],
            {"algorithm": "sarsa", "epsilon": "const:0.1", "alpha": 0.5, "episodes": 200, "seed": 7},
        ),
        ("delivery-grid", ["--algorithm", "dyna-q", "--seed", "1"], {"algorithm": "dyna-q", "seed": 1}),
        ("robot-nav", ["--start", "exploring", "--alpha", "visits:1", "--seed", "2"], {"start": "exploring", "alpha": "visits:1", "seed": 2}),
    ],
)
def test_the_same_seed_gives_the_clis_q_table_bit_for_bit(carrot_bin, tmp_path, env, args, kw):
    theirs = cli_q(carrot_bin, tmp_path, [env, *args])
    ours = carrot.learn(env, eval_episodes=0, **kw).q
    assert ours.shape == theirs.shape
    assert ours.tobytes() == theirs.tobytes()


LAST_STEP = """
name = "last-step"
discount = 1.0
states = ["x", "end"]
actions = ["safe", "risky"]
terminal = ["end"]
start = "x"
max_steps = 2

[[transition]]
from = "x"
action = "safe"
to = "x"
reward = 0.5

[[transition]]
from = "x"
action = "risky"
to = "end"
reward = 0.6
"""


def test_time_aware_learns_q_per_step_as_the_cli_does(carrot_bin, tmp_path):
    # safe then risky is worth 1.1 in two steps; no stationary policy gets more than 1.0
    path = tmp_path / "last-step.toml"
    path.write_text(LAST_STEP)
    args = ["--time-aware", "--episodes", "3000", "--alpha", "0.1", "--seed", "1"]
    theirs = cli_q(carrot_bin, tmp_path, [str(path), *args])
    learned = carrot.learn(str(path), time_aware=True, episodes=3000, alpha=0.1, seed=1, eval_episodes=0)
    assert learned.q.shape == theirs.shape == (2, 2, 2)
    assert learned.q.tobytes() == theirs.tobytes()
    assert learned.q[0, 0, 0] == pytest.approx(1.1, abs=1e-3) and learned.q[1, 0, 1] == pytest.approx(0.6, abs=1e-3)
    assert learned.summary["grade"]["policy_value"] == pytest.approx(1.1)
    stationary = carrot.learn(str(path), episodes=3000, alpha=0.1, seed=1, eval_episodes=0)
    assert stationary.q.shape == (2, 2) and stationary.summary["grade"]["policy_value"] <= 1.0 + 1e-9


def test_seeds_run_in_parallel_each_as_it_runs_alone():
    many = carrot.learn("FrozenLake-v1", episodes=500, seeds=[0, 1, 2])
    for learned in many:
        alone = carrot.learn("FrozenLake-v1", episodes=500, seed=learned.seed)
        assert learned.q.tobytes() == alone.q.tobytes()
    assert many[0].q.tobytes() != many[1].q.tobytes()


def test_metrics_are_one_row_per_episode_as_a_dataframe():
    learned = carrot.learn("delivery-grid", episodes=120, seed=0, metrics_every=40)
    m = learned.metrics
    assert isinstance(m, pandas.DataFrame) and len(m) == 120
    assert list(m.columns) == ["episode", "return", "length", "epsilon", "alpha", "mean_abs_td",
                               "terminated", "truncated", "greedy_value", "first_action"]
    assert m["first_action"].between(0, 3).all()  # delivery-grid starts in no terminal state
    assert m["greedy_value"].notna().sum() == 3
    assert learned.summary["algorithm"] == "q-learning"


def test_an_unknown_option_is_a_value_error_naming_it():
    with pytest.raises(ValueError, match="alfa"):
        carrot.learn("delivery-grid", alfa=0.1)


def test_a_hyperparameter_the_run_does_not_read_is_a_value_error_that_says_why():
    with pytest.raises(ValueError, match=r"lambda= is read only by sarsa-lambda, q-lambda, not by q-learning"):
        carrot.learn("delivery-grid", lambda_=0.8, episodes=1)
    with pytest.raises(ValueError, match=r"epsilon_floor= is read only when exploring by softmax"):
        carrot.learn("delivery-grid", epsilon_floor=0.1, episodes=1)


def test_every_hyperparameter_is_a_keyword_listed_with_its_default(carrot_bin, tmp_path):
    for name, (_value, default, _range, _readers, _help) in carrot.HYPERPARAMETERS.items():
        assert "``%s``" % name in carrot.learn.__doc__, name
        assert default in " ".join(carrot.learn.__doc__.split()), (name, default)
    # the softmax floor, a keyword as every row is, gives the CLI's table
    kw = {"exploration": "softmax", "temperature": 0.5, "epsilon_floor": 0.2, "episodes": 200, "seed": 4}
    theirs = cli_q(carrot_bin, tmp_path, ["FrozenLake-v1", "--exploration", "softmax", "--temperature", "0.5",
                                          "--epsilon-floor", "0.2", "--episodes", "200", "--seed", "4"])
    assert carrot.learn("FrozenLake-v1", eval_episodes=0, **kw).q.tobytes() == theirs.tobytes()


def test_evaluate_gives_the_keys_and_values_of_carrot_eval_json(carrot_bin, tmp_path):
    q = carrot.learn("FrozenLake-v1", episodes=2000, seed=4).q
    np.save(tmp_path / "q.npy", q)
    theirs = json.loads(subprocess.run(
        [carrot_bin, "eval", "FrozenLake-v1", str(tmp_path / "q.npy"), "--json", "--seed", "5"],
        check=True, capture_output=True, text=True).stdout)
    ours = carrot.evaluate("FrozenLake-v1", q, seed=5)
    assert set(ours) == set(theirs)
    for key in theirs:
        if key not in ("seconds", "q_file", "table"):
            assert ours[key] == theirs[key], key


class Corridor(gymnasium.Env):
    """A user-written environment: cells 0..n-1, start at 0, 'right' moves on,
    'left' moves back; reaching the last cell pays +1 and ends the episode;
    every step costs 0.01. Gymnasium's TimeLimit truncates at 50 steps."""

    def __init__(self, n=6):
        self.n = n
        self.observation_space = spaces.Discrete(n)
        self.action_space = spaces.Discrete(2)
        self.seeds = []

    def reset(self, *, seed=None, options=None):
        super().reset(seed=seed)
        self.seeds.append(seed)
        self.s = 0
        return self.s, {}

    def step(self, action):
        self.s = min(self.n - 1, self.s + 1) if action == 1 else max(0, self.s - 1)
        done = self.s == self.n - 1
        return self.s, (1.0 if done else -0.01), done, False, {}


def corridor(n=6):
    return gymnasium.wrappers.TimeLimit(Corridor(n), 50)


def test_a_user_written_gymnasium_env_is_learned_to_its_optimum():
    env = corridor()
    learned = carrot.learn(env, episodes=300, seed=3, epsilon=0.3)
    assert list(learned.policy[:-1]) == [1] * 5  # right, everywhere but the goal
    # the greedy values are the optimum's: 1 - 0.01 * (steps - 1)
    q_star = [1 - 0.01 * (5 - s - 1) for s in range(5)]
    assert np.allclose(learned.q[:5, 1], q_star, atol=0.05)
    # reset(seed=...) got carrot's seed once, then None (Gymnasium's convention)
    seeds = env.unwrapped.seeds
    assert seeds[0] == 3 and all(s is None for s in seeds[1:])


def test_a_gymnasium_env_keeps_terminated_and_truncated_apart():
    learned = carrot.learn(corridor(), episodes=50, seed=0, epsilon="const:1.0", alpha=0.5)
    m = learned.metrics
    assert (m["terminated"] & m["truncated"]).sum() == 0
    assert m["truncated"].any() and m["terminated"].any()
    assert (m.loc[m["truncated"], "length"] == 50).all()


def test_learning_a_gymnasium_env_twice_with_one_seed_gives_the_same_table():
    a = carrot.learn(gymnasium.make("FrozenLake-v1"), episodes=300, seed=11)
    b = carrot.learn(gymnasium.make("FrozenLake-v1"), episodes=300, seed=11)
    assert a.q.tobytes() == b.q.tobytes()


def test_an_exception_in_the_env_reaches_the_caller_as_itself():
    class Broken(Corridor):
        def step(self, action):
            raise ZeroDivisionError("the env's own bug")

    with pytest.raises(ZeroDivisionError, match="own bug"):
        carrot.learn(Broken(), episodes=5)


def test_a_continuous_space_is_refused_with_a_clear_error():
    with pytest.raises(ValueError, match="Discrete"):
        carrot.learn(gymnasium.make("CartPole-v1"), episodes=1)


LONG_RUNS = {
    "model": "carrot.learn('random:states=20000,actions=4,successors=6,seed=1', episodes=10**9, time_limit=100)",
    "gymnasium": "carrot.learn(gymnasium.make('FrozenLake-v1'), episodes=10**9)",
    # A planner that would sweep for hours: a tolerance it cannot reach at γ = 0.999999.
    "solve": "carrot.solve(carrot.make('random:states=20000,actions=4,successors=6,seed=1'), method='vi', "
    "tolerance=1e-300, max_iterations=10**12, discount=0.999999)",
}


@pytest.mark.parametrize("kind", sorted(LONG_RUNS))
def test_ctrl_c_stops_a_long_run_within_a_second(kind):
    # Ctrl-C's handler is Python's default whatever the test runner inherited (a shell's
    # background job ignores SIGINT, and its children would inherit that).
    code = ("import signal, sys, gymnasium, carrot\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "print('started', flush=True)\n" + LONG_RUNS[kind])
    p = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    time.sleep(1.0)  # well into the run
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("the run ignored Ctrl-C for 10 s")
    waited = time.monotonic() - sent
    assert "KeyboardInterrupt" in err, err
    assert waited < 2.0, "stopped %.2f s after Ctrl-C (a second is the promise; 2x allowed)" % waited


GYM_IDS = [i for i in ("FrozenLake-v1", "FrozenLake8x8-v1", "CliffWalking-v1", "CliffWalkingSlippery-v1", "Taxi-v4")
           if i in gymnasium.registry]


def test_every_gymnasium_id_carrot_has_is_checked():
    # the list above is every built-in Gymnasium registers too: none left out
    names = {b[0] for b in carrot.builtins()}
    assert set(GYM_IDS) == {n for n in names if n in gymnasium.registry}


@pytest.mark.parametrize("name", GYM_IDS)
def test_gymnasiums_env_carrots_id_and_the_name_get_one_recipe_and_one_table(name):
    # the recipe follows the model: Gymnasium's slippery lake gets the slippery recipe, not the dry one
    kw = dict(seed=3, episodes=200)
    by_name = carrot.learn(name, rng="numpy", **kw)  # Gymnasium's random stream, drawn as Gymnasium draws it
    for env in (gymnasium.make(name), gymnasium.make("carrot/" + name)):
        learned = carrot.learn(env, **kw)
        assert np.array_equal(learned.q, by_name.q), env
        for key in ("alpha", "gamma", "epsilon", "epsilon_decay", "epsilon_min"):
            assert learned.summary["hyperparameters"].get(key) == by_name.summary["hyperparameters"].get(key), key


def test_a_file_holding_a_builtin_gets_the_builtins_recipe(tmp_path):
    path = tmp_path / "lake.toml"
    carrot.make("FrozenLake-v1").save(str(path))
    a = carrot.learn(str(path), episodes=50, seed=1).summary["hyperparameters"]
    b = carrot.learn("FrozenLake-v1", episodes=50, seed=1).summary["hyperparameters"]
    assert a["alpha"] == b["alpha"] == "visits:1:0.6"


def test_a_bare_epsilon_is_a_constant():
    m = carrot.learn("CliffWalking-v1", episodes=100, seed=0, epsilon=0.1).metrics
    assert np.all(np.asarray(m["epsilon"]) == 0.1)
    decayed = carrot.learn("CliffWalking-v1", episodes=100, seed=0, epsilon="exp:1:0.99:0.01").metrics
    assert np.asarray(decayed["epsilon"])[-1] < 0.5
    # with a decay, a number is the schedule's start
    started = carrot.learn("CliffWalking-v1", episodes=100, seed=0, epsilon=0.5, epsilon_decay=0.9).metrics
    assert np.asarray(started["epsilon"])[0] == 0.5 and np.asarray(started["epsilon"])[-1] < 0.5


def test_an_explicit_budget_runs_exactly_that_budget():
    learned = carrot.learn("CliffWalking-v1", episodes=500, seed=0)
    assert len(learned.metrics["episode"]) == 500
    assert learned.summary["stats"]["episodes"] == 500
    assert "cover_visits" not in learned.summary["hyperparameters"]
    # the recipe's own budget is followed by the covering pass, and says so
    default = carrot.learn("delivery-grid", seed=0)
    assert default.summary["hyperparameters"]["cover_visits"] == 30


def test_alpha_zero_and_zero_episodes_work():
    still = carrot.learn("delivery-grid", alpha=0, initial_q=0.5, episodes=30, seed=0)
    assert np.all(still.q == 0.5)
    nothing = carrot.learn("delivery-grid", episodes=0, initial_q=0.25, seed=0)
    assert np.all(nothing.q == 0.25) and len(nothing.metrics["episode"]) == 0


def test_errors_name_pythons_keywords_not_cli_flags():
    continuing = carrot.Mdp.from_arrays(*mdptoolbox.example.forest(), 0.9)
    with pytest.raises(ValueError, match=r"time_limit=N") as e:
        carrot.learn(continuing, time_limit=0)
    assert "--" not in str(e.value)
    with pytest.raises(ValueError, match=r"^epsilon=: ") as e:
        carrot.learn("delivery-grid", epsilon="exp:1")
    with pytest.raises(ValueError, match=r"steps= must be at least 1"):
        carrot.learn("delivery-grid", steps=0)
