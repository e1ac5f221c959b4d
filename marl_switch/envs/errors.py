"""The errors the env raises for bad input, each naming what was wrong and what was expected."""


class InvalidActionError(ValueError):
    """An action that is not an element of its agent's action space."""


class UnknownAgentError(ValueError):
    """An agent name the env does not have (or no longer has this episode)."""


class MissingActionError(ValueError):
    """``step`` without an action for a live agent, under ``missing_actions="error"``."""


class EpisodeStateError(RuntimeError):
    """A call out of order: ``step`` / ``state`` / ``render`` before ``reset``, or ``step``
    after the episode ended."""
