"""Stage 3 of tipcast: Allegro MJCF/URDF variants with fingertips spliced in (to be implemented)."""


class HandModelError(ValueError):
    """Invalid hand-model request; one-line message, exit 2 in the CLI."""
