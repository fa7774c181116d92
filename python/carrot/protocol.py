"""carrot's environment-program protocol (version 1) for Python.

Dependency-free, apart from gymnasium for the one class that needs it.
The protocol is specified in ``docs/protocol.md``: JSON Lines, one request
line and one reply line, over a program's stdin/stdout or over TCP.

Writing an environment program::

    from carrot.protocol import EnvProgram

    class Coin(EnvProgram):
        states, actions = 2, 1
        def reset(self, seed):
            self.rng = random.Random(seed)
            return 0
        def step(self, action):
            return self.rng.randrange(2), 1.0, True, False

    if __name__ == "__main__":
        Coin().serve_stdio()

Using an environment that ``carrot serve`` serves::

    from carrot.protocol import CarrotClient
    with CarrotClient("127.0.0.1", 4567) as env:
        state = env.reset(seed=1)["state"]
        reply = env.step(0)

As a ``gymnasium.Env`` (needs gymnasium)::

    from carrot.protocol import CarrotGymEnv
    env = CarrotGymEnv("127.0.0.1", 4567)
"""

import json
import socket
import sys
import time

PROTOCOL = 1

#: The error codes of an error reply (see docs/protocol.md).
ERROR_CODES = (
    "bad_request",
    "unknown_op",
    "invalid_action",
    "no_episode",
    "episode_over",
    "no_model",
    "line_too_long",
    "busy",
    "idle_timeout",
    "env_failed",
)

MAX_LINE = 1 << 20


class ProtocolError(Exception):
    """An error reply: ``code`` is one of ERROR_CODES."""

    def __init__(self, code, message):
        super().__init__("%s: %s" % (code, message))
        self.code = code
        self.message = message


def _error(code, message):
    return {"error": {"code": code, "message": message}}


def _is_index(v):
    return isinstance(v, int) and not isinstance(v, bool) and v >= 0


