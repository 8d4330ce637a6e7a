"""The one exception type that the CLI turns into a clear line and exit 2."""

__all__ = ["ConfigError"]


class ConfigError(ValueError):
    """A bad scene, argument or configuration: the message says what and why."""
