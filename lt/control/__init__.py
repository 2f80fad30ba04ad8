"""Controllers for the laser-tracker robots (paper section 5).

``lt.control.make(name, robot, **overrides)`` builds PID, SMC, F-PD, F-SMC or the
computed-torque baseline from ``conf/ctrl/<name>.yaml``; ``lt.control.fuzzy`` is the
exact, compiled Mamdani engine the fuzzy schemes use.
"""

from lt.control.base import ActuatorOutput, Controller
from lt.control.registry import CONTROLLERS, available, from_config, load_rules, make, resolve_config

__all__ = ["make", "from_config", "resolve_config", "available", "load_rules", "Controller", "ActuatorOutput", "CONTROLLERS"]
