"""Rendering episodes: the render copy of a scene (:mod:`.render_scene`), cameras (:mod:`.render_view`),
frames (:mod:`.render_frames`), the overlay (:mod:`.overlay`, :mod:`.palette`) and videos (:mod:`.video`).
"""
