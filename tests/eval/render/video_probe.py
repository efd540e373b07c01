"""Child-process probe for tests/eval/render/test_video.py: renders short episodes offscreen (MUJOCO_GL set by the
caller) and prints one JSON line of measurements. Not a test module itself (no test_ prefix)."""

from __future__ import annotations

import json
import sys
import time

import mujoco
import numpy as np

from eval.policies import load_policy
from eval.render.render_frames import FrameRenderer, FrameSettings
from eval.render.render_scene import SceneLook, render_model
from eval.sim.canonical import canonical_grasp
from eval.sim.episode import EpisodeSpec
from eval.sim.objects import PRESET_OBJECTS
from eval.sim.runner import run_episode
from eval.sim.scene import Scene


def mad(a: np.ndarray, b: np.ndarray) -> float:
    """Mean absolute pixel difference (grey levels 0..255)."""
    return float(np.mean(np.abs(a.astype(float) - b.astype(float))))


def teal_pixels(img: np.ndarray) -> int:
    """Pixels of the designed patch's teal (PATCH_RGBA), also seen through the see-through object: green and
    blue alike and well above red."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(np.sum((g - r > 50) & (b - r > 50) & (np.abs(g - b) < 0.2 * g)))


def contact_pixels(img: np.ndarray) -> int:
    """Pixels of the contact discs' red (CONTACT_POINT_RGBA), also through the object: red far above green and
    blue."""
    r, g, b = (img[..., k].astype(int) for k in range(3))
    return int(np.sum((r > 150) & (r - g > 110) & (r - b > 100)))


def contact_view(cap_s: float, width: int, height: int) -> dict:
    """The aligned tip turning the can palm up: per frame, teal and contact-red pixel counts in the default
    ``pads`` view and in the ``palm`` view (both drawn side by side in one renderer)."""
    obj = PRESET_OBJECTS["cylinder"]
    scene = Scene.create("aligned", obj, 0.0)
    grasp = canonical_grasp(scene)
    settings = FrameSettings(width_px=width, height_px=height, views=("pads", "palm"))
    assert FrameSettings().views == ("pads",)
    fr = FrameRenderer(render_model("aligned", obj, 0.0), settings)
    res = run_episode(scene, load_policy("builtin"), grasp, 7, EpisodeSpec(cap_s=cap_s), renderer=fr)
    fr.close()
    out = {"turns": res.summary["rot_turns"], "n_frames": len(res.frames)}
    for k, name in enumerate(("pads", "palm")):
        views = [f[:, k * width : (k + 1) * width] for f in res.frames]
        out[name] = {"teal": [teal_pixels(v) for v in views], "contact": [contact_pixels(v) for v in views]}
    return out


def main(cap_s: float, width: int, height: int) -> dict:
    obj = PRESET_OBJECTS["cylinder"]
    scene = Scene.create("stock", obj, 0.0)
    grasp = canonical_grasp(scene)
    spec = EpisodeSpec(cap_s=cap_s)
    settings = FrameSettings(width_px=width, height_px=height, views=("palm",))
    out = {}
    for name in ("builtin", "hold"):
        policy = load_policy(name)
        plain = run_episode(scene, policy, grasp, 7, spec)
        fr = FrameRenderer(render_model("stock", obj, 0.0), settings)
        t0 = time.perf_counter()
        shown = run_episode(scene, policy, grasp, 7, spec, renderer=fr)
        dt = time.perf_counter() - t0
        fr.close()
        frames = shown.frames
        out[name] = {
            "same_summary": plain.summary == shown.summary,
            "turns": plain.summary["rot_turns"],
            "n_frames": len(frames),
            "n_steps": len(plain.t),
            "diff_first_last": mad(frames[0], frames[-1]),
            "ms_per_frame": 1e3 * dt / len(frames),
        }
        if name == "builtin":
            again = FrameRenderer(render_model("stock", obj, 0.0), settings)
            rerun = run_episode(scene, policy, grasp, 7, spec, renderer=again)
            again.close()
            out[name]["deterministic"] = all(np.array_equal(a, b) for a, b in zip(frames, rerun.frames))
    # the markings: the object turned 30 deg about its own axis, the hand unchanged
    d = mujoco.MjData(scene.model)
    scene.set_state(d, np.asarray(grasp.q), np.asarray(grasp.obj_pos), np.asarray(grasp.obj_quat))
    for marked in (True, False):
        fr = FrameRenderer(render_model("stock", obj, 0.0, look=SceneLook(markings=marked)), settings)
        a = fr(scene.model, d).copy()
        q = d.qpos[scene.obj_qadr + 3 : scene.obj_qadr + 7].copy()
        turn = np.zeros(4)
        mujoco.mju_axisAngle2Quat(turn, np.array([0.0, 0.0, 1.0]), np.radians(30.0))  # the cylinder's axis (z)
        d2 = mujoco.MjData(scene.model)
        d2.qpos[:] = d.qpos
        mujoco.mju_mulQuat(d2.qpos[scene.obj_qadr + 3 : scene.obj_qadr + 7], q, turn)
        mujoco.mj_forward(scene.model, d2)
        b = fr(scene.model, d2)
        fr.close()
        out["turned_marked" if marked else "turned_plain"] = mad(a, b)
    out["contact_view"] = contact_view(cap_s, width, height)
    return out


if __name__ == "__main__":
    print(json.dumps(main(float(sys.argv[1]), int(sys.argv[2]), int(sys.argv[3]))))