class EnvProgram:
    """Base class for an environment program.

    Set the class attributes (or override ``spec()``), implement ``reset``
    and ``step``, then call ``serve_stdio()``.

    * ``reset(seed)`` starts an episode; ``seed`` is an int or None (continue
      your own random stream). Return the state, a ``(state, percept)``
      pair, or a dict with ``state`` and optionally ``percept`` and ``info``.
    * ``step(action)`` returns ``(state, reward, terminated, truncated)``,
      optionally with a fifth item ``text`` and a sixth ``percept``, or a dict
      with the reply's fields. ``action`` has been checked to be in range,
      and a step outside an episode has been refused, before it is called.
    * ``model()`` may return the gymnasium-json model as a dict (default:
      None, answered with the error ``no_model``).
    """

    states = None
    actions = None
    percepts = None
    state_names = None
    action_names = None
    percept_names = None
    discount = None
    max_steps = None

    def spec(self):
        """The reply to ``spec``, built from the class attributes."""
        if not _is_index(self.actions) or self.actions < 1:
            raise TypeError("an EnvProgram needs `actions`, a positive int")
        reply = {"protocol": PROTOCOL, "states": self.states, "actions": self.actions}
        for key in ("percepts", "state_names", "action_names", "percept_names", "discount", "max_steps"):
            value = getattr(self, key)
            if value is not None:
                reply[key] = list(value) if key.endswith("_names") else value
        return reply

    def reset(self, seed):
        raise NotImplementedError

    def step(self, action):
        raise NotImplementedError

    def model(self):
        return None

    # The protocol loop.

    def handle(self, line):
        """The reply (a dict) to one request line; sets ``self._closing`` on close."""
        if not line.strip():
            return _error("bad_request", 'the request line is blank: expected a JSON object such as {"op":"spec"}')
        try:
            request = json.loads(line)
        except ValueError as e:
            return _error("bad_request", "the request is not JSON: %s" % e)
        if not isinstance(request, dict):
            return _error("bad_request", "the request must be a JSON object")
        op = request.get("op")
        if not isinstance(op, str):
            return _error("bad_request", "the request needs a string field `op`")
        if op == "spec":
            return self.spec()
        if op == "reset":
            seed = request.get("seed")
            if seed is not None and not _is_index(seed):
                return _error("bad_request", "`seed` must be a non-negative integer, found %r" % (seed,))
            reply = self.reset(seed)
            self._phase = "running"
            if isinstance(reply, dict):
                return reply
            if isinstance(reply, tuple):
                return {"state": reply[0], "percept": reply[1]}
            return {"state": reply}
        if op == "step":
            if "action" not in request:
                return _error("bad_request", "`step` needs the field `action`")
            action = request["action"]
            actions = self.spec()["actions"]
            if not _is_index(action) or action >= actions:
                return _error(
                    "invalid_action",
                    "action %s is out of range: the environment has actions 0..%d" % (json.dumps(action), actions),
                )
            phase = getattr(self, "_phase", "none")
            if phase == "none":
                return _error("no_episode", 'step before reset: send {"op":"reset"} first')
            if phase == "over":
                return _error("episode_over", 'the episode is over: send {"op":"reset"} to start another')
            result = self.step(action)
            if isinstance(result, dict):
                reply = result
            else:
                reply = {
                    "state": result[0],
                    "reward": float(result[1]),
                    "terminated": bool(result[2]),
                    "truncated": bool(result[3]),
                }
                if len(result) > 4 and result[4]:
                    reply["text"] = result[4]
                if len(result) > 5 and result[5] is not None:
                    reply["percept"] = result[5]
            if reply.get("terminated") or reply.get("truncated"):
                self._phase = "over"
            return reply
        if op == "model":
            m = self.model()
            if m is None:
                return _error("no_model", "this environment has no explicit model to send")
            return {"model": m}
        if op == "close":
            self._closing = True
            return {}
        return _error("unknown_op", "unknown op %s: expected spec, reset, step, model or close" % json.dumps(op))

    def serve_stdio(self, stdin=None, stdout=None):
        """Answer requests on stdin until ``close`` or the end of input."""
        stdin = stdin or sys.stdin.buffer
        stdout = stdout or sys.stdout
        self._closing = False
        while not self._closing:
            raw = stdin.readline(MAX_LINE + 1)
            if not raw:
                break
            if len(raw) > MAX_LINE and not raw.endswith(b"\n"):
                self._send(stdout, _error("line_too_long", "the request line is longer than %d bytes" % MAX_LINE))
                break
            text = raw.decode("utf-8", "replace").strip()
            try:
                reply = self.handle(text)
            except Exception as e:  # the environment's own bug: report it, then stop
                self._send(stdout, _error("env_failed", "%s: %s" % (type(e).__name__, e)))
                break
            self._send(stdout, reply)

    @staticmethod
    def _send(stdout, reply):
        stdout.write(json.dumps(reply, separators=(",", ":")) + "\n")
        stdout.flush()


