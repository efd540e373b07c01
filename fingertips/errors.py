"""The one error type of the ``fingertips`` package."""


class FingertipError(ValueError):
    """A fingertip spec or request is invalid; the message is one line naming the
    parameter, the value and the valid range. ``cli.py`` prints it and exits 2."""
