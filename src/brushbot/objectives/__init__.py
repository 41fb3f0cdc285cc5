"""Objectives: per-image losses and the rewards built from them (shared by planners and learning)."""
