"""Hand variant folders written by ``tipcast hand`` (any base: builtin, Menagerie MJCF, SimLab or HORA URDF),
evaluated exactly as written (``tipcast eval --hand PATH``).

A folder qualifies when it carries tipcast's ownership marker of kind ``hand variant`` and every file in it is
the one tipcast wrote (same sha256 as listed in the marker), with ``manifest.json`` (the fingertip spec) and
``hand.xml`` (the MJCF the evaluation loads, meshes relative to the folder). Its :class:`HandRef` carries a
digest of every file, which enters the grid's configuration hash: ``--resume`` never mixes hand files, and a
worker refuses a folder that changed after the grid was configured.
"""

from __future__ import annotations

import functools
import hashlib
import json
import os
import re
from dataclasses import dataclass
from pathlib import Path

import mujoco

import fingertips as ft
from hand_models.variant import KIND as VARIANT_KIND
from hand_models.variant import MANIFEST_NAME, MJCF_NAME

from ..errors import EvalError, opt

#: Kind of folder (ownership marker) that ``tipcast hand`` writes (hand_models.variant.KIND).
VALID = f"a variant folder written by tipcast hand ({MJCF_NAME}, {MANIFEST_NAME}, .tipcast marker)"


@dataclass(frozen=True)
class HandRef:
    """One ``--hand`` folder: the grid's fingertip entry ``tip`` it serves (a name), the folder (absolute path),
    the variant and base names from its manifest and ``digest``: sha256 over every file it holds."""

    tip: str
    folder: str
    variant: str
    base: str
    digest: str

    @property
    def mjcf(self) -> Path:
        return Path(self.folder) / MJCF_NAME

    def to_dict(self) -> dict:
        return {
            "tip": self.tip,
            "folder": self.folder,
            "variant": self.variant,
            "base": self.base,
            "digest": self.digest,
        }

    @staticmethod
    def from_dict(d: dict) -> HandRef:
        return HandRef(d["tip"], d["folder"], d["variant"], d["base"], d["digest"])

    def mjspec(self) -> mujoco.MjSpec:
        """A fresh copy of the folder's ``hand.xml`` as an MjSpec (EvalError if the folder changed since the
        grid was configured)."""
        return _load(self.folder, self.digest).copy()


def is_variant_folder(path) -> bool:
    """Whether ``path`` names a folder that claims to be a ``tipcast hand`` variant (holds a manifest and no
    fingertip design): the fingertip grammar then reads it with :func:`hand_ref`, which checks it."""
    try:
        p = Path(str(path))
        return os.path.isdir(p) and os.path.lexists(p / MANIFEST_NAME) and not os.path.lexists(p / "design.json")
    except (OSError, ValueError):
        return False


def folder_digest(folder: Path) -> str:
    """sha256 of the listing (relative path, sha256) of every file under ``folder`` but the marker."""
    from fingertips.common.paths import marker_bytes

    return hashlib.sha256(marker_bytes(folder, VARIANT_KIND)).hexdigest()


def hand_ref(path, what: str = "hand") -> tuple[HandRef, ft.FingertipSpec]:
    """Check ``path`` is a tipcast hand variant folder (see the module docstring) and load its fingertip spec,
    renamed ``<variant>-<base>`` (``aligned-builtin``, ``kx30_ky5-right_hand``) so tables tell hands apart.
    Raises EvalError naming ``what``, the value and what is valid."""
    from fingertips.common import sha256_file
    from fingertips.common.paths import folder_entries, read_marker, shown

    what = opt(what)
    text = os.fspath(path)
    p = Path(text)
    if not text.strip():
        raise EvalError(f"{what} = {text!r} is empty; valid: {VALID}")
    if not os.path.isdir(p):
        state = "does not exist" if not os.path.lexists(p) else "is not a folder"
        raise EvalError(f"{what} = {shown(text)} {state}; valid: {VALID}")
    doc = read_marker(p)
    if doc is None:
        raise EvalError(f"{what} = {shown(text)} is not a tipcast hand variant (no .tipcast marker); valid: {VALID}")
    if doc["tipcast"] != VARIANT_KIND:
        raise EvalError(
            f"{what} = {shown(text)} holds a tipcast {shown(doc['tipcast'], 40)}, not a hand variant; valid: {VALID}"
        )
    try:
        files, other = folder_entries(p)
        changed = other + [rel for rel, f in files.items() if doc["files"].get(rel) != sha256_file(f)]
        missing = [rel for rel in doc["files"] if rel not in files]
    except OSError as exc:
        raise EvalError(f"{what} = {shown(text)} cannot be read ({exc.strerror}); valid: {VALID}") from None
    if changed or missing:
        names = sorted(changed + missing)
        raise EvalError(
            f"{what} = {shown(text)} changed since tipcast wrote it ({', '.join(names[:3])}"
            f"{' and more' if len(names) > 3 else ''}); valid: {VALID}, unchanged (write it again)"
        )
    if MJCF_NAME not in files or MANIFEST_NAME not in files:
        raise EvalError(f"{what} = {shown(text)} lacks {MJCF_NAME} or {MANIFEST_NAME}; valid: {VALID}")
    try:
        man = json.loads((p / MANIFEST_NAME).read_bytes().decode("utf-8"))
        spec = ft.FingertipSpec.from_dict(man["fingertip"])
        variant, base = str(man["variant"]), str(man["base"]["name"])
    except ft.FingertipError as exc:  # a field of the wrong type or out of range, named
        raise EvalError(
            f"{what} = {shown(text)}: manifest.json holds an invalid fingertip: {' '.join(str(exc).split())}; "
            f"valid: {VALID}"
        ) from None
    except (ValueError, KeyError, TypeError) as exc:
        raise EvalError(
            f"{what} = {shown(text)}: {MANIFEST_NAME} is not a tipcast variant manifest "
            f"({type(exc).__name__}); valid: {VALID}"
        ) from None
    name = re.sub(r"[^A-Za-z0-9_.+-]", "_", f"{variant}-{base}")
    ref = HandRef(name, str(p.resolve()), variant, base, folder_digest(p))
    try:
        _load(ref.folder, ref.digest)
    except EvalError:
        raise
    except Exception as exc:  # noqa: BLE001 - MuJoCo's own parse / compile errors
        raise EvalError(
            f"{what} = {shown(text)}: {MJCF_NAME} does not load in MuJoCo: {' '.join(str(exc).split())[:200]}"
            f"; valid: {VALID}"
        ) from None
    return ref, spec.with_(name=name)


@functools.lru_cache(maxsize=16)
def _load(folder: str, digest: str) -> mujoco.MjSpec:
    """The folder's hand.xml, compiled once per process; refuses a folder whose files changed."""
    p = Path(folder)
    if not os.path.isdir(p) or folder_digest(p) != digest:
        raise EvalError(
            f"⟦hand⟧ = {folder!r} changed since the evaluation was configured; valid: the same files "
            "for the whole run (choose another ⟦out⟧ for new files)"
        )
    spec = mujoco.MjSpec.from_file(str(p / MJCF_NAME))
    spec.compile()
    return spec
