"""Errors that reach people: each one is a single line naming the field and what is allowed."""


class InputError(ValueError):
    """Bad input at a boundary (CLI, TOML, CSV). The CLI prints ``field: message`` and exits 2."""

    def __init__(self, field: str, message: str):
        self.field = field
        self.message = message
        super().__init__(f"{field}: {message}")
