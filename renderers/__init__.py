"""Consumers that draw (installed as ``fapstream.renderers``): ``spline_rig`` (our
spline-deformation face rendered offscreen with pyrender) and ``cartoon2d`` (a 2D
warp of a picture). Each imports its heavy dependencies itself."""
