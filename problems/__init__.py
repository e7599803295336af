"""Declarative problem definitions with their exact solutions."""
from .bridle import MooringBridle
from .catenary import Catenary
from .falling_chain import FallingChain
from .mooring_line import MooringLine
from .mooring_network import MooringNetwork
from .released_cable import ReleasedCable
from .rotating_circle import RotatingCircle
from .rotating_straight import RotatingStraight
from .spread_mooring import SpreadMooring
from .taut_string import TautString
from .tethered_mass import TetheredMass
from .whirling_rope import WhirlingRope

__all__ = ["RotatingStraight", "RotatingCircle", "Catenary", "TautString", "TetheredMass", "WhirlingRope", "FallingChain",
           "MooringLine", "MooringBridle", "MooringNetwork", "ReleasedCable", "SpreadMooring"]
