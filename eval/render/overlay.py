"""Text and legend overlays drawn into rendered frames, and time-lapse strips (Pillow; no GL needed).

Everything is drawn with one bundled font (matplotlib's DejaVu Sans), so frames are identical on every machine
with the same package versions. Images are uint8 RGB arrays (height, width, 3).
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from .palette import CONTACT_FORCE_RGBA, CONTACT_POINT_RGBA, PATCH_RGBA

PANEL_RGBA = (255, 255, 255)
PANEL_ALPHA = 200  # of 255
TEXT_RGB = (20, 20, 24)
END_RGB = {
    "timeout": (30, 110, 40),
    "fell": (170, 30, 30),
    "displaced": (170, 90, 10),
    "unstable": (120, 30, 140),
    "no_grasp": (90, 90, 90),
}


@dataclass(frozen=True)
class FrameInfo:
    """What the overlay shows for one frame: time (s since the policy started), cumulative turns about the task
    axis, grasp quality q = lambda_min(G G^T) (:mod:`eval.sim.quality`: unit contact forces, contact positions
    in m, so q is in m^2 whenever it is below the force block's K; shown in mm^2), the fingers whose tips touch
    the object (``touching``; None: not recorded), and on the last frames the termination reason."""

    t: float
    turns: float
    quality: float
    ended: str | None = None
    touching: tuple[str, ...] | None = None
    replay: bool = False


@dataclass(frozen=True)
class Caption:
    """Constant text of an episode: ``title`` (fingertip, object, tilt, episode; empty: no title bar),
    ``gravity_px``: per view, the 2-D direction of gravity in its image (x right, y down; shorter than 1 when
    gravity has a component along the line of sight), the view labels, whether to draw the legend and
    the force arrow scale it states."""

    title: str
    gravity_px: tuple[tuple[float, float], ...] = ()
    views: tuple[str, ...] = ()
    legend: bool = True
    force_scale: str = ""


@functools.lru_cache(maxsize=16)
def font(size_px: int, bold: bool = False):
    """DejaVu Sans from matplotlib's data folder at ``size_px`` pixels (Pillow's default font otherwise)."""
    from PIL import ImageFont

    try:
        import matplotlib

        name = "DejaVuSans-Bold.ttf" if bold else "DejaVuSans.ttf"
        return ImageFont.truetype(str(matplotlib.get_data_path()) + "/fonts/ttf/" + name, size_px)
    except (ImportError, OSError):  # pragma: no cover
        return ImageFont.load_default()


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgba[:3])


class Overlay:
    """The episode overlay for frames of one size: title, view labels, legend and gravity arrow are drawn once
    (a translucent layer blended into each frame); time, turns and q are drawn per frame, and the termination
    banner when :attr:`FrameInfo.ended` is set. ``view_width``: width (px) of one view when the frame holds
    several side by side: title, numbers, legend and banner stay inside the first view, each view gets its
    label and gravity arrow, so the views can be cut apart (:func:`split_views`)."""

    def __init__(self, caption: Caption, width: int, height: int, view_width: int | None = None):
        from PIL import Image, ImageDraw

        self.caption, self.width, self.height = caption, int(width), int(height)
        vw = self.view_width = int(view_width or width)
        h, w = self.height, self.width
        fs = self.fs = max(8, int(round(min(h / 24, vw / 34))))
        f, fb = self.f, self.fb = font(fs), font(fs, bold=True)
        pad = self.pad = max(2, fs // 3)
        self.y0 = fs + 3 * pad if caption.title else pad
        widest = ("turns  +888.88", Q_WIDEST, "touch  ff mf rf th")
        self.box_w = int(max(f.getlength(s) for s in widest) + 2 * pad) + 1
        self.box_h = 4 * (fs + pad) + pad
        layer = Image.new("RGBA", (w, h), (0, 0, 0, 0))
        dr = ImageDraw.Draw(layer)
        panel = PANEL_RGBA + (PANEL_ALPHA,)
        if caption.title:  # title, numbers and legend stay inside the first view (views can be split apart)
            dr.rectangle([0, 0, vw - 1, fs + 2 * pad], fill=panel)
            dr.text((pad, pad), _fit(caption.title, fb, vw - 2 * pad), font=fb, fill=TEXT_RGB + (255,))
        for k, label in enumerate(caption.views):
            if label:
                tw = f.getlength(label)
                dr.text(
                    (k * vw + vw - tw - pad, self.y0),
                    label,
                    font=f,
                    fill=TEXT_RGB + (255,),
                    stroke_width=2,
                    stroke_fill=(255, 255, 255, 255),
                )
        for k, g in enumerate(caption.gravity_px):
            _gravity(dr, g, (k * vw + vw - 2.2 * fs - pad, self.y0 + (3.6 if caption.views else 2.0) * fs), 1.4 * fs, f)
        if caption.legend:
            items = _legend_items(caption.force_scale)
            lw = sum(fs + pad + f.getlength(s) + 3 * pad for _, s in items)
            if lw > vw - pad:  # a narrow view: the short legend
                items = _legend_items("", short=True)
                lw = sum(fs + pad + f.getlength(s) + 3 * pad for _, s in items)
            dr.rectangle([0, h - fs - 3 * pad, lw + pad, h], fill=panel)
            x, y = pad, h - fs - 2 * pad
            for rgb, label in items:
                dr.rectangle([x, y + 1, x + fs - 2, y + fs - 1], fill=rgb + (255,))
                dr.text((x + fs + pad, y - 1), label, font=f, fill=TEXT_RGB + (255,))
                x += fs + pad + f.getlength(label) + 3 * pad
        rgba = np.asarray(layer).reshape(-1, 4).astype(np.float32) / 255.0
        self._where = np.flatnonzero(rgba[:, 3] > 0)  # the static layer's pixels (flat indices)
        a = rgba[self._where, 3:4]
        self._keep = 1.0 - a
        self._add = rgba[self._where, :3] * a * 255.0 + 0.5
        shade = np.float32(1.0 - PANEL_ALPHA / 255.0)
        self._box_shade, self._box_add = shade, np.float32(PANEL_ALPHA + 0.5)

    def __call__(self, image: np.ndarray, info: FrameInfo) -> np.ndarray:
        from PIL import Image, ImageDraw

        arr = np.array(image[..., :3], dtype=np.uint8, copy=True)
        if arr.shape[:2] != (self.height, self.width):
            raise ValueError(
                f"frame is {arr.shape[1]} x {arr.shape[0]} px; the overlay was made for {self.width} x {self.height} px"
            )
        flat = arr.reshape(-1, 3)
        flat[self._where] = (flat[self._where] * self._keep + self._add).astype(np.uint8)
        fs, pad, y0 = self.fs, self.pad, self.y0
        box = arr[y0 : y0 + self.box_h, : self.box_w]
        box[:] = (box * self._box_shade + self._box_add).astype(np.uint8)
        small = Image.fromarray(box)
        dr = ImageDraw.Draw(small)
        lines = (f"t  {info.t:6.2f} s", f"turns  {info.turns:+6.2f}", quality_text(info.quality), touching_text(info))
        for i, s in enumerate(lines):
            dr.text((pad, pad + i * (fs + pad)), s, font=self.f, fill=TEXT_RGB)
        arr[y0 : y0 + self.box_h, : self.box_w] = np.asarray(small)
        if info.replay:
            img = Image.fromarray(arr)
            dr = ImageDraw.Draw(img)
            msg = "REPLAY: not an episode of the journal"
            tw = self.fb.getlength(msg)
            yr = self.height - 2 * (fs + 3 * pad)
            dr.rectangle([self.view_width - tw - 3 * pad, yr, self.view_width - 1, yr + fs + 2 * pad], fill=REPLAY_RGB)
            dr.text((self.view_width - tw - 2 * pad, yr + pad), msg, font=self.fb, fill=(255, 255, 255))
            arr = np.asarray(img).copy()
        if info.ended:
            img = Image.fromarray(arr)
            dr = ImageDraw.Draw(img)
            msg = f"ended: {info.ended} at {info.t:.2f} s, {info.turns:+.2f} turns"
            vw, fb = self.view_width, self.fb
            tw = fb.getlength(msg)
            yb = self.height // 2 - fs
            dr.rectangle(
                [(vw - tw) / 2 - 2 * pad, yb - pad, (vw + tw) / 2 + 2 * pad, yb + fs + 2 * pad],
                fill=END_RGB.get(info.ended, (60, 60, 60)),
            )
            dr.text(((vw - tw) / 2, yb), msg, font=fb, fill=(255, 255, 255))
            arr = np.asarray(img)
        return arr


#: The widest q line (sizes the numbers box).
Q_WIDEST = "q  88888 mm\u00b2"
REPLAY_RGB = (150, 20, 20)


def quality_text(q: float) -> str:
    """The overlay's q line: lambda_min(G G^T) in mm^2 (q in m^2 times 1e6), ``0`` when G is rank-deficient
    (fewer than three contacts, or contacts in a line: some wrench is not resisted)."""
    if not np.isfinite(q) or q < 1e-12:
        return "q  0 mm\u00b2"
    v = q * 1e6
    return f"q  {v:.0f} mm\u00b2" if v >= 9.95 else f"q  {v:.2g} mm\u00b2"


def touching_text(info: FrameInfo) -> str:
    """The overlay's contact line: which fingertips touch the object (``-`` where none)."""
    if info.touching is None:
        return ""
    return "touch  " + (" ".join(info.touching) if info.touching else "-")


