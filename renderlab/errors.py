"""The errors renderlab raises for bad input: each one line per problem, naming the place."""

from __future__ import annotations

__all__ = ["RenderlabError", "SceneError", "NotAvailableYet"]


class RenderlabError(Exception):
    """Base class: anything the CLI reports as a clean one-line error (exit 1)."""


class SceneError(RenderlabError):
    """A scene file is invalid.

    Parameters
    ----------
    problems : list of str
        One line each, formatted ``file:line:col: path: message`` (see ``config._messages``).
    """

    def __init__(self, problems):
        self.problems = list(problems)
        super().__init__("\n".join(self.problems))


class NotAvailableYet(RenderlabError):
    """A valid field whose method has not landed yet; says which field."""

    def __init__(self, field: str, detail: str = ""):
        self.field = field
        msg = f"not available yet: {field}"
        super().__init__(msg + (f" ({detail})" if detail else ""))