class CarrotClient:
    """A connection to ``carrot serve`` (or any protocol-1 server).

    Every method sends one request and returns the reply as a dict; an error
    reply raises ProtocolError. ``timeout`` (seconds) bounds each request as
    a whole, sending it and receiving the whole reply: a server that trickles
    its reply a byte at a time is cut off at the deadline (``TimeoutError``).
    """

    #: The longest reply line read (bytes), as the Rust client's default.
    MAX_REPLY = 1 << 28

    def __init__(self, host="127.0.0.1", port=None, timeout=10.0):
        if port is None:
            host, _, port = host.rpartition(":")
        self._timeout = timeout
        self._sock = socket.create_connection((host, int(port)), timeout=timeout)
        self._buf = b""

    def _left(self, deadline, message):
        left = deadline - time.monotonic()
        if left <= 0:
            raise TimeoutError("no whole reply to %s within %s s" % (json.dumps(message), self._timeout))
        return left

    def _readline(self, deadline, message):
        while b"\n" not in self._buf:
            if len(self._buf) > self.MAX_REPLY:
                raise ValueError("the reply to %s is longer than %d bytes" % (json.dumps(message), self.MAX_REPLY))
            self._sock.settimeout(self._left(deadline, message))
            try:
                chunk = self._sock.recv(1 << 16)
            except socket.timeout:
                self._left(deadline, message)
                continue
            if not chunk:
                return b""
            self._buf += chunk
        line, _, self._buf = self._buf.partition(b"\n")
        return line + b"\n"

    def request(self, message):
        deadline = time.monotonic() + self._timeout
        self._sock.settimeout(self._left(deadline, message))
        self._sock.sendall(json.dumps(message, separators=(",", ":")).encode() + b"\n")
        line = self._readline(deadline, message)
        if not line:
            raise ConnectionError("the server closed the connection before it answered %s" % json.dumps(message))
        reply = json.loads(line)
        if isinstance(reply, dict) and "error" in reply:
            err = reply["error"]
            raise ProtocolError(err.get("code", "?"), err.get("message", ""))
        return reply

    def spec(self):
        return self.request({"op": "spec"})

    def reset(self, seed=None):
        message = {"op": "reset"}
        if seed is not None:
            message["seed"] = seed
        return self.request(message)

    def step(self, action):
        return self.request({"op": "step", "action": action})

    def model(self):
        """The gymnasium-json model, or None when the environment has none."""
        try:
            return self.request({"op": "model"})["model"]
        except ProtocolError as e:
            if e.code == "no_model":
                return None
            raise

    def close(self):
        try:
            self.request({"op": "close"})
        except (OSError, ValueError, ProtocolError):
            pass
        finally:
            self._sock.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()


def _make_gym_env_class():
    import gymnasium
    from gymnasium import spaces

    class CarrotGymEnv(gymnasium.Env):
        """A ``gymnasium.Env`` with Discrete spaces, served by ``carrot serve``.

        Observations are states, or percepts with ``observe="percept"``.
        The gymnasium seed passed to ``reset`` becomes the protocol's seed.
        An environment whose spec has ``states: null`` gets an observation
        space of ``2**31 - 1`` (the state integers as they come).
        """

        metadata = {"render_modes": []}

        def __init__(self, host="127.0.0.1", port=None, timeout=10.0, observe="state"):
            self.client = CarrotClient(host, port, timeout)
            self.carrot_spec = self.client.spec()
            self.observe = observe
            count = self.carrot_spec.get("states")
            if observe == "percept" and self.carrot_spec.get("percepts") is not None:
                count = self.carrot_spec["percepts"]
            self.observation_space = spaces.Discrete(count if count is not None else 2**31 - 1)
            self.action_space = spaces.Discrete(self.carrot_spec["actions"])

        def _obs(self, reply):
            if self.observe == "percept" and reply.get("percept") is not None:
                return reply["percept"]
            return reply["state"]

        def reset(self, *, seed=None, options=None):
            super().reset(seed=seed)
            if seed is None:
                seed = int(self.np_random.integers(0, 2**53))
            reply = self.client.reset(seed=seed)
            return self._obs(reply), dict(reply.get("info") or {})

        def step(self, action):
            reply = self.client.step(int(action))
            info = dict(reply.get("info") or {})
            if reply.get("text"):
                info["text"] = reply["text"]
            return self._obs(reply), reply["reward"], reply["terminated"], reply["truncated"], info

        def close(self):
            self.client.close()

    return CarrotGymEnv


def __getattr__(name):
    # gymnasium is imported only when CarrotGymEnv is asked for.
    if name == "CarrotGymEnv":
        cls = _make_gym_env_class()
        globals()[name] = cls
        return cls
    raise AttributeError("module %r has no attribute %r" % (__name__, name))