def draw_overlay(image: np.ndarray, info: FrameInfo, caption: Caption, view_width: int | None = None) -> np.ndarray:
    """A copy of ``image`` with the episode overlay (see :class:`Overlay`; build one Overlay for many frames)."""
    return Overlay(caption, image.shape[1], image.shape[0], view_width)(image, info)


def _fit(text: str, f, width: float) -> str:
    """``text``, cut short with an ellipsis to fit ``width`` px in font ``f``."""
    if f.getlength(text) <= width:
        return text
    while text and f.getlength(text + "\u2026") > width:
        text = text[:-1]
    return text + "\u2026"


def _gravity(dr, g, centre, radius, f) -> None:
    cx, cy = centre
    dr.ellipse(
        [cx - radius, cy - radius, cx + radius, cy + radius],
        fill=PANEL_RGBA + (PANEL_ALPHA,),
        outline=(90, 90, 90, 255),
    )
    gx, gy = g
    n = max(1e-9, (gx * gx + gy * gy) ** 0.5)
    ex, ey = cx + 0.75 * radius * gx / max(n, 1.0), cy + 0.75 * radius * gy / max(n, 1.0)
    sx, sy = cx - 0.55 * radius * gx / max(n, 1.0), cy - 0.55 * radius * gy / max(n, 1.0)
    dr.line([sx, sy, ex, ey], fill=(40, 40, 40, 255), width=max(2, int(radius / 7)))
    if n > 0.15:  # arrow head (gravity not along the line of sight)
        ux, uy = gx / n, gy / n
        hl = 0.35 * radius
        dr.polygon(
            [
                (ex, ey),
                (ex - hl * ux + 0.5 * hl * uy, ey - hl * uy - 0.5 * hl * ux),
                (ex - hl * ux - 0.5 * hl * uy, ey - hl * uy + 0.5 * hl * ux),
            ],
            fill=(40, 40, 40, 255),
        )
    else:
        dr.ellipse([cx - 3, cy - 3, cx + 3, cy + 3], fill=(40, 40, 40, 255))
    dr.text((cx + radius * 0.45, cy - radius * 1.05), "g", font=f, fill=(40, 40, 40, 255))


