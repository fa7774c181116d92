"""The stop rule in Python: every long call checks signals, every Ctrl-C raises KeyboardInterrupt."""

import signal
import socket
import subprocess
import sys
import threading
import time

import pytest

import carrot
from carrot.protocol import CarrotClient

LONG_CALLS = {
    "evaluate": "m = carrot.make('FrozenLake-v1')\n"
    "carrot.evaluate(m, np.zeros((m.states, m.actions)), episodes=2**62)",
    # No terminal state and no time limit: the one episode never ends.
    "endless-episode": "carrot.learn('random:states=20,actions=2,successors=2,seed=1', steps=10**15, time_limit=0)",
    "dyna-q-at-its-cap": "carrot.learn('FrozenLake-v1', algorithm='dyna-q', planning_steps=10000, episodes=10**9)",
    "make-on-a-fifo-with-no-writer": "import os, tempfile\n"
    "p = os.path.join(tempfile.mkdtemp(), 'model.toml'); os.mkfifo(p)\n"
    "carrot.make(p)",
}


def started(code):
    # Ctrl-C's handler is Python's default whatever the test runner inherited (a shell's
    # background job ignores SIGINT, and its children would inherit that).
    body = ("import signal, sys, numpy as np, carrot\nsignal.signal(signal.SIGINT, signal.default_int_handler)\n"
            "print('started', flush=True)\n" + code)
    p = subprocess.Popen([sys.executable, "-c", body], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    assert p.stdout.readline().strip() == "started"
    return p


@pytest.mark.parametrize("kind", sorted(LONG_CALLS))
def test_ctrl_c_stops_every_long_call_within_a_second(kind):
    p = started(LONG_CALLS[kind])
    time.sleep(1.0)  # well into the call
    assert p.poll() is None, p.communicate()[1]
    sent = time.monotonic()
    p.send_signal(signal.SIGINT)
    try:
        _, err = p.communicate(timeout=10)
    except subprocess.TimeoutExpired:
        p.kill()
        raise AssertionError("the call ignored Ctrl-C for 10 s")
    waited = time.monotonic() - sent
    assert "KeyboardInterrupt" in err, err
    assert waited < 2.0, "stopped %.2f s after Ctrl-C (a second is the promise; 2x allowed)" % waited


def test_every_ctrl_c_raises_not_only_the_first():
    code = (
        "for i in range(3):\n"
        "    try:\n"
        "        carrot.learn('random:states=20,actions=2,successors=2,seed=1', steps=10**15, time_limit=0)\n"
        "    except KeyboardInterrupt:\n"
        "        print('interrupted', i, flush=True)\n"
    )
    p = started(code)
    for i in range(3):
        time.sleep(0.5)
        p.send_signal(signal.SIGINT)
        line = p.stdout.readline().strip()
        assert line == "interrupted %d" % i, (line, p.stderr.read() if p.poll() is not None else "")
    assert p.wait(timeout=10) == 0


def test_planning_steps_past_the_cap_are_refused_at_once():
    with pytest.raises(ValueError, match=r"planning_steps \(--planning-steps\) must be in 0..=10000"):
        carrot.learn("FrozenLake-v1", algorithm="dyna-q", planning_steps=2**62, episodes=1)


def test_the_client_timeout_bounds_a_whole_request_not_each_recv():
    # A server that trickles its reply one byte every 0.2 s: each recv gets a byte within the
    # timeout, the request as a whole does not.
    srv = socket.socket()
    srv.bind(("127.0.0.1", 0))
    srv.listen(1)
    port = srv.getsockname()[1]

    def trickle():
        conn, _ = srv.accept()
        conn.recv(1 << 16)
        try:
            for b in b'{"protocol":1,"states":2,"actions":2}\n':
                conn.sendall(bytes([b]))
                time.sleep(0.2)
        except OSError:
            pass
        conn.close()

    t = threading.Thread(target=trickle, daemon=True)
    t.start()
    client = CarrotClient("127.0.0.1", port, timeout=1.0)
    began = time.monotonic()
    with pytest.raises(TimeoutError, match="within 1.0 s"):
        client.spec()
    assert time.monotonic() - began < 3.0
    srv.close()


def test_a_blank_line_gets_an_error_reply_from_the_python_server():
    import io

    from carrot.protocol import EnvProgram

    class Coin(EnvProgram):
        states, actions = 2, 1

        def reset(self, seed):
            return 0

        def step(self, action):
            return 1, 1.0, True, False

    out = io.StringIO()
    Coin().serve_stdio(io.BytesIO(b'\n  \n{"op":"close"}\n'), out)
    replies = out.getvalue().splitlines()
    assert len(replies) == 3, replies
    assert all('"bad_request"' in r for r in replies[:2]), replies
