"""Type stubs of the carrot package."""

from os import PathLike
from typing import Any, Literal, Optional, Sequence, Union, overload

import numpy as np
import numpy.typing as npt

from . import experiments as experiments
from . import protocol as protocol
from ._carrot import CarrotError as CarrotError
from ._carrot import EnvironmentError as EnvironmentError
from ._carrot import FormatError as FormatError
from ._carrot import LearnError as LearnError
from ._carrot import Mdp as Mdp
from ._carrot import ModelError as ModelError
from ._carrot import PlanError as PlanError
from ._carrot import BuiltinSimulator as BuiltinSimulator
from ._carrot import Simulator as Simulator
from ._carrot import __version__ as __version__
from .protocol import CarrotClient as CarrotClient
from .protocol import EnvProgram as EnvProgram
from .protocol import ProtocolError as ProtocolError

METHODS: tuple[str, ...]
BELIEF_METHODS: tuple[str, ...]
ALGORITHMS: dict[str, str]
PREDICTORS: dict[str, str]
HYPERPARAMETERS: dict[str, tuple[str, str, str, str, str]]

ModelLike = Union[Mdp, str, PathLike[str]]

class Solution(dict[str, Any]):
    model: Mdp
    def __init__(self, values: dict[str, Any], model: Mdp) -> None: ...
    def _repr_html_(self) -> str: ...

class Learned:
    model: Optional[Mdp]
    def _repr_html_(self) -> str: ...
    seed: int
    q: npt.NDArray[np.float64]
    metrics: Any  # pandas.DataFrame, or dict[str, numpy.ndarray] without pandas
    summary: dict[str, Any]
    @property
    def policy(self) -> npt.NDArray[np.int64]: ...

def make(
    spec: Union[str, PathLike[str]],
    time_limit: Optional[int] = None,
    rewards: Union[str, PathLike[str], None] = None,
    terminal: Optional[Sequence[Union[str, int]]] = None,
) -> Union[Mdp, BuiltinSimulator]: ...
def builtins() -> list[tuple[str, str, str]]: ...
def formats() -> list[tuple[str, list[str], str, bool]]: ...
def solve(
    model: ModelLike,
    method: Literal["auto", "vi", "gs", "pi", "mpi", "span"] = "auto",
    horizon: Union[int, Literal["limit", "none"], None] = None,
    tolerance: Optional[float] = None,
    max_iterations: Optional[int] = None,
    sweeps: Optional[int] = None,
    discount: Optional[float] = None,
    criterion: Literal["discounted", "average"] = "discounted",
    fully_observed: bool = False,
    belief_method: Literal["auto", "hsvi", "pbvi", "exact", "fib", "qmdp"] = "auto",
    gap: Optional[float] = None,
    time_budget: Optional[float] = None,
) -> Union[Solution, dict[str, Any]]: ...
@overload
def learn(
    model_or_env: Any,
    algorithm: Optional[str] = None,
    episodes: Optional[int] = None,
    seed: int = 0,
    seeds: None = None,
    **options: Any,
) -> Learned: ...
@overload
def learn(
    model_or_env: Any,
    algorithm: Optional[str] = None,
    episodes: Optional[int] = None,
    seed: int = 0,
    *,
    seeds: Sequence[int],
    **options: Any,
) -> list[Learned]: ...
def evaluate(model: ModelLike, q: npt.ArrayLike, episodes: Optional[int] = None, seed: int = 0) -> dict[str, Any]: ...
def evaluate_policy(
    model: ModelLike,
    policy: npt.ArrayLike,
    horizon: Union[int, Literal["limit", "none"], None] = "limit",
    discount: Optional[float] = None,
) -> dict[str, Any]: ...
def predict(
    model: ModelLike,
    policy: Union[str, npt.ArrayLike] = "uniform",
    algorithm: str = "td0",
    alpha: Union[float, str, Sequence[Union[float, str]]] = 0.1,
    n: Union[int, Sequence[int], None] = None,
    lam: Union[float, Sequence[float], None] = None,
    episodes: int = 100,
    runs: int = 1,
    seed: int = 0,
    rng: str = "carrot",
    first_visit: bool = False,
    replacing_traces: bool = False,
    initial_v: float = 0.0,
    discount: Optional[float] = None,
    metrics_every: int = 0,
    snapshot_every: int = 0,
    time_limit: Optional[int] = None,
) -> dict[str, Any]: ...
