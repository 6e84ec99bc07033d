"""The paper's Table 1 sensor (Ning, Zhang & Wang 2019): the one place Python writes its numbers.

``hullnav.Camera.paper()`` (the C++ ``Camera::paper()``) is the same camera, built from these
numbers in the core; ``tests/test_model.py`` checks that the two agree.  Configurations (campaign
``camera.preset = "paper"``, the validation, approach and demo scenarios, the CLI's defaults) read
their defaults from here.
"""

from __future__ import annotations

#: focal length [mm], pixel pitch [um], image size [px]
PAPER_SENSOR = {"focal_mm": 3.8, "pixel_um": 8.9, "width": 1280, "height": 768}
