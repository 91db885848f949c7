"""mjinspect: describe MuJoCo tasks exactly, from the live model and env."""

__version__ = "0.1.0"
