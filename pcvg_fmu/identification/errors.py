"""The one exception of the identification: every problem with the data raises it."""


class IdentificationError(ValueError):
    """Bad or insufficient data for friction identification; the message says what."""
