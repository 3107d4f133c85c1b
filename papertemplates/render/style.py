"""How printed sheets look. :class:`RenderStyle` and its reading (the profile's ``render:``
section) live in :mod:`papertemplates.config.style`, the one settings layer; this module keeps
the names the writers import and gives them a profile's style."""

from __future__ import annotations

from ..config.profile import Profile
from ..config.style import (  # noqa: F401
    COLOR_NAMES,
    FOLD_STYLE_NAMES,
    FONTS,
    PrintProfile,
    RenderStyle,
    fold_line,
    luminance,
    parse_color,
)


def style_from_profile(profile: Profile) -> RenderStyle:
    """The print style a profile asks for: its ``render:`` section with its ``folds:`` style
    names and its ``print:`` section applied, as read (``Profile.render``)."""
    return profile.render
