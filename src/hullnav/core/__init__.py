"""The public numeric API: camera model and DOP, convex hull, selection, pose estimation, errors.

A thin layer over the compiled C++ core (``hullnav._core``).  Imports nothing else of hullnav.
"""
