"""Status codes of the onboard optimizer: what each drop's last update did.

The engine keeps one code per drop in an ``int64`` array (``Engine.last_code``, the policy's
``last_status``); :class:`Status` names the values and :data:`STATUS_TEXT` gives the text of
:attr:`airdrop.onboard.Decision.status`.  numpy only (the standard library's ``enum``).
"""

from __future__ import annotations

from enum import IntEnum


class Status(IntEnum):
    """Outcome of one update for one drop (the values are those stored in the code arrays)."""

    #: z_t* chosen from the slices.
    OK = 0
    #: Sensor data invalid; the last decision is kept.
    INVALID_SENSORS_HELD = 1
    #: Sensor data invalid and no decision yet; the default altitude.
    INVALID_SENSORS_DEFAULT = 2
    #: The predicted path meets no density; the last decision is kept.
    NO_DENSITY_HELD = 3
    #: The predicted path meets no density and no decision yet; the default altitude.
    NO_DENSITY_DEFAULT = 4
    #: Already below z_min + z_inf: deploy now.
    BELOW_WINDOW = 5
    #: An internal error; the last decision is kept.
    INTERNAL_ERROR_HELD = 6
    #: An internal error and no decision yet; the default altitude.
    INTERNAL_ERROR_DEFAULT = 7
    #: z_t* chosen from the slices was below min_height_agl_m above the ground under the
    #: package: raised to it (config.terrain).
    TERRAIN_FLOOR = 8
    #: z_t* chosen from the slices, but the ground under the package is unknown (outside the
    #: terrain table): the floor is taken above the table's highest ground.
    TERRAIN_UNKNOWN = 9


#: Status -> the text of :attr:`Decision.status` (keys compare equal to the plain integers).
STATUS_TEXT = {
    Status.OK: "ok",
    Status.INVALID_SENSORS_HELD: "fallback: invalid sensor data; keeping the last decision",
    Status.INVALID_SENSORS_DEFAULT: "fallback: invalid sensor data; default altitude",
    Status.NO_DENSITY_HELD:
        "fallback: the predicted path meets no density; keeping the last decision",
    Status.NO_DENSITY_DEFAULT: "fallback: the predicted path meets no density; default altitude",
    Status.BELOW_WINDOW: "fallback: below z_min + z_inf; deploy now",
    Status.INTERNAL_ERROR_HELD: "fallback: internal error; keeping the last decision",
    Status.INTERNAL_ERROR_DEFAULT: "fallback: internal error; default altitude",
    Status.TERRAIN_FLOOR: "fallback: the choice was below the terrain floor; raised to "
                          "min_height_agl_m above the ground under the package",
    Status.TERRAIN_UNKNOWN: "fallback: the ground under the package is unknown (outside the "
                            "terrain table); floor above the table's highest ground",
}
