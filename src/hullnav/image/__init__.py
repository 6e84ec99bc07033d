"""The image front-end: outlier rejection, image-to-pose pipeline, rendering/feature detection.

Built on :mod:`hullnav.core` only.
"""
