"""rrg: Relatively Robust Grasping (Hsiao, MIT 2009) as a command-line pipeline."""

__version__ = "0.1.0"
