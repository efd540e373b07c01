"""Stage 4 of tipcast: fixed-policy fingertip-swap evaluation (to be implemented)."""


class EvalError(ValueError):
    """Invalid evaluation request; one-line message, exit 2 in the CLI."""
