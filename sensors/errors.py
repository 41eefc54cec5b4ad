"""The one error type for bad input anywhere in depthfusion."""


class InputError(ValueError):
    """Bad user input: a file, a field, and what was expected.

    ``str(err)`` is a single line such as
    ``scenarios/away.toml: people[0].speed_mps: expected a number >= 0, got -1``.
    The CLI prints it without a traceback and exits with status 2.
    """

    def __init__(self, where: str, field: str | None, message: str):
        self.where = str(where)
        self.field = field
        self.message = message
        text = f"{self.where}: {field}: {message}" if field else f"{self.where}: {message}"
        super().__init__(" ".join(text.split()))

    def __reduce__(self):
        # picklable, so an error raised in a worker process reaches the parent intact
        return (type(self), (self.where, self.field, self.message))
