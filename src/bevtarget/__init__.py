"""bevtarget: target setting for battery-electric vehicles."""

__version__ = "0.1.0"
MODEL_VERSION = "1"
