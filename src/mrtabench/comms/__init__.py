"""Communication: loss models (plugins) and the bus that applies them per directed copy."""

from .bus import ALLOC, INTENT, STATE, Bus, Delivery, IntentMessage, StateMessage
from .channel import ChannelSpec, channel_label, parse_channel
from .models import LOSS_MODELS, Bernoulli, GilbertElliott, Ideal, LossModel, Rayleigh, register_loss_model

__all__ = [
    "ALLOC", "INTENT", "STATE", "Bernoulli", "Bus", "ChannelSpec", "channel_label", "Delivery", "GilbertElliott", "Ideal",
    "IntentMessage", "LOSS_MODELS", "LossModel", "Rayleigh", "StateMessage", "parse_channel",
    "register_loss_model",
]
