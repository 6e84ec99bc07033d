"""Studies: the paper's reproduction, the DOP validation, the approach sequence, the demo.

Each is numbers only (no figures, no CLI); they use core, image and the campaign engine.
"""
