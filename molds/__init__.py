"""Stage 2 of tipcast: reusable silicone-casting mold sets (to be implemented)."""


class MoldError(ValueError):
    """Invalid mold request; one-line message, exit 2 in the CLI."""
