"""Compatibility module: ``carrot_env`` is now ``carrot.protocol``.

Scripts that put this directory on ``sys.path`` and ``import carrot_env``
(the examples, environment programs run with a plain ``python3``) keep
working without installing the package: this file loads
``carrot/protocol.py`` by path, which needs nothing but the standard
library. With the package installed, write ``from carrot.protocol import
EnvProgram`` (or ``from carrot import EnvProgram``).
"""

import importlib.util as _util
import os as _os
import sys as _sys

_path = _os.path.join(_os.path.dirname(_os.path.abspath(__file__)), "carrot", "protocol.py")
_spec = _util.spec_from_file_location("_carrot_env_protocol", _path)
_protocol = _util.module_from_spec(_spec)
_spec.loader.exec_module(_protocol)

PROTOCOL = _protocol.PROTOCOL
ERROR_CODES = _protocol.ERROR_CODES
MAX_LINE = _protocol.MAX_LINE
ProtocolError = _protocol.ProtocolError
EnvProgram = _protocol.EnvProgram
CarrotClient = _protocol.CarrotClient


def __getattr__(name):
    # CarrotGymEnv is built on first use, when gymnasium is importable.
    return getattr(_protocol, name)
