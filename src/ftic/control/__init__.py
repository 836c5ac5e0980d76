"""Control laws: super-twisting term, mode laws, continuity term, the multi-modal controller."""

from .admittance import AdmittanceModel
from .angles import AngleMap
from .continuity import Continuity, settling_time
from .modes import ActiveInteraction, Mode, ModeLaw, PassiveTracking, PostureStop, SafetyStop
from .multimodal import MultiModalController, Switch
from .super_twisting import SuperTwisting

__all__ = [
    "ActiveInteraction",
    "AdmittanceModel",
    "AngleMap",
    "Continuity",
    "Mode",
    "ModeLaw",
    "MultiModalController",
    "PassiveTracking",
    "PostureStop",
    "SafetyStop",
    "SuperTwisting",
    "Switch",
    "settling_time",
]
