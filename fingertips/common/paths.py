"""Checks on the paths and names a user gives, shared by every command (stdlib only, no units).

Every check raises :class:`PathError` with one line naming the parameter, the value and what is valid,
*before* any work or any write, so a refused command leaves the disk as it was.

- :func:`check_name`: a design/variant name is one safe path component (it becomes a folder name).
- :func:`check_out_dir`: an output folder that exists as a folder or can be created, off /proc, /sys, /dev.
- :func:`check_in_file`: an input file that exists and is a regular file.
- Ownership: tipcast replaces only what it wrote itself. Every folder it writes whole carries a marker
  file :data:`MARKER` (canonical JSON: the kind of output and the sha256 of every file it wrote);
  :func:`check_replaceable` refuses a target that is a file or a symbolic link, that holds anything the
  marker does not list, a listed file that changed since, or a tipcast output of another kind.
  There is no ``--force``: move the files away or choose another folder.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
import stat
from pathlib import Path

#: Marker file in every folder tipcast writes whole (see :func:`marker_bytes`).
MARKER = ".tipcast"
#: Longest name (characters) of a design, variant or object.
NAME_MAX_CHARS = 64
_NAME_RE = re.compile(r"[A-Za-z0-9_][A-Za-z0-9_.+-]*")
#: Linux limits: bytes in one path component and in a whole path.
COMPONENT_MAX_BYTES = 255
PATH_MAX_BYTES = 4095
#: An output folder leaves room for the paths tipcast writes inside it.
OUT_MAX_BYTES = PATH_MAX_BYTES - 512
#: Pseudo file systems no output may go to (``/dev/shm`` is an ordinary tmpfs and allowed).
SYSTEM_ROOTS = ("/proc", "/sys", "/dev")
SYSTEM_ALLOWED = ("/dev/shm",)


class PathError(ValueError):
    """A path or name given by the user is unusable; one-line message, exit 2 in the CLI."""


def shown(value, limit: int = 80) -> str:
    """``repr`` of ``value`` cut to ``limit`` characters (long paths stay on one short line)."""
    text = repr(str(value)) if not isinstance(value, str) else repr(value)
    if len(text) > limit:
        text = f"{text[: limit // 2]}...{text[-limit // 4 :]} ({len(str(value))} characters)"
    return text


def check_name(name, what: str = "--name") -> str:
    """``name`` if it is one safe path component: 1 to 64 ASCII letters, digits, ``_ . + -``, not starting
    with ``.`` or ``-`` (so never ``.``, ``..``, a hidden file, a separator, a space or a control character)."""
    if not isinstance(name, str) or len(name) > NAME_MAX_CHARS or not _NAME_RE.fullmatch(name):
        raise PathError(
            f"{what} = {shown(name)} is not a safe folder name; valid: 1 to {NAME_MAX_CHARS} letters, "
            "digits, '_', '.', '+' or '-', not starting with '.' or '-'"
        )
    return name


def _check_length(text: str, what: str, limit: int = PATH_MAX_BYTES) -> None:
    raw = os.fsencode(text)
    longest = max((len(c) for c in raw.split(b"/")), default=0)
    if len(raw) > limit or longest > COMPONENT_MAX_BYTES:
        raise PathError(
            f"{what} = {shown(text)} is too long ({len(raw)} bytes, longest name {longest} bytes); "
            f"valid: at most {limit} bytes with names of at most {COMPONENT_MAX_BYTES} bytes"
        )


def _system_root(path: Path) -> str | None:
    """The pseudo file system ``path`` lies in (after resolving symbolic links), or None."""
    for p in {os.path.abspath(path), os.path.realpath(path)}:
        if any(p == a or p.startswith(a + "/") for a in SYSTEM_ALLOWED):
            continue
        for root in SYSTEM_ROOTS:
            if p == root or p.startswith(root + "/"):
                return root
    return None


def _existing_ancestor(path: Path) -> Path:
    p = Path(os.path.abspath(path))
    while not os.path.lexists(p) and p != p.parent:
        p = p.parent
    return p


def check_out_dir(path, what: str = "--out", must_exist: bool = False) -> Path:
    """``path`` as a Path if it can be an output folder: not empty, not too long, not under /proc, /sys or
    /dev, and either an existing writable folder or creatable (its nearest existing ancestor is a writable
    folder). ``must_exist``: it must already be a folder (``tipcast report``). Nothing is created."""
    text = os.fspath(path) if not isinstance(path, str) else path
    if not text.strip():
        raise PathError(f"{what} = {text!r} is empty; valid: a folder path")
    if "\0" in text:
        raise PathError(f"{what} = {shown(text)} contains a NUL byte; valid: a folder path")
    _check_length(text, what, OUT_MAX_BYTES)
    _check_length(os.path.abspath(text), what, OUT_MAX_BYTES)
    p = Path(text)
    root = _system_root(p)
    if root is not None:
        raise PathError(
            f"{what} = {shown(text)} is under {root}, a system folder; valid: a folder on an ordinary file system"
        )
    if os.path.lexists(p):
        if os.path.islink(p) and not os.path.exists(p):
            raise PathError(f"{what} = {shown(text)} is a broken symbolic link; valid: a folder")
        if not os.path.isdir(p):
            raise PathError(
                f"{what} = {shown(text)} is {_what_is(p)}, not a folder; valid: a folder (new or "
                "existing); tipcast never replaces a file"
            )
        if not os.access(p, os.W_OK | os.X_OK):
            raise PathError(f"{what} = {shown(text)} is not writable; valid: a folder you can write to")
        return p
    if must_exist:
        raise PathError(f"{what} = {shown(text)} does not exist; valid: an existing folder")
    anc = _existing_ancestor(p)
    if not os.path.isdir(anc):
        raise PathError(
            f"{what} = {shown(text)} lies under {shown(str(anc))}, which is {_what_is(anc)}; valid: "
            "a folder path whose parents are folders"
        )
    if not os.access(anc, os.W_OK | os.X_OK):
        raise PathError(
            f"{what} = {shown(text)} cannot be created: {shown(str(anc))} is not writable; valid: a "
            "folder you can write to"
        )
    return p


def check_out_file(path, what: str = "--out", suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` as a Path if it can be an output file: not empty, not too long, not under /proc, /sys or /dev,
    not a folder, with one of ``suffixes`` (lower case) if given, in an existing writable folder."""
    text = os.fspath(path) if not isinstance(path, str) else path
    if not text.strip() or "\0" in text:
        raise PathError(f"{what} = {shown(text)} is empty or has a NUL byte; valid: a file path")
    _check_length(text, what)
    p = Path(text)
    root = _system_root(p)
    if root is not None:
        raise PathError(
            f"{what} = {shown(text)} is under {root}, a system folder; valid: a file on an ordinary file system"
        )
    if os.path.isdir(p):
        raise PathError(f"{what} = {shown(text)} is a folder; valid: a file path")
    if suffixes and p.suffix.lower() not in suffixes:
        raise PathError(f"{what} = {shown(text)} has suffix {p.suffix!r}; valid: {', '.join(suffixes)}")
    parent = Path(os.path.abspath(p)).parent
    if not os.path.isdir(parent) or not os.access(parent, os.W_OK | os.X_OK):
        raise PathError(
            f"{what} = {shown(text)}: its folder {shown(str(parent))} does not exist or is not "
            "writable; valid: a file in a writable folder"
        )
    return p


