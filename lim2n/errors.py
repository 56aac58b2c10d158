"""The one error family for bad input: catch ``InputError`` to catch them all."""

from __future__ import annotations


class InputError(ValueError):
    """Input lim2n refuses: a config value, a reset option, a map or config file, a stroke,
    an instruction, a robot message. The message names what was wrong (the dotted key, the
    option, the file) and says what would be accepted. Every more specific input error of
    the package (``ConfigError``, ``MapError``, ``SketchError``, ``PlanError``, ...) is one."""


class OptionError(InputError):
    """A reset option (``env.reset(options=...)``) that is of the wrong type or shape, not
    finite, or off the map; the message names the option."""


__all__ = ["InputError", "OptionError"]
