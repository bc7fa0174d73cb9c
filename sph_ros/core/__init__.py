"""sph_ros.core: the 2-D SPH simulation (numpy + numba only; no ROS, no rerun)."""
from .body_checks import BodyState
from .body_program import TwistProgram
from .body_spec import BodySpec
from .config import SimConfig
from .scenes import SCENES, scene_parameters
from .simulation import (ContainerClampWarning, Interaction, ResizeResult, Simulation,
                         SimulationDiverged)

__all__ = ["SimConfig", "Simulation", "SimulationDiverged", "ContainerClampWarning",
           "ResizeResult", "Interaction", "SCENES", "scene_parameters", "BodySpec", "BodyState",
           "TwistProgram"]
