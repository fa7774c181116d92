"""The Agent_with_Personality of the course text, as an environment program.

A person has a mood the agent cannot see (states 0..3: happy, sad, mad,
bored); the agent acts on them (actions: smile, hit, tell-joke, tickle) and
senses a percept (smile, cry, glare, snore). The reward is received on
entering a mood: happy 10, sad -10, mad -5, bored 0. The episode starts
happy and never terminates (the agent's step limit ends it).

ROWS is the course format's table, ``state action next-state percept
probability output-text``; the first five rows are the course text's, exactly
as given. It is the same table as carrot's built-in ``personality``.

    carrot learn --env-cmd "python3 python/examples/personality_env.py"
"""

import os
import random
import sys

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), ".."))

from carrot_env import EnvProgram  # noqa: E402

MOODS = ["happy", "sad", "mad", "bored"]
ACTIONS = ["smile", "hit", "tell-joke", "tickle"]
PERCEPTS = ["smile", "cry", "glare", "snore"]
REWARDS = [10.0, -10.0, -5.0, 0.0]

# (state, action, next_state, percept, probability, output text)
ROWS = [
    (0, 0, 0, 0, 0.8, 'It makes me happy when you smile'),
    (0, 0, 2, 2, 0.2, 'Argh! Quit smiling at me!!!'),
    (0, 1, 0, 0, 0.1, 'Oh, Im so happy I dont care if you hit me'),
    (0, 1, 2, 2, 0.6, 'HEY!!! Quit hitting me'),
    (0, 1, 1, 1, 0.3, 'Boo hoo, dont be hitting me'),
    (0, 2, 0, 0, 0.7, 'Ha ha! That one gets me every time'),
    (0, 2, 3, 3, 0.1, 'Heard it before, wake me when its over'),
    (0, 2, 3, 0, 0.2, 'Heh, good one'),
    (0, 3, 0, 0, 0.6, 'Hee hee, stop it, that tickles!'),
    (0, 3, 2, 2, 0.1, 'Enough tickling, I mean it'),
    (0, 3, 0, 1, 0.3, 'Ha ha ha, Im laughing so hard Im crying'),
    (1, 0, 0, 0, 0.3, 'Thanks, I needed a friendly face'),
    (1, 0, 1, 1, 0.5, 'Smiling at me wont fix anything'),
    (1, 0, 1, 2, 0.2, 'Dont you dare smile at me right now'),
    (1, 1, 1, 1, 0.6, 'Why would you hit me when Im already down'),
    (1, 1, 2, 2, 0.4, 'That is the last straw!!!'),
    (1, 2, 0, 0, 0.4, 'Ha, ok, that one cheered me up'),
    (1, 2, 1, 0, 0.1, 'Im smiling but I still feel awful'),
    (1, 2, 1, 1, 0.5, 'Jokes wont make it better'),
    (1, 3, 0, 0, 0.3, 'Hee hee, ok, I feel a little better'),
    (1, 3, 1, 2, 0.2, 'Leave me alone, I want to be sad'),
    (1, 3, 3, 3, 0.5, 'Meh. Im going back to bed'),
    (2, 0, 2, 2, 0.5, 'Wipe that grin off your face'),
    (2, 0, 3, 3, 0.3, 'Fine. Whatever.'),
    (2, 0, 0, 0, 0.2, 'Ok, ok, I cant stay mad at you'),
    (2, 1, 2, 2, 0.7, 'You want a fight? HEY!!!'),
    (2, 1, 1, 1, 0.1, 'Now you made me cry'),
    (2, 1, 1, 2, 0.2, 'That hurt and I will never forgive you'),
    (2, 2, 2, 2, 0.5, 'This is no time for jokes'),
    (2, 2, 0, 0, 0.4, 'Ha! Ok, you got me, Im not mad anymore'),
    (2, 2, 3, 2, 0.1, 'Not funny. Not funny at all.'),
    (2, 3, 2, 2, 0.6, 'Dont touch me!!!'),
    (2, 3, 0, 0, 0.1, 'Stop it... ha ha... ok you win'),
    (2, 3, 1, 1, 0.3, 'You always do this, its not fair'),
    (3, 0, 3, 3, 0.6, 'Zzz...'),
    (3, 0, 0, 0, 0.1, 'Oh hi, nice to see you'),
    (3, 0, 3, 0, 0.3, 'Polite smile. Still bored.'),
    (3, 1, 2, 2, 0.5, 'Hey! I was minding my own business'),
    (3, 1, 1, 1, 0.4, 'Ow, that was mean'),
    (3, 1, 3, 3, 0.1, 'Did you just hit me? Whatever.'),
    (3, 2, 0, 0, 0.5, 'Ha ha! Tell me another one'),
    (3, 2, 3, 3, 0.3, 'Heard that one before'),
    (3, 2, 3, 0, 0.2, 'Heh. Mildly amusing.'),
    (3, 3, 0, 0, 0.7, 'Ha ha ha, finally something to do'),
    (3, 3, 3, 3, 0.1, 'Mmm... five more minutes...'),
    (3, 3, 2, 2, 0.2, 'Hey, I was napping!'),
]


class Personality(EnvProgram):
    states = 4
    actions = 4
    percepts = 4
    state_names = MOODS
    action_names = ACTIONS
    percept_names = PERCEPTS
    discount = 0.9

    def __init__(self):
        self.outcomes = {}
        for s, a, nxt, p, prob, text in ROWS:
            self.outcomes.setdefault((s, a), []).append((nxt, p, prob, text))
        self.rng = random.Random(0)
        self.mood = 0

    def reset(self, seed):
        if seed is not None:
            self.rng = random.Random(seed)
        self.mood = 0
        return (self.mood, self.mood)

    def step(self, action):
        u = self.rng.random()
        options = self.outcomes[(self.mood, action)]
        acc = 0.0
        nxt, percept, _, text = options[-1]
        for option in options:
            acc += option[2]
            if u < acc:
                nxt, percept, _, text = option
                break
        self.mood = nxt
        return nxt, REWARDS[nxt], False, False, text, percept

    def model(self):
        p = [[[] for _ in range(4)] for _ in range(4)]
        for s, a, nxt, _, prob, _ in ROWS:
            p[s][a].append([prob, nxt, REWARDS[nxt], False])
        return {"states": 4, "actions": 4, "P": p, "initial": [1.0, 0.0, 0.0, 0.0]}


if __name__ == "__main__":
    Personality().serve_stdio()
