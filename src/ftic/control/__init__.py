"""Control laws: super-twisting term, mode laws, continuity term, the multi-modal controller."""

from ftic.control.admittance import AdmittanceModel
from ftic.control.continuity import Continuity, settling_time
from ftic.control.modes import (
    ActiveInteraction,
    Mode,
    ModeLaw,
    PassiveTracking,
    PostureStop,
    SafetyStop,
)
from ftic.control.multimodal import MultiModalController, Switch
from ftic.control.super_twisting import SuperTwisting
from ftic.robot.angles import AngleMap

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
