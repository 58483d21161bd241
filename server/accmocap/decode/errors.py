"""Errors of the decoder, worded for the person holding the cable."""


class DecodeError(Exception):
    """A recording that cannot be decoded; ``str(err)`` is one line a person can act on."""
