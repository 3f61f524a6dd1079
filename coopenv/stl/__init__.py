"""Signal temporal logic over the object's trajectory: formulas, parser, robustness, online
monitor and rewards, named tasks, and the compiler from STL to the leader's funnels.

Pure numpy; no simulator inside.
"""

from .cost import ConstraintCost, hard_constraints
from .formula import (
    SIGNALS,
    Always,
    And,
    Component,
    Eventually,
    F,
    Formula,
    G,
    NormBall,
    Not,
    Or,
    Predicate,
    TrueFormula,
    U,
    Until,
    norm_ball,
)
from .funnels import (
    FragmentError,
    FunnelSchedule,
    FunnelSegment,
    compile_funnels,
    fragment_tasks,
    paper_funnel_schedule,
)
from .monitor import REWARD_MODES, OnlineMonitor, RobustnessReward, WindowedValue
from .parser import STLParseError, parse
from .tasks import EVAL_SEED_START, LIFT_HEIGHTS, PAPER_FORMULA, TASK_FAMILIES, Task, make_task

__all__ = [
    "SIGNALS", "Always", "And", "Component", "Eventually", "F", "Formula", "G", "NormBall", "Not", "Or",
    "Predicate", "TrueFormula", "U", "Until", "norm_ball", "FragmentError", "FunnelSchedule", "FunnelSegment",
    "compile_funnels", "fragment_tasks", "paper_funnel_schedule", "REWARD_MODES", "OnlineMonitor", "RobustnessReward",
    "WindowedValue",
    "ConstraintCost", "hard_constraints", "STLParseError", "parse", "EVAL_SEED_START", "LIFT_HEIGHTS",
    "PAPER_FORMULA", "TASK_FAMILIES", "Task", "make_task",
]