def check_in_file(path, what: str, suffixes: tuple[str, ...] | None = None) -> Path:
    """``path`` as a Path if it is an existing regular file (with one of ``suffixes``, lower case, if given)."""
    text = os.fspath(path) if not isinstance(path, str) else path
    if not text.strip():
        raise PathError(f"{what} = {text!r} is empty; valid: a file path")
    _check_length(text, what)
    p = Path(text)
    if not os.path.lexists(p):
        raise PathError(f"{what} = {shown(text)} does not exist; valid: an existing file")
    if not os.path.isfile(p):
        raise PathError(f"{what} = {shown(text)} is {_what_is(p)}, not a file; valid: an existing file")
    if suffixes and p.suffix.lower() not in suffixes:
        raise PathError(f"{what} = {shown(text)} has suffix {p.suffix!r}; valid: {', '.join(suffixes)}")
    if not os.access(p, os.R_OK):
        raise PathError(f"{what} = {shown(text)} is not readable; valid: a file you can read")
    return p


def _what_is(p) -> str:
    try:
        mode = os.lstat(p).st_mode
    except OSError:
        return "unreadable"
    if stat.S_ISLNK(mode):
        return "a symbolic link" if os.path.exists(p) else "a broken symbolic link"
    if stat.S_ISDIR(mode):
        return "a folder"
    if stat.S_ISREG(mode):
        return "a file"
    if stat.S_ISCHR(mode) or stat.S_ISBLK(mode):
        return "a device"
    return "a special file"


