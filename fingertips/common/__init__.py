"""The ground floor of tipcast's pipeline: file, path and hash helpers that every stage uses.

Nothing here knows about fingertips, molds, hands or evaluation, and nothing here imports a pipeline
module, so any stage may import it (``from fingertips.common import atomic_dir``).

- :mod:`.files`: atomic output folders and files, canonical JSON.
- :mod:`.meshfiles`: byte-deterministic STL/OBJ (in-memory m, files in mm).
- :mod:`.hashing`: sha256 of files and of canonical JSON, the cache root (``$TIPCAST_CACHE``).
- :mod:`.versions`: installed versions (provenance) and the supported ranges.
- :mod:`.paths`: checks of user-given names and paths (:class:`PathError`), output-folder ownership markers.
"""

from .files import atomic_dir, atomic_write_bytes, json_bytes, write_json
from .hashing import cache_root, sha256_file, sha256_json
from .meshfiles import FILE_SCALE_MM, SLIVER_TOL, close_slivers, degenerate_faces, mesh_bytes, write_mesh
from .paths import (
    MARKER,
    PathError,
    check_in_file,
    check_name,
    check_out_dir,
    check_out_file,
    check_replaceable,
    read_marker,
    shown,
    write_marker,
)
from .versions import tool_versions, version_of

__all__ = [
    "FILE_SCALE_MM",
    "MARKER",
    "PathError",
    "SLIVER_TOL",
    "atomic_dir",
    "atomic_write_bytes",
    "cache_root",
    "check_in_file",
    "check_name",
    "check_out_dir",
    "check_out_file",
    "check_replaceable",
    "close_slivers",
    "degenerate_faces",
    "json_bytes",
    "mesh_bytes",
    "read_marker",
    "sha256_file",
    "sha256_json",
    "shown",
    "tool_versions",
    "version_of",
    "write_json",
    "write_marker",
    "write_mesh",
]
