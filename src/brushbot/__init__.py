"""brushbot: photos to human-like brush-stroke plans, painted on screen or by a robot arm."""

__version__ = "0.1.0"
