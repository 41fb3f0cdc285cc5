"""robot layer: paint a strokes plan with a TinkerKit Braccio (or its simulator).

kinematics · calibration · compiler (strokes → moves) · protocol · transport · runner + journal ·
sim/ (a protocol-compatible simulated arm behind ``sim://`` URLs) · firmware/ (AVR C).
"""
