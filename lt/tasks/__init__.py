"""Tasks for the laser tracker: the welding arm that carries the SMR, the beam-pointing
geometry, the tracker's measurement model, reference generators, the floor
disturbance and the check that a reference lies inside a robot's workspace (paper
sections 2, 3.1, 4.2 and 6.4.1).

Importing the package imports its submodules to bind these names; nothing runs at import
time beyond that (the compiled kernels compile on first call).
"""

from lt.tasks.arm_plant import ArmPlant
from lt.tasks.arm_sim import (
    ArmTrajectory,
    arm_controller,
    simulate_arm,
    smr_trajectory,
)
from lt.tasks.disturbance import Disturbance, disturbance_from_config
from lt.tasks.feasibility import Feasibility, check_feasibility
from lt.tasks.measurement import (
    TrackerNoise,
    cartesian_from_spherical,
    measure,
    noise_from_config,
    spherical_from_cartesian,
)
from lt.tasks.pointing import (
    beam_direction,
    beam_origin,
    miss_distance,
    miss_distance_pose,
    pointing_angles,
    pointing_angles_path,
    pointing_rates,
)
from lt.tasks.references import (
    EULER_NAMES,
    POSE6_NAMES,
    TASKS,
    Reference,
    make_reference,
    task_from_config,
)
from lt.tasks.serial_arm import ArmConfig, ArmDrift, arm_from_config

__all__ = [
    "ArmConfig",
    "ArmDrift",
    "ArmPlant",
    "ArmTrajectory",
    "Disturbance",
    "EULER_NAMES",
    "Feasibility",
    "POSE6_NAMES",
    "Reference",
    "TASKS",
    "TrackerNoise",
    "arm_controller",
    "arm_from_config",
    "beam_direction",
    "beam_origin",
    "cartesian_from_spherical",
    "check_feasibility",
    "disturbance_from_config",
    "make_reference",
    "measure",
    "miss_distance",
    "miss_distance_pose",
    "noise_from_config",
    "pointing_angles",
    "pointing_angles_path",
    "pointing_rates",
    "simulate_arm",
    "smr_trajectory",
    "spherical_from_cartesian",
    "task_from_config",
]