def _legend_items(force_scale: str, short: bool = False) -> list[tuple[tuple[int, int, int], str]]:
    return [
        (_rgb(PATCH_RGBA), "patch" if short else "designed patch"),
        (_rgb(CONTACT_POINT_RGBA), "contact"),
        (_rgb(CONTACT_FORCE_RGBA), "force" + (f" ({force_scale})" if force_scale else "")),
    ]


def split_views(frame: np.ndarray, n_views: int) -> np.ndarray:
    """A frame of ``n_views`` views side by side re-arranged as the views one above the other."""
    if n_views <= 1:
        return frame
    return np.concatenate(np.split(frame, n_views, axis=1), axis=0)


def strip(
    frames: list[np.ndarray],
    labels: list[str] | None = None,
    gap_px: int = 4,
    title: str | None = None,
    note: str | None = None,
    background=(255, 255, 255),
) -> np.ndarray:
    """Frames side by side (all the same size) with ``gap_px`` white columns, an optional label under each
    frame, an optional title row above and a ``note`` (e.g. the legend) after the title: one row of a
    time-lapse figure."""
    from PIL import Image, ImageDraw

    h, w = frames[0].shape[:2]
    fs = max(10, min(28, int(round(w / 22))))
    n = len(frames)
    width = n * w + (n - 1) * gap_px
    fb, fr_ = font(fs, bold=True), font(fs)
    # the note goes after the title when both fit on one line, else on a line of its own
    one_line = not (title and note) or fb.getlength(title) + 2 * fs + fr_.getlength(note) + 8 <= width
    rows = (1 if (title or note) else 0) + (0 if one_line else 1)
    top = rows * (fs + 8)
    bottom = fs + 8 if labels else 0
    canvas = Image.new("RGB", (width, top + h + bottom), background)
    dr = ImageDraw.Draw(canvas)
    x, y = 4, 3
    if title:
        dr.text((x, y), title, font=fb, fill=TEXT_RGB)
        if one_line:
            x += fb.getlength(title) + 2 * fs
        else:
            y += fs + 8
    if note:
        dr.text((x, y), note, font=fr_, fill=TEXT_RGB)
    for k, fr in enumerate(frames):
        x = k * (w + gap_px)
        canvas.paste(Image.fromarray(np.ascontiguousarray(fr[..., :3])), (x, top))
        if labels:
            tw = dr.textlength(labels[k], font=font(fs))
            dr.text((x + (w - tw) / 2, top + h + 3), labels[k], font=font(fs), fill=TEXT_RGB)
    return np.asarray(canvas)