# ---------------------------------------------------------------- ownership
def _sha256(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        for chunk in iter(lambda: fh.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def folder_entries(folder: Path) -> tuple[dict[str, Path], list[str]]:
    """(regular files by relative posix path, other entries: links, devices, ...) under ``folder``;
    the top-level marker is left out; folders themselves are not entries."""
    files: dict[str, Path] = {}
    other: list[str] = []
    for dirpath, dirnames, filenames in os.walk(folder):
        base = Path(dirpath)
        for name in sorted(dirnames):
            if os.path.islink(base / name):
                other.append((base / name).relative_to(folder).as_posix())
        for name in sorted(filenames):
            p = base / name
            rel = p.relative_to(folder).as_posix()
            if rel == MARKER:
                continue
            if os.path.islink(p) or not stat.S_ISREG(os.lstat(p).st_mode):
                other.append(rel)
            else:
                files[rel] = p
    return files, other


def _holds_anything(folder: Path) -> bool:
    """Whether ``folder`` holds anything but empty folders (stops at the first entry found)."""
    for dirpath, dirnames, filenames in os.walk(folder):
        if filenames or any(os.path.islink(Path(dirpath) / d) for d in dirnames):
            return True
    return False


def marker_bytes(folder, kind: str) -> bytes:
    """The marker of ``folder``: canonical JSON ``{"tipcast": kind, "files": {relative path: sha256}}``
    over every regular file under it (the top-level marker excluded). Deterministic for equal files."""
    files, _ = folder_entries(Path(folder))
    doc = {"files": {rel: _sha256(p) for rel, p in sorted(files.items())}, "tipcast": kind}
    return (json.dumps(doc, indent=2, sort_keys=True) + "\n").encode()


def write_marker(folder, kind: str) -> None:
    """Write ``folder/.tipcast`` for the files now in ``folder`` (call it last)."""
    (Path(folder) / MARKER).write_bytes(marker_bytes(folder, kind))


def read_marker(folder) -> dict | None:
    """The marker of ``folder`` as a dict, or None when it is missing or not a tipcast marker."""
    p = Path(folder) / MARKER
    try:
        if not stat.S_ISREG(os.lstat(p).st_mode):
            return None
        doc = json.loads(p.read_bytes().decode("utf-8"))
    except (OSError, ValueError):
        return None
    if not isinstance(doc, dict) or not isinstance(doc.get("tipcast"), str) or not isinstance(doc.get("files"), dict):
        return None
    return doc


def check_replaceable(target, kind: str, what: str = "--out") -> None:
    """Refuse (PathError) unless tipcast may replace ``target`` by a new ``kind`` folder: it does not exist,
    is an empty folder, or is a ``kind`` folder tipcast wrote whose files are all unchanged and listed."""
    target = Path(target)
    _check_length(os.fspath(target), what)
    if not os.path.lexists(target):
        return
    if os.path.islink(target) or not os.path.isdir(target):
        raise PathError(
            f"{what}: {shown(str(target))} is {_what_is(target)}, not a folder tipcast wrote; valid: "
            "a new folder (tipcast never replaces a file or a link; move it or choose another "
            f"{what})"
        )
    try:
        doc = read_marker(target)
        if doc is None:
            if not _holds_anything(target):
                return  # an empty folder (empty sub-folders at most): nothing to lose
            names = sorted(os.listdir(target))
            raise PathError(
                f"{what}: {shown(str(target))} already exists and tipcast did not write it (it holds "
                f"{_list(names)}); valid: a new or empty folder (move it or choose another {what})"
            )
        if doc["tipcast"] != kind:
            raise PathError(
                f"{what}: {shown(str(target))} holds a tipcast {shown(doc['tipcast'], 40)}, not a "
                f"{kind}; valid: a new folder or a {kind} (choose another {what})"
            )
        files, other = folder_entries(target)
        listed = doc["files"]
        foreign = other + [rel for rel, p in files.items() if listed.get(rel) != _sha256(p)]
    except OSError as exc:
        raise PathError(
            f"{what}: {shown(str(target))} cannot be read ({exc.strerror}); valid: a folder you can read and write"
        ) from None
    if foreign:
        raise PathError(
            f"{what}: {shown(str(target))} holds files tipcast did not write or that changed since "
            f"({_list(sorted(foreign))}); valid: a new folder or an unchanged {kind} (move those "
            f"files or choose another {what})"
        )


def _list(names: list[str], n: int = 3) -> str:
    head = ", ".join(shown(x, 40).strip("'") for x in names[:n])
    return head + (f" and {len(names) - n} more" if len(names) > n else "")
