"""haptic-drake: identify objects by touch with a simulated Barrett hand in Drake."""

__version__ = "0.1.0"
