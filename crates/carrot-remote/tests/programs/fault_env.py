"""A corridor that misbehaves on purpose, for the fault tests.

    python3 fault_env.py MODE

MODE is what happens on the second step: crash (exit 3 with a message on
stderr), garbage (print a line that is not JSON), hang (never answer),
bad-state (answer state 99), no-reward (leave out the reward), or ok;
uncounted answers the spec with `states: null` and behaves.
"""

import json
import sys
import time

mode = sys.argv[1] if len(sys.argv) > 1 else "ok"
steps = 0
pos = 0


def send(obj):
    sys.stdout.write(json.dumps(obj) + "\n")
    sys.stdout.flush()


for line in sys.stdin:
    req = json.loads(line)
    op = req.get("op")
    if op == "spec":
        states = None if mode == "uncounted" else 5
        send({"protocol": 1, "states": states, "actions": 2, "future_field": "ignored"})
    elif op == "reset":
        pos = 0
        send({"state": 0})
    elif op == "step":
        steps += 1
        pos = min(4, pos + 1) if req["action"] == 1 else max(0, pos - 1)
        if steps == 2:
            if mode == "crash":
                sys.stderr.write("Traceback (most recent call last):\nZeroDivisionError: division by zero\n")
                sys.stderr.flush()
                sys.exit(3)
            if mode == "garbage":
                sys.stdout.write("Step 2: moving right!\n")
                sys.stdout.flush()
                continue
            if mode == "hang":
                time.sleep(60)
            if mode == "bad-state":
                send({"state": 99, "reward": -1, "terminated": False, "truncated": False})
                continue
            if mode == "no-reward":
                send({"state": pos, "terminated": False, "truncated": False})
                continue
        send({"state": pos, "reward": -1.0, "terminated": pos == 4, "truncated": False})
    elif op == "close":
        send({})
        break
