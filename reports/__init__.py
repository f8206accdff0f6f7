"""Reports, gates and trade-offs (DESIGN.md "Architecture", 4): the layer above ``fits``
and ``glrun``."""

from ._budgets import Budget as Budget
from ._budgets import GateSpec as GateSpec
from ._budgets import load_budgets as load_budgets
from ._gate import CheckRow as CheckRow
from ._gate import GateResult as GateResult
from ._gate import run_gate as run_gate
from ._gpu_checks import PARITY_TOLERANCE as PARITY_TOLERANCE
from ._gpu_checks import REPRODUCE_TOLERANCE as REPRODUCE_TOLERANCE
from ._gpu_checks import GPUCheck as GPUCheck
from ._gpu_checks import gpu_cosines as gpu_cosines
from ._gpu_checks import run_gpu_checks as run_gpu_checks
from ._run import Choice as Choice
from ._run import RunResult as RunResult
from ._run import run_scene as run_scene
from ._run import terminal_progress as terminal_progress
from ._scene import Material as Material
from ._scene import Scene as Scene
from ._scene import load_scene as load_scene
from ._tradeoff import DEFAULT_METALS as DEFAULT_METALS
from ._tradeoff import Tradeoff as Tradeoff
from ._tradeoff import TradeoffRow as TradeoffRow
from ._tradeoff import measure_tradeoff as measure_tradeoff
