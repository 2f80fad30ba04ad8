"""Controllers for the laser-tracker robots (paper section 5).

``lt.control.make(name, robot, **overrides)`` builds PID, SMC, F-PD, F-SMC or the
computed-torque baseline from ``conf/ctrl/<name>.yaml``. Every scheme runs through the
one compiled controller step ``lt.control.step``; ``lt.control.fuzzy`` holds the rule
bases of the fuzzy schemes and ``lt.control.fuzzy_inference`` their exact, compiled
Mamdani engine.
"""

from lt.control.base import ActuatorOutput, Controller
from lt.control.registry import CONTROLLERS, available, from_config, load_rules, make, resolve_config

__all__ = ["make", "from_config", "resolve_config", "available", "load_rules", "Controller", "ActuatorOutput", "CONTROLLERS"]
