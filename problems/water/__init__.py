"""The water domain: what mooring lines need beyond the generic framework.

- :mod:`.waves`, :mod:`.sea_state`: linear wave kinematics (regular, JONSWAP, MoorDyn's
  components), and the sea-state keys of the mooring problems;
- :mod:`.seabed`, :mod:`.hydrodynamics`, :mod:`.axial_damping`: the environment's loads
  (a seabed with friction, a current and waves, Morison drag, added mass, the waves' push,
  buoyancy, point drag) and a
  line's internal damping, each with its numpy route and its compiled kernel (the tests hold
  the one to the other and both to finite differences);
- :mod:`.catenaries`: the closed-form catenaries (elastic, with the seabed, in segments);
- :mod:`.line_types`: line types and the MoorPy/MoorDyn input schema, checked at the boundary;
- :mod:`.scene`: a line's and a point's loads in a scene (MoorDyn's line and point models);
- :mod:`.network`: lines joined at points: the node layout, the closed-form balance;
- :mod:`.statics`: stiff lines by continuation, the start at rest in water;
- :mod:`.vessel`: the vessel as one rigid body (six motions, the points it carries) and its
  mooring stiffness;
- :mod:`.moordyn`, :mod:`.moorpy_yaml`, :mod:`.system_files`: MoorDyn's input and output
  files, MoorPy's YAML, and a system's file made a network.

The mooring problems (``mooring-line``, ``mooring-bridle``, ``mooring-network``,
``spread-mooring``) are declarations over it.
"""
from .axial_damping import AxialDamping
from .catenaries import CatenarySolution, elastic_catenary, inextensible_profile, segmented_catenary
from .hydrodynamics import (AddedMass, Buoyancy, Current, EmergedBuoyancy, MorisonDrag, PointDrag, PointWaveInertia,
                            WaveInertia)
from .seabed import Seabed
from .waves import Sea

__all__ = ["AxialDamping", "CatenarySolution", "elastic_catenary", "inextensible_profile", "segmented_catenary",
           "AddedMass", "Buoyancy", "Current", "EmergedBuoyancy", "MorisonDrag", "PointDrag", "PointWaveInertia",
           "WaveInertia", "Seabed", "Sea"]
