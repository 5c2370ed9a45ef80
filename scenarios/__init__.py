"""hqp.scenarios: the exercises as runnable missions (docs/running.md, docs/scenario-format.md).

>>> from hqp import scenarios
>>> scenarios.names()                            # the shipped scenario files
>>> result = scenarios.run("q6", solver="icat", duration=2.0)
>>> result.passed, result.criteria
"""

from .api import RunResult, run
from .spec import Scenario, ScenarioError, load, parse
from .spec import scenario_names as names

__all__ = ["RunResult", "Scenario", "ScenarioError", "load", "names", "parse", "run"]
