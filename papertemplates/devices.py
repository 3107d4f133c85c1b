"""Device files: the dataclasses and their reading live in :mod:`papertemplates.config.device`
(the one settings layer); this module keeps the public names importable where they always were."""

from .config.device import (  # noqa: F401
    CORNERS,
    DEFAULT_FOLDS,
    DEVICE_CONTROL,
    DIALECTS,
    DIRECTIONS,
    FOLD_ACTIONS,
    HANDEDNESS,
    HANDSHAKES,
    PARITIES,
    PROTOCOLS,
    TOOL_ARGUMENTS,
    Device,
    DeviceFrame,
    Handshake,
    Perforation,
    SerialSettings,
    Tool,
    device_from_dict,
    handedness_of,
    load_device,
    shipped_devices,
)
