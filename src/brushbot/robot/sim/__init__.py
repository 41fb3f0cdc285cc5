"""A simulated Braccio: the firmware's protocol, servo maths and FK, painting into a PNG.

Reach it as a pyserial URL: ``sim://[name]?png=out.png&faults=...`` (see ``protocol_sim``).
"""
