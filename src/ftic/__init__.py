"""ftic: Finite-Time Interactive Control of robot arms (Yang & Sun, Sensors 2022) on Pinocchio.

Typical use::

    from ftic import load_scenario, build
    experiment = build(load_scenario("configs/paper_two_link.yaml"))
    result = experiment.run()
"""

from .control import Mode, MultiModalController
from .errors import ConfigError, FticError, RobotError, SimulationDiverged
from .experiment import Experiment, build
from .robot import Perturbation, Robot, load_robot
from .scenario import Scenario, load_scenario
from .simulation import Result, simulate

__version__ = "0.1.0"

__all__ = [
    "ConfigError",
    "Experiment",
    "FticError",
    "Mode",
    "MultiModalController",
    "Perturbation",
    "Result",
    "Robot",
    "RobotError",
    "Scenario",
    "SimulationDiverged",
    "build",
    "load_robot",
    "load_scenario",
    "simulate",
]