def title_row(title: str, note: str, width: int, frame_width: int) -> np.ndarray:
    """A white row ``width`` px wide holding ``title`` (bold) and ``note``, lettered like :func:`strip` for
    frames ``frame_width`` px wide."""
    from PIL import Image, ImageDraw

    fs = max(10, min(28, int(round(frame_width / 22))))
    fb = font(fs, bold=True)
    one_line = fb.getlength(title) + 2 * fs + font(fs).getlength(note) + 8 <= width
    canvas = Image.new("RGB", (int(width), (fs + 8) * (1 if one_line else 2)), (255, 255, 255))
    dr = ImageDraw.Draw(canvas)
    dr.text((4, 3), title, font=fb, fill=TEXT_RGB)
    if one_line:
        dr.text((4 + fb.getlength(title) + 2 * fs, 3), note, font=font(fs), fill=TEXT_RGB)
    else:
        dr.text((4, fs + 11), note, font=font(fs), fill=TEXT_RGB)
    return np.asarray(canvas)


#: What q is, in words (strip notes and docs).
Q_NOTE = "q = \u03bbmin(G G\u1d40), unit contact forces, mm\u00b2 (0: < 3 contacts or in a line)"


def legend_note(force_scale: str = "") -> str:
    """The legend as one line of text for figure titles."""
    return (
        "teal: designed patch · red: contact · magenta: contact force"
        + (f" ({force_scale})" if force_scale else "")
        + " · "
        + Q_NOTE
    )


def stack(rows: list[np.ndarray], gap_px: int = 6, background=(255, 255, 255)) -> np.ndarray:
    """Strips one above the other (left-aligned, padded to the widest)."""
    w = max(r.shape[1] for r in rows)
    h = sum(r.shape[0] for r in rows) + gap_px * (len(rows) - 1)
    out = np.full((h, w, 3), background, np.uint8)
    y = 0
    for r in rows:
        out[y : y + r.shape[0], : r.shape[1]] = r[..., :3]
        y += r.shape[0] + gap_px
    return out


def evenly_spaced(n_frames: int, n: int) -> list[int]:
    """``n`` frame indices spread evenly over ``n_frames`` frames, first and last included."""
    if n_frames <= 0:
        return []
    n = max(1, min(int(n), n_frames))
    if n == 1:
        return [n_frames - 1]
    return [int(round(i * (n_frames - 1) / (n - 1))) for i in range(n)]


def strip_title(tip: str, obj: str, tilt: float, index: int, grasp, summary: dict, origin: str) -> str:
    """The strip's header: the episode and, for the journal's episode, the journal's numbers (termination, turns,
    duration); otherwise "REPLAY" and the replay's own numbers, said to be not the journal's."""
    numbers = f"{summary['termination']}, {summary['rot_turns']:+.2f} turns in {summary['duration']:.1f} s"
    head = f"{tip} · {obj} · tilt {tilt:g}° · episode {index} (grasp {grasp})"
    if origin == "journal":
        return f"{head} · journal: {numbers}"
    why = "differs from the journal" if origin == "differs" else "not in the journal"
    return f"{head} · REPLAY ({why}): {numbers}"
