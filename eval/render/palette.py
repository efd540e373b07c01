"""Colours (RGBA or RGB, 0..1) of rendered evaluation frames: the hand's (:mod:`hand_models.palette`: links dark
slate, fingertips silicone orange, designed patch teal, light-grey backdrop), the object painted in white and
blue sectors, contacts red with magenta force arrows. Plain constants, shared by the render copy
(:mod:`eval.render.render_scene`) and the overlay legend (:mod:`eval.render.overlay`)."""

from hand_models.palette import BACKDROP_RGB, LINK_RGBA, PATCH_RGBA, SKY_RGB, TIP_RGBA  # noqa: F401

OBJECT_RGB = ((0.93, 0.93, 0.90), (0.16, 0.36, 0.75))
CONTACT_POINT_RGBA = (0.90, 0.05, 0.10, 1.0)
CONTACT_FORCE_RGBA = (0.75, 0.10, 0.85, 1.0)
