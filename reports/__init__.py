"""Reports, gates and trade-offs (DESIGN.md "Architecture", 5): the layer above ``fits``
and ``glrun``. ``shadefit run`` and ``shadefit gate`` drive effects through one interface
(:mod:`reports._effect`); Fresnel is its first implementation."""

from typing import TYPE_CHECKING

from shadefit._lazy import attach

# The public names, each loaded from its module on first use (shadefit._lazy).
if TYPE_CHECKING:
    from ._budgets import GateSpec as GateSpec
    from ._budgets import load_budgets as load_budgets
    from ._effect import CheckRow as CheckRow
    from ._effect import ChoiceRow as ChoiceRow
    from ._effect import Effect as Effect
    from ._effect import EffectSetup as EffectSetup
    from ._effect import Figure as Figure
    from ._effect import Measured as Measured
    from ._effect import RunContext as RunContext
    from ._effect import Section as Section
    from ._fresnel_scene import FRESNEL as FRESNEL
    from ._gate import GateResult as GateResult
    from ._gate import run_gate as run_gate
    from ._gpu_checks import PARITY_TOLERANCE as PARITY_TOLERANCE
    from ._gpu_checks import REPRODUCE_TOLERANCE as REPRODUCE_TOLERANCE
    from ._gpu_checks import GPUCheck as GPUCheck
    from ._gpu_checks import gpu_cosines as gpu_cosines
    from ._gpu_checks import run_gpu_checks as run_gpu_checks
    from ._plotting import figure_workers as figure_workers
    from ._render_view import RenderResult as RenderResult
    from ._render_view import default_render_folder as default_render_folder
    from ._render_view import render_view as render_view
    from ._results import EffectOutcome as EffectOutcome
    from ._results import RunResult as RunResult
    from ._run import SHADER_FILE as SHADER_FILE
    from ._run import run_scene as run_scene
    from ._scene import EFFECTS as EFFECTS
    from ._scene import Scene as Scene
    from ._scene import load_scene as load_scene
    from ._schema import Node as Node
    from ._schema import key_lines as key_lines
    from ._schema import read_toml as read_toml
    from ._tradeoff import DEFAULT_METALS as DEFAULT_METALS
    from ._tradeoff import Tradeoff as Tradeoff
    from ._tradeoff import TradeoffRow as TradeoffRow
    from ._tradeoff import measure_tradeoff as measure_tradeoff

__getattr__, __dir__, __all__ = attach(__name__, __file__)
