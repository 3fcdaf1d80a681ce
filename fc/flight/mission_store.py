"""The uploaded missions and how far the executor is (PX4's mission topics): what the protocol fills and the
Mission task flies. Pure."""

from __future__ import annotations

from collections.abc import Callable, Sequence

from fc.flight.mission import (
    GeoToNed,
    MissionItem,
    MissionResult,
    MissionRunner,
    MissionState,
    MissionType,
    validate_item,
    validate_mission,
)

DEFAULT_CAPACITY = 500  # mission items the store accepts


class MissionStore:
    """The accepted missions per mission type, and how far the executor is (PX4's mission topics).

    Only MISSION holds items; FENCE and RALLY are always empty (fc/mavlink/README.md). `version` grows
    on every accepted change of the mission (also a re-upload of the same items, and a clear).
    """

    def __init__(self, capacity: int = DEFAULT_CAPACITY):
        if capacity < 0:
            raise ValueError("capacity must be >= 0")
        self.capacity = capacity
        self.version = 0
        self.mission_mode_active = False  # set by the controller while in AUTO.MISSION
        self._items: tuple[MissionItem, ...] = ()
        self._current = 0
        self._runner: MissionRunner | None = None
        # what an uploaded item must pass (None: it may be stored); the controller adds its geofence
        self.item_check: Callable[[MissionItem], MissionResult | None] = validate_item

    def items(self, mission_type: int = MissionType.MISSION) -> tuple[MissionItem, ...]:
        return self._items if mission_type == MissionType.MISSION else ()

    def count(self, mission_type: int = MissionType.MISSION) -> int:
        return len(self.items(mission_type))

    def replace(self, items: Sequence[MissionItem]) -> None:
        """Install a complete, valid mission (ValueError otherwise); current = the item flagged current, else 0."""
        items = tuple(items)
        if len(items) > self.capacity:
            raise ValueError(f"{len(items)} items exceed the capacity {self.capacity}")
        validate_mission(items)
        self._items = items
        self._current = next((it.seq for it in items if it.current), 0)
        self._changed()

    def clear(self, mission_type: int = MissionType.MISSION) -> None:
        """Remove the mission (MISSION or ALL); fence and rally are empty already."""
        if mission_type in (MissionType.MISSION, MissionType.ALL):
            self._items = ()
            self._current = 0
            self._changed()

    def _changed(self) -> None:
        self.version += 1
        self._runner = None  # its items are gone; the controller starts a new one

    @property
    def current_seq(self) -> int:
        """The current item: the runner's while one flies this mission, else where it will start."""
        return self._runner.current_seq if self._runner is not None else self._current

    def set_current(self, seq: int) -> bool:
        """MISSION_SET_CURRENT: False (and nothing changes) unless 0 <= seq < count."""
        if not (0 <= seq < len(self._items)):
            return False
        self._current = seq
        if self._runner is not None:
            self._runner.set_current(seq)
        return True

    @property
    def runner(self) -> MissionRunner | None:
        return self._runner

    def start_runner(self, home_alt_amsl_m: float, geo_to_ned: GeoToNed, default_acceptance_m: float, *,
                     alt_acceptance_m: float | None = None) -> MissionRunner:
        """A MissionRunner on the stored mission from the current item, attached (see MissionRunner)."""
        runner = MissionRunner(self._items, home_alt_amsl_m, geo_to_ned, default_acceptance_m,
                               alt_acceptance_m=alt_acceptance_m)
        runner.set_current(self._current)
        self._runner = runner
        return runner

    def mission_state(self) -> MissionState:
        """MISSION_CURRENT.mission_state, by PX4's rules (mavlink_mission.cpp update_mission_state)."""
        if not self._items:
            return MissionState.NO_MISSION
        runner = self._runner
        if runner is not None and runner.finished:
            return MissionState.COMPLETE
        if self.mission_mode_active:
            return MissionState.ACTIVE
        if runner is not None and runner.started:
            return MissionState.PAUSED
        return MissionState.NOT_STARTED
