"""The error types of the core. All derive from ValueError so callers may catch broadly."""


class MapError(ValueError):
    """An environment map that cannot be used: wrong shape or dtype, NaN/Inf/negative pixels."""


class SourceError(ValueError):
    """A frame source that failed: unreadable, truncated or corrupt file, lost device."""
