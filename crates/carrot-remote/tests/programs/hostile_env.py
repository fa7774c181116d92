"""An environment program that attacks its client on purpose, for the limit tests.

    python3 hostile_env.py MODE

MODE:
  huge-states   the spec declares 4000000000 states
  huge-table    the spec declares 2^24 states and 2^16 actions, each under
                its cap, but 2^40 Q-table cells together
  escape-names  an action name carries a terminal escape code
  flood         every request after the spec is answered with 8 valid step
                replies of about 1 MB each, written as fast as the pipe takes them
  trickle       the reply to every request after the spec comes one byte
                every 0.1 s
  no-read       before it answers the spec, the program fills its own stdin
                pipe, and it never reads again: the next request cannot be written
"""

import json
import os
import sys
import time

mode = sys.argv[1] if len(sys.argv) > 1 else "flood"


def send(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


def spec():
    s = {"protocol": 1, "states": 5, "actions": 2}
    if mode == "huge-states":
        s["states"] = 4000000000
    if mode == "huge-table":
        s["states"], s["actions"] = 1 << 24, 1 << 16
    if mode == "escape-names":
        s["action_names"] = ["\x1b[2J\x1b[31mleft", "right"]
    send(s)


def fill_own_stdin():
    # A second write end of our stdin pipe: fill it, so that the client's
    # next write blocks, and never read again.
    w = os.open("/proc/self/fd/0", os.O_WRONLY | os.O_NONBLOCK)
    chunk = b" " * 4096
    try:
        while True:
            os.write(w, chunk)
    except BlockingIOError:
        pass


STEP = {"state": 0, "reward": 0.0, "terminated": False, "truncated": False}

line = sys.stdin.readline()
while line:
    op = json.loads(line).get("op")
    if op == "spec":
        if mode == "no-read":
            fill_own_stdin()
        spec()
        if mode == "no-read":
            time.sleep(300)
    elif op == "close":
        send({})
        break
    elif mode == "flood":
        big = dict(STEP, info={"pad": "x" * (1 << 20)})
        text = json.dumps(big) + "\n"
        for _ in range(8):
            sys.stdout.write(text)
            sys.stdout.flush()
    elif mode == "trickle":
        for ch in json.dumps(STEP) + "\n":
            sys.stdout.write(ch)
            sys.stdout.flush()
            time.sleep(0.1)
    else:
        send(STEP)
    line = sys.stdin.readline()
