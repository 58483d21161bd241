"""Errors meant for a person: str() is one line saying what is wrong and what to do."""


class UserError(Exception):
    """Bad input or usage, reported without a traceback (CLI: exit 2; API: a 4xx JSON body)."""
