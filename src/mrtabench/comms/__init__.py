"""Communication: loss models (plugins) and the bus that applies them per directed copy."""

from .bus import ALLOC, INTENT, STATE, Bus, Delivery, IntentMessage, StateMessage
from .models import (LOSS_MODELS, Bernoulli, GilbertElliott, Ideal, LossModel, Rayleigh,
                     parse_channel, register_loss_model)

__all__ = [
    "ALLOC", "INTENT", "STATE", "Bernoulli", "Bus", "Delivery", "GilbertElliott", "Ideal",
    "IntentMessage", "LOSS_MODELS", "LossModel", "Rayleigh", "StateMessage", "parse_channel",
    "register_loss_model",
]
