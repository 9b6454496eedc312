"""ppsfda: closed-form forward displacement analysis of 3-PPS parallel mechanisms.

The octic and the back substitution are generated from the CGA derivation of
Huang, Ma and Su, Mech. Mach. Theory 137 (2019) 280-296 (see ``derive/``).
"""

from ppsfda_fast.api.solve import Pose, Solution, solve
from ppsfda_fast.model.mechanism import Mechanism, MechanismError, load_mechanism

__all__ = ["Mechanism", "MechanismError", "Pose", "Solution", "load_mechanism", "solve"]
