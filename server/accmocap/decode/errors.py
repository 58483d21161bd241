"""Errors of the decoder, worded for the person holding the cable."""

from accmocap.errors import UserError


class DecodeError(UserError):
    """A recording that cannot be decoded; ``str(err)`` is one line a person can act on."""
