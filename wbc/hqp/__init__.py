"""The HQP back-end: the stack as a strict cascade of QPs (see ``wbc.hqp.cascade``)."""

from wbc.hqp.cascade import LEVEL_METRICS, HierarchicalQP, LevelReport, QPSolution, stack_level_name
from wbc.hqp.qp import SOLVERS

__all__ = ["LEVEL_METRICS", "SOLVERS", "HierarchicalQP", "LevelReport", "QPSolution", "stack_level_name"]
