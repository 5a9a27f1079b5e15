"""Errors for user mistakes: shown as plain messages, never as tracebacks."""

from __future__ import annotations


class InputError(ValueError):
    """Bad input from a user: a file, a field, an argument. Holds one line per problem."""

    def __init__(self, problems: list[str] | str):
        self.problems = [problems] if isinstance(problems, str) else list(problems)
        super().__init__("\n".join(self.problems))
