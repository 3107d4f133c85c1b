"""The one settings layer: profiles, device files and render styles, read by one declarative
reader (:mod:`.schema`) into frozen dataclasses; every error is one line 'FILE: dotted.key: what
to write'."""

from .profile import (  # noqa: F401
    FoldsProfile,
    LabelsProfile,
    LayoutProfile,
    ModelProfile,
    OutputsProfile,
    PaperProfile,
    PrintProfile,
    Profile,
    RegistrationProfile,
    TabsProfile,
    UnfoldProfile,
    find_profile,
    load_profile,
    profile_from_dict,
)
