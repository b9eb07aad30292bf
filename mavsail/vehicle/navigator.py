"""Execute missions and go to places: the current item, the heading and speed to steer, what was reached.

:class:`Navigator` is pure logic (layer 2, no messages, no clock): the vehicle feeds it the time and the
boat's pose on the local tangent plane, and gets back a :class:`NavOutput` with the compass heading to
steer (the set point of the paper's PD law, Eq. (12)/(19)), a desired speed, the NAV_CONTROLLER_OUTPUT
values and the events to report (MISSION_ITEM_REACHED, MISSION_CURRENT, STATUSTEXT, a mode change).

A boat cannot stop, so every "stay here" is a circle: LOITER, the end of RTL and GUIDED, NAV_LOITER_*
items and a waypoint's hold time all circle the point at ``loiter_radius_m`` (clockwise unless an item's
radius is negative). Legs are followed with line-of-sight guidance (:mod:`mavsail.guidance`): the boat
follows the line between waypoints and corrects its cross-track error.

Activities (what the vehicle's modes map to):

- AUTO: :meth:`Navigator.start_mission`, resumes at the current item (restarts if the mission was complete);
- RTL: :meth:`Navigator.start_rtl`, sail to the nearest of home and the rally points, then circle it
  ("Reached destination" when the boat reaches the circle);
- LOITER: :meth:`Navigator.start_loiter`, circle a point (by default one radius to starboard, so the boat
  enters the circle without a turn);
- GUIDED to a place (DO_REPOSITION, position targets): :meth:`Navigator.start_guided`, then circle it;
- anything else: :meth:`Navigator.stop` (HOLD, MANUAL, GUIDED heading); :meth:`Navigator.update` still
  checks the fence.

Mission items executed (mission_type 0; seq 0 is home and is skipped): NAV_WAYPOINT (param1 hold time,
param2 acceptance radius), NAV_LOITER_UNLIM / NAV_LOITER_TIME (param1 s) / NAV_LOITER_TURNS (param1 turns),
param3 radius (negative = counter-clockwise, 0 = ``loiter_radius_m``), lat/lon 0,0 = where the item starts;
NAV_RETURN_TO_LAUNCH (sail home, then circle it: the mission ends there); NAV_SET_YAW_SPEED (param1 heading,
param2 m/s, param3 > 0 relative; done when the heading is reached); CONDITION_YAW (param1 angle, param2
deg/s slew, param3 direction, param4 relative; done when reached); DO_CHANGE_SPEED (param2 m/s, <= 0 no
change); DO_JUMP (param1 seq, param2 repeats, -1 for ever).

Wiring into a vehicle (what :class:`mavsail.vehicle.Vehicle` does): build one ``Navigator(plane, params)``,
add the modes of :data:`NAVIGATOR_MODES` as ``cls(state, navigator)``, set the mission manager's
``on_set_current`` hook, and once per guidance tick (armed) call ``navigator.sync(manager)`` then
``navigator.update(now_s, pose)`` *before* asking the mode for its set point; send the events
(``MissionManager.event_messages`` builds them), apply ``speed_m_s`` and ``mode_request``; call
:meth:`Navigator.stop` when a mode outside :data:`NAVIGATOR_MODES` is entered.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import NamedTuple

from mavsail import guidance
from mavsail.angles import wrap_180, wrap_360
from mavsail.geo import LocalTangentPlane, bearing_cw_deg
from mavsail.vehicle import modes as modes_mod
from mavsail.vehicle.mission import (
    CONDITION_COMMANDS,
    FENCE_CIRCLE_COMMANDS,
    FENCE_VERTEX_COMMANDS,
    MISSION_TYPE_FENCE,
    MISSION_TYPE_MISSION,
    MISSION_TYPE_RALLY,
    PASSIVE_DO_COMMANDS,
    MissionItem,
    MissionManager,
)

# MAV_CMD numbers (the navigator needs no pymavlink; these are MAVLink's common.xml values)
CMD_NAV_WAYPOINT = 16
CMD_NAV_LOITER_UNLIM = 17
CMD_NAV_LOITER_TURNS = 18
CMD_NAV_LOITER_TIME = 19
CMD_NAV_RETURN_TO_LAUNCH = 20
CMD_NAV_DELAY = 93
CMD_CONDITION_DELAY = 112
CMD_CONDITION_YAW = 115
CMD_DO_JUMP = 177
CMD_DO_CHANGE_SPEED = 178
CMD_DO_SET_SERVO = 183
CMD_NAV_SET_YAW_SPEED = 213
CMD_FENCE_POLYGON_INCLUSION = 5001
CMD_FENCE_POLYGON_EXCLUSION = 5002
CMD_FENCE_CIRCLE_INCLUSION = 5003
CMD_FENCE_CIRCLE_EXCLUSION = 5004

# MAV_SEVERITY values for the STATUSTEXT events
SEVERITY_WARNING = 4
SEVERITY_NOTICE = 5
SEVERITY_INFO = 6

# MISSION_STATE values for MISSION_CURRENT.mission_state
MISSION_STATE_NO_MISSION = 1
MISSION_STATE_NOT_STARTED = 2
MISSION_STATE_ACTIVE = 3
MISSION_STATE_PAUSED = 4
MISSION_STATE_COMPLETE = 5

MODE_NAMES = ("HOLD", "LOITER", "RTL")
"""Mode changes the navigator may request (ArduPilot Rover mode names)."""

_MAX_ITEMS_PER_ADVANCE = 2000
"""Guard against DO_JUMP loops that never reach a navigation item."""


_Steer = tuple[float, float, float, float]
"""heading_cw_deg, target_bearing_deg, wp_dist_m, xtrack_error_m"""


class NavigatorError(ValueError):
    """A request the navigator cannot carry out (bad target, bad parameter); nothing changed."""


@dataclass(frozen=True)
class NavParams:
    """Navigation parameters (ArduPilot Rover names in brackets).

    Parameters
    ----------
    wp_radius_m
        Waypoint acceptance radius [WP_RADIUS]; a waypoint also counts as reached once the boat has passed
        the line through it square to the leg (ArduPilot does the same).
    loiter_radius_m
        Radius of every loiter circle [LOIT_RADIUS]. The paper's boat turns at 70-140 deg/s, so tens of
        metres are easy; at 4 m/s 20 m is a turn rate of 11.5 deg/s.
    lookahead_time_s, lookahead_min_m
        LOS lookahead ``Delta = max(lookahead_min_m, speed * lookahead_time_s)`` (:mod:`mavsail.guidance`).
        ``Delta / v`` must stay well above the heading loop's lag (``heading_lag_m / v``) or the track
        oscillates.
    heading_lag_m
        The closed heading loop lags a ramp in its set point by ``heading_lag_m / speed`` seconds; the loiter
        feed-forward uses it. The paper's final model (Eq. (19), appendix 5.2, rudder limit) lags by 3.35 m:
        1.12 s at 3 m/s, 0.84 s at 4 m/s, 0.69 s at 5 m/s (its rudder force grows as V_rel^2, its drag as
        V_rel, Eq. (10)).
    heading_reached_deg
        NAV_SET_YAW_SPEED and CONDITION_YAW items are done when the heading is within this of the target.
    default_turn_rate_deg_s
        Set point slew for a CONDITION_YAW of more than 170 degrees with no rate given, so the boat turns
        the way it was told rather than the short way.
    mission_done_mode
        Mode requested when the mission ends [MIS_DONE_BEHAVE]: "HOLD" (ArduPilot's default: the boat
        keeps its heading) or "LOITER" (circle where it is).
    fence_action
        On a fence breach [FENCE_ACTION]: "RTL", "HOLD" or "REPORT" (a STATUSTEXT only).
    fence_enabled
        Check the fence at all [FENCE_ENABLE].
    """

    wp_radius_m: float = 2.0
    loiter_radius_m: float = 20.0
    lookahead_time_s: float = 3.0
    lookahead_min_m: float = 8.0
    heading_lag_m: float = 3.35
    heading_reached_deg: float = 10.0
    default_turn_rate_deg_s: float = 30.0
    mission_done_mode: str = "HOLD"
    fence_action: str = "RTL"
    fence_enabled: bool = True

    def __post_init__(self) -> None:
        if not 0.0 < self.wp_radius_m <= 1000.0:
            raise NavigatorError(f"wp_radius_m must be in (0, 1000], got {self.wp_radius_m!r}")
        if not 1.0 <= self.loiter_radius_m <= 10_000.0:
            raise NavigatorError(f"loiter_radius_m must be in [1, 10000], got {self.loiter_radius_m!r}")
        if not 0.1 <= self.lookahead_time_s <= 60.0:
            raise NavigatorError(f"lookahead_time_s must be in [0.1, 60], got {self.lookahead_time_s!r}")
        if not 0.5 <= self.lookahead_min_m <= 1000.0:
            raise NavigatorError(f"lookahead_min_m must be in [0.5, 1000], got {self.lookahead_min_m!r}")
        if not 0.0 <= self.heading_lag_m <= 100.0:
            raise NavigatorError(f"heading_lag_m must be in [0, 100], got {self.heading_lag_m!r}")
        if not 0.1 <= self.heading_reached_deg <= 90.0:
            raise NavigatorError(
                f"heading_reached_deg must be in [0.1, 90], got {self.heading_reached_deg!r}"
            )
        if not 1.0 <= self.default_turn_rate_deg_s <= 360.0:
            raise NavigatorError(
                f"default_turn_rate_deg_s must be in [1, 360], got {self.default_turn_rate_deg_s!r}"
            )
        if self.mission_done_mode not in ("HOLD", "LOITER"):
            raise NavigatorError(f"mission_done_mode must be HOLD or LOITER, got {self.mission_done_mode!r}")
        if self.fence_action not in ("RTL", "HOLD", "REPORT"):
            raise NavigatorError(f"fence_action must be RTL, HOLD or REPORT, got {self.fence_action!r}")
        if not isinstance(self.fence_enabled, bool):
            raise NavigatorError(f"fence_enabled must be a bool, got {self.fence_enabled!r}")


class Pose(NamedTuple):
    """The boat's state the navigator needs: position on the tangent plane, compass heading, speed."""

    north_m: float
    east_m: float
    heading_cw_deg: float
    speed_m_s: float


class NavOutput(NamedTuple):
    """What one :meth:`Navigator.update` asks of the vehicle.

    ``heading_cw_deg`` is the heading set point to steer (None: the navigator is idle, keep whatever the
    mode steers). ``speed_m_s`` is the speed asked for by the mission (None: no change). The four
    ``nav_*``/``wp_*``/``xtrack_*`` fields are NAV_CONTROLLER_OUTPUT's (degrees, metres; ``xtrack_error_m``
    positive when the boat is right of its leg or outside its circle). Events: ``reached`` (seqs for
    MISSION_ITEM_REACHED, in order), ``current_seq`` (new current item for MISSION_CURRENT, or None),
    ``statustexts`` ((severity, text) pairs), ``mode_request`` (one of :data:`MODE_NAMES`, or None),
    ``servos`` ((channel, pwm) of the mission's DO_SET_SERVO items, for the vehicle to move).
    """

    heading_cw_deg: float | None
    speed_m_s: float | None
    nav_bearing_deg: float
    target_bearing_deg: float
    wp_dist_m: float
    xtrack_error_m: float
    reached: tuple[int, ...] = ()
    current_seq: int | None = None
    statustexts: tuple[tuple[int, str], ...] = ()
    mode_request: str | None = None
    servos: tuple[tuple[int, int], ...] = ()


@dataclass
class _Task:
    """What the boat is doing now: a leg to a point, a circle, or holding a heading."""

    kind: str  # "leg", "circle", "heading"
    seq: int | None = None  # mission item, None outside a mission
    target_n: float = 0.0
    target_e: float = 0.0
    start_n: float = 0.0
    start_e: float = 0.0
    accept_m: float = 0.0
    # what follows the leg: "done" or "circle"
    then: str = "done"
    # circle
    radius_m: float = 0.0
    clockwise: bool = True
    until_s: float | None = None  # circle for this long after arriving (None: turns or for ever)
    hold_s: float | None = None
    turns: float | None = None
    swept_deg: float = 0.0
    last_bearing_deg: float | None = None
    forever: bool = False
    # heading
    heading_target_cw_deg: float = 0.0  # continuous (not wrapped): start + signed turn
    heading_start_cw_deg: float = 0.0
    heading_rate_deg_s: float = 0.0  # 0 = jump
    started_s: float = 0.0
    on_arrival_text: str | None = None


@dataclass
class _Events:
    reached: list[int] = field(default_factory=list)
    current_seq: int | None = None
    texts: list[tuple[int, str]] = field(default_factory=list)
    mode_request: str | None = None
    servos: list[tuple[int, int]] = field(default_factory=list)


class Navigator:
    """Mission execution and place-keeping for one boat (see the module docstring for the activities).

    Parameters
    ----------
    plane
        The tangent plane the poses are on (origin = home, usually).
    params
        Navigation parameters; replace them live with :meth:`set_params`.
    """

    def __init__(self, plane: LocalTangentPlane, params: NavParams | None = None) -> None:
        self.plane = plane
        self.params = params if params is not None else NavParams()
        self._items: tuple[MissionItem, ...] = ()
        self._item_ne: list[tuple[float, float] | None] = []
        self.mission_version: int | None = None
        self._home_ne = (0.0, 0.0)
        self._rally_ne: list[tuple[float, float]] = []
        self._fence_incl_polys: list[list[tuple[float, float]]] = []
        self._fence_excl_polys: list[list[tuple[float, float]]] = []
        self._fence_incl_circles: list[tuple[float, float, float]] = []
        self._fence_excl_circles: list[tuple[float, float, float]] = []
        self._breached = False
        self.activity = "idle"  # "idle", "mission", "rtl", "loiter", "guided"
        self._task: _Task | None = None
        self.current_seq = 0
        self._mission_state = MISSION_STATE_NO_MISSION
        self._jumps: dict[int, int] = {}
        #: DO_ items held back by a CONDITION_DELAY / CONDITION_DISTANCE: (condition item, when it began,
        #: the items after it); a new navigation item drops them, as AP_Mission does
        self._deferred: tuple[MissionItem, float, list[MissionItem]] | None = None
        #: the navigation item those DO_ items belong to (started again, it gets them back, timer restarted)
        self._deferred_seq: int | None = None
        self._last_dest: tuple[float, float] | None = None
        self._speed_m_s: float | None = None
        self._restart_here = False
        self._events = _Events()
        self._synced_versions: dict[int, int | None] = {
            MISSION_TYPE_MISSION: None,
            MISSION_TYPE_FENCE: None,
            MISSION_TYPE_RALLY: None,
        }
        self._synced_home: tuple[float, float] | None = None
        self._synced_serial: int | None = None
        self.last_output = NavOutput(None, None, 0.0, 0.0, 0.0, 0.0)

    # ------------------------------------------------------------------ inputs
    def sync(self, manager: MissionManager) -> bool:
        """Take what changed in a :class:`MissionManager`: mission, fence, rally lists and home.

        Cheap when nothing changed (one integer compare): call it before every :meth:`update`. It also
        writes the navigator's current item back to ``manager.current_seq``, so the manager's
        MISSION_CURRENT and download ``current`` flag agree with what is being sailed. Returns True if a
        list or home was reloaded.
        """
        manager.current_seq = self.current_seq
        if manager.serial == self._synced_serial:
            return False
        self._synced_serial = manager.serial
        changed = False
        versions = self._synced_versions
        v = manager.version(MISSION_TYPE_MISSION)
        if versions[MISSION_TYPE_MISSION] != v:
            versions[MISSION_TYPE_MISSION] = v
            self.set_mission(manager.items(MISSION_TYPE_MISSION), v)
            changed = True
        v = manager.version(MISSION_TYPE_FENCE)
        if versions[MISSION_TYPE_FENCE] != v:
            versions[MISSION_TYPE_FENCE] = v
            self.set_fence(manager.items(MISSION_TYPE_FENCE))
            changed = True
        v = manager.version(MISSION_TYPE_RALLY)
        if versions[MISSION_TYPE_RALLY] != v:
            versions[MISSION_TYPE_RALLY] = v
            self.set_rally(manager.items(MISSION_TYPE_RALLY))
            changed = True
        home = manager.home
        if home is not None and home[:2] != self._synced_home:
            self._synced_home = home[:2]
            self.set_home(home[0], home[1])
            changed = True
        return changed

    def set_params(self, params: NavParams) -> None:
        """Use new parameters from the next update on (acceptance radius, loiter radius, lookahead ...)."""
        if not isinstance(params, NavParams):
            raise NavigatorError("params must be a NavParams")
        self.params = params

    def set_home(self, lat_deg: float, lon_deg: float) -> None:
        """Home for RTL (the plane's origin until this is called)."""
        self._home_ne = self.plane.to_ne(lat_deg, lon_deg)

    @property
    def home_ne(self) -> tuple[float, float]:
        """Home, north/east metres on the plane."""
        return self._home_ne

    def set_mission(self, items: Sequence[MissionItem], version: int | None = None) -> None:
        """Load the mission list (seq 0 = home): ``manager.items(0)`` whenever ``manager.version(0)`` changes.

        While AUTO is running, execution continues at the same seq if it still exists (else at item 1),
        sailing from where the boat is; otherwise the next AUTO starts at item 1.
        """
        items = tuple(items)
        item_ne: list[tuple[float, float] | None] = []
        for item in items:
            if item.has_position and not (item.x == 0 and item.y == 0):
                item_ne.append(self.plane.to_ne(item.lat_deg, item.lon_deg))
            else:
                item_ne.append(None)
        self._items = items
        self._item_ne = item_ne
        self.mission_version = version
        self._jumps = {}
        self._deferred, self._deferred_seq = None, None  # held DO_ items of the old list go with it
        if len(items) <= 1:
            self._mission_state = MISSION_STATE_NO_MISSION
            self.current_seq = 0
            if self.activity == "mission":
                self._events.texts.append((SEVERITY_WARNING, "Mission cleared"))
                self._finish_mission()
            return
        if self.activity == "mission":
            if self.current_seq >= len(items):
                self.current_seq = 1
            self._restart_here = True
        else:
            # a new mission starts from its first item when AUTO is next entered
            self.current_seq = 0
            self._mission_state = MISSION_STATE_NOT_STARTED

    def set_fence(self, items: Sequence[MissionItem]) -> None:
        """Load the fence list (mission_type 1): inclusion/exclusion polygons and circles."""
        incl: list[list[tuple[float, float]]] = []
        excl: list[list[tuple[float, float]]] = []
        incl_c: list[tuple[float, float, float]] = []
        excl_c: list[tuple[float, float, float]] = []
        i = 0
        items = list(items)
        while i < len(items):
            item = items[i]
            if item.command in FENCE_VERTEX_COMMANDS:
                n = int(item.param1)
                poly = [self.plane.to_ne(v.lat_deg, v.lon_deg) for v in items[i : i + n]]
                (incl if item.command == CMD_FENCE_POLYGON_INCLUSION else excl).append(poly)
                i += max(1, n)
                continue
            if item.command in FENCE_CIRCLE_COMMANDS:
                cn, ce = self.plane.to_ne(item.lat_deg, item.lon_deg)
                circles = incl_c if item.command == CMD_FENCE_CIRCLE_INCLUSION else excl_c
                circles.append((cn, ce, item.param1))
            i += 1
        self._fence_incl_polys, self._fence_excl_polys = incl, excl
        self._fence_incl_circles, self._fence_excl_circles = incl_c, excl_c
        self._breached = False

    def set_rally(self, items: Sequence[MissionItem]) -> None:
        """Load the rally points (mission_type 2); RTL goes to the nearest of them and home."""
        self._rally_ne = [self.plane.to_ne(it.lat_deg, it.lon_deg) for it in items]

    @property
    def has_fence(self) -> bool:
        """True when a fence with at least one zone is loaded."""
        return bool(
            self._fence_incl_polys
            or self._fence_excl_polys
            or self._fence_incl_circles
            or self._fence_excl_circles
        )

    def fence_breached(self, north_m: float, east_m: float) -> bool:
        """True if the point is outside an inclusion zone or inside an exclusion zone (ArduPilot's rule)."""
        for poly in self._fence_incl_polys:
            if not guidance.point_in_polygon(north_m, east_m, poly):
                return True
        for cn, ce, r in self._fence_incl_circles:
            if not guidance.point_in_circle(north_m, east_m, cn, ce, r):
                return True
        for poly in self._fence_excl_polys:
            if guidance.point_in_polygon(north_m, east_m, poly):
                return True
        for cn, ce, r in self._fence_excl_circles:
            if guidance.point_in_circle(north_m, east_m, cn, ce, r):
                return True
        return False

    def fence_breach_distance_m(self, north_m: float, east_m: float) -> float:
        """How far the point is outside the fence: 0 when inside, else the deepest breach of any zone.

        Outside an inclusion zone: the distance to its edge; inside an exclusion zone: the distance out of it.
        The fence action is taken only within FENCE_GIVE_UP_M of the fence, as ArduPilot Rover does.
        """
        depth = 0.0
        for poly in self._fence_incl_polys:
            if not guidance.point_in_polygon(north_m, east_m, poly):
                depth = max(depth, guidance.distance_to_polygon_edge_m(north_m, east_m, poly))
        for cn, ce, r in self._fence_incl_circles:
            depth = max(depth, math.hypot(north_m - cn, east_m - ce) - r)
        for poly in self._fence_excl_polys:
            if guidance.point_in_polygon(north_m, east_m, poly):
                depth = max(depth, guidance.distance_to_polygon_edge_m(north_m, east_m, poly))
        for cn, ce, r in self._fence_excl_circles:
            depth = max(depth, r - math.hypot(north_m - cn, east_m - ce))
        return depth

    @property
    def mission_state(self) -> int:
        """MISSION_CURRENT.mission_state as ArduPilot reports it: NO_MISSION, NOT_STARTED, ACTIVE or COMPLETE.

        A mission paused by a mode change is NOT_STARTED, not PAUSED: ArduPilot's mission_state() maps its
        MISSION_STOPPED there and never reports PAUSED.
        """
        if self._mission_state == MISSION_STATE_ACTIVE and self.activity != "mission":
            return MISSION_STATE_NOT_STARTED
        return self._mission_state

    @property
    def mission_count(self) -> int:
        """Items in the loaded mission, home included (MISSION_CURRENT.total is this minus one)."""
        return len(self._items)

    @property
    def target_ne(self) -> tuple[float, float] | None:
        """The point being sailed to or circled, or None (holding a heading, idle)."""
        task = self._task
        if task is None or task.kind == "heading":
            return None
        return task.target_n, task.target_e

    def clear_output(self) -> None:
        """Forget the last update's steering (a mode change): NAV_CONTROLLER_OUTPUT reads zeros until the
        next :meth:`update`, instead of the previous mode's target."""
        self.last_output = NavOutput(None, None, 0.0, 0.0, 0.0, 0.0)

    @property
    def has_pending_events(self) -> bool:
        """True when items reached, texts, servos or a mode request wait for the next :meth:`update`."""
        ev = self._events
        return bool(
            ev.reached or ev.texts or ev.servos or ev.current_seq is not None or ev.mode_request is not None
        )

    # ------------------------------------------------------------------ activities
    def start_mission(self, now_s: float, pose: Pose) -> bool:
        """Enter AUTO: run the mission from the current item (from item 1 if it had finished).

        Returns False (and changes nothing) when there is no mission to run; the vehicle should then refuse
        the mode change, as ArduPilot does.
        """
        _check_pose(now_s, pose)
        if len(self._items) <= 1:
            return False
        if self._mission_state == MISSION_STATE_COMPLETE or not 1 <= self.current_seq < len(self._items):
            self.current_seq = 1
            self._jumps = {}
        self.activity = "mission"
        self._mission_state = MISSION_STATE_ACTIVE
        self._speed_m_s = None
        self._last_dest = None
        self._restart_here = False
        self._begin_at(self.current_seq, now_s, pose)
        return True

    def set_current(self, seq: int, now_s: float | None = None, pose: Pose | None = None) -> bool:
        """Make mission item ``seq`` current (MISSION_SET_CURRENT); in AUTO it is sailed to from here.

        Returns False for a seq outside 1 .. count-1 (0 means 1, as ArduPilot). Without ``now_s``/``pose``
        while AUTO runs, the jump happens at the next :meth:`update`.
        """
        if isinstance(seq, bool) or not isinstance(seq, int):
            return False
        if seq == 0 and len(self._items) > 1:
            seq = 1
        if not 1 <= seq < len(self._items):
            return False
        if seq != self.current_seq:
            self._deferred, self._deferred_seq = None, None  # a jump drops held DO_ items (set_current_cmd)
        self.current_seq = seq
        if self._mission_state == MISSION_STATE_COMPLETE:
            self._mission_state = MISSION_STATE_NOT_STARTED
        if self.activity == "mission":
            if now_s is not None and pose is not None:
                self._last_dest = None
                self._begin_at(seq, now_s, pose)
            else:
                self._restart_here = True
        else:
            self._events.current_seq = seq
        return True

    def start_rtl(self, now_s: float, pose: Pose) -> None:
        """Enter RTL: sail to the nearest of home and the rally points, then circle it."""
        _check_pose(now_s, pose)
        self.activity = "rtl"
        tn, te = self._rtl_point(pose)
        self._task = self._leg_task(
            None, pose.north_m, pose.east_m, tn, te, self._circle_accept_m(), then="circle", now_s=now_s
        )
        self._task.forever = True
        self._task.on_arrival_text = "Reached destination"
        self._speed_m_s = None

    def start_loiter(
        self,
        now_s: float,
        pose: Pose,
        centre_ne: tuple[float, float] | None = None,
        radius_m: float | None = None,
        clockwise: bool = True,
    ) -> None:
        """Enter LOITER: circle ``centre_ne`` (default: one radius to the side the boat turns to).

        Raises
        ------
        NavigatorError
            For a non-finite centre or a radius outside [1, 10000] m; nothing changes then.
        """
        _check_pose(now_s, pose)
        r = self.params.loiter_radius_m if radius_m is None else radius_m
        if not 1.0 <= r <= 10_000.0:
            raise NavigatorError(f"loiter radius must be in [1, 10000] m, got {r!r}")
        if centre_ne is None:
            side = 90.0 if clockwise else -90.0
            b = math.radians(pose.heading_cw_deg + side)
            centre_ne = (pose.north_m + r * math.cos(b), pose.east_m + r * math.sin(b))
        if not (math.isfinite(centre_ne[0]) and math.isfinite(centre_ne[1])):
            raise NavigatorError(f"loiter centre must be finite, got {centre_ne!r}")
        self.activity = "loiter"
        self._task = self._circle_task(None, centre_ne[0], centre_ne[1], r, clockwise, now_s, forever=True)
        self._speed_m_s = None

    def start_guided(self, now_s: float, pose: Pose, target_lat_deg: float, target_lon_deg: float) -> None:
        """Enter GUIDED-to-a-place (DO_REPOSITION, SET_POSITION_TARGET_*): sail there, then circle it.

        Raises
        ------
        NavigatorError
            For coordinates that are not finite, out of range or 0,0; nothing changes then.
        """
        if not (-90.0 <= target_lat_deg <= 90.0 and -180.0 <= target_lon_deg <= 180.0):
            raise NavigatorError(f"bad target {target_lat_deg!r}, {target_lon_deg!r}")
        if target_lat_deg == 0.0 and target_lon_deg == 0.0:
            raise NavigatorError("target 0,0 is not a place")
        tn, te = self.plane.to_ne(target_lat_deg, target_lon_deg)
        self.start_guided_ne(now_s, pose, tn, te)

    def start_guided_ne(self, now_s: float, pose: Pose, target_n: float, target_e: float) -> None:
        """As :meth:`start_guided`, with the target in north/east metres (SET_POSITION_TARGET_LOCAL_NED)."""
        _check_pose(now_s, pose)
        if not (math.isfinite(target_n) and math.isfinite(target_e)):
            raise NavigatorError(f"target must be finite, got {target_n!r}, {target_e!r}")
        self.activity = "guided"
        self._task = self._leg_task(
            None,
            pose.north_m,
            pose.east_m,
            target_n,
            target_e,
            self._circle_accept_m(),
            then="circle",
            now_s=now_s,
        )
        self._task.forever = True
        self._speed_m_s = None

    def stop(self) -> None:
        """Stop steering (HOLD, MANUAL, GUIDED by heading); a running mission pauses at its current item."""
        self.activity = "idle"
        self._task = None

    # ------------------------------------------------------------------ the step
    def update(self, now_s: float, pose: Pose) -> NavOutput:
        """Advance to ``now_s`` with the boat at ``pose``; return the heading to steer and the events.

        Call it at the control rate (every physics step or, cheaper, 10-50 Hz) in every mode: outside the
        navigator's activities it only checks the fence.

        Raises
        ------
        NavigatorError
            For a non-finite time or pose; nothing changes then.
        """
        _check_pose(now_s, pose)
        ev = self._events
        if self.activity == "mission" and self._restart_here:
            self._restart_here = False
            self._last_dest = None
            self._begin_at(self.current_seq if 1 <= self.current_seq < len(self._items) else 1, now_s, pose)
        if self._deferred is not None and self.activity == "mission":
            self._release_deferred(now_s, pose)
        task = self._task
        heading = None
        nav_bearing = target_bearing = wp_dist = xtrack = 0.0
        if self.activity != "idle" and task is not None:
            heading, target_bearing, wp_dist, xtrack = self._steer(task, now_s, pose)
            if heading is not None:
                nav_bearing = heading
        self._check_fence(pose)
        if ev.reached or ev.current_seq is not None or ev.texts or ev.mode_request is not None or ev.servos:
            self._events = _Events()
            out = NavOutput(
                heading,
                self._speed_m_s,
                nav_bearing,
                target_bearing,
                wp_dist,
                xtrack,
                tuple(ev.reached),
                ev.current_seq,
                tuple(ev.texts),
                ev.mode_request,
                tuple(ev.servos),
            )
        else:
            out = NavOutput(heading, self._speed_m_s, nav_bearing, target_bearing, wp_dist, xtrack)
        self.last_output = out
        return out

    # ------------------------------------------------------------------ internals
    def _steer(self, task: _Task, now_s: float, pose: Pose) -> tuple[float | None, float, float, float]:
        # a task may complete and hand over to the next within one update; bounded by _begin_at's guard
        for _ in range(8):
            if task.kind == "leg":
                result = self._steer_leg(task, now_s, pose)
            elif task.kind == "circle":
                result = self._steer_circle(task, now_s, pose)
            else:
                result = self._steer_heading(task, now_s, pose)
            if result is not None:
                return result
            if self._task is None or self.activity == "idle":
                return None, 0.0, 0.0, 0.0
            task = self._task
        return None, 0.0, 0.0, 0.0

    def _lookahead(self, pose: Pose) -> float:
        p = self.params
        return guidance.lookahead_m(pose.speed_m_s, p.lookahead_time_s, p.lookahead_min_m)

    def _steer_leg(self, task: _Task, now_s: float, pose: Pose) -> _Steer | None:
        n, e = pose.north_m, pose.east_m
        track = guidance.leg_track(task.start_n, task.start_e, task.target_n, task.target_e, n, e)
        dist = math.hypot(task.target_n - n, task.target_e - e)
        passed = track.length_m > _LEG_MIN_M and track.along_m >= track.length_m
        if dist <= task.accept_m or passed:
            self._arrive(task, now_s, pose)
            return None
        if track.length_m > _LEG_MIN_M:
            heading = guidance.los_heading_cw_deg(track.bearing_cw_deg, track.cross_m, self._lookahead(pose))
        else:
            heading = bearing_cw_deg(task.target_n - n, task.target_e - e)
        return heading, bearing_cw_deg(task.target_n - n, task.target_e - e), dist, track.cross_m

    def _steer_circle(self, task: _Task, now_s: float, pose: Pose) -> _Steer | None:
        p = self.params
        lt = guidance.loiter_heading_cw_deg(
            task.target_n,
            task.target_e,
            pose.north_m,
            pose.east_m,
            task.radius_m,
            task.clockwise,
            self._lookahead(pose),
            pose.speed_m_s,
            p.heading_lag_m / max(abs(pose.speed_m_s), 0.1),
        )
        if task.last_bearing_deg is not None:
            task.swept_deg += guidance.angle_swept_deg(task.last_bearing_deg, lt.bearing_from_centre_cw_deg)
        task.last_bearing_deg = lt.bearing_from_centre_cw_deg
        if not task.forever:
            done = False
            if task.until_s is not None and now_s >= task.until_s:
                done = True
            if task.turns is not None and abs(task.swept_deg) >= 360.0 * task.turns:
                done = True
            if done:
                self._complete(task, now_s, pose)
                return None
        to_n, to_e = task.target_n - pose.north_m, task.target_e - pose.east_m
        return lt.heading_cw_deg, bearing_cw_deg(to_n, to_e), lt.distance_m, lt.radial_error_m

    def _steer_heading(self, task: _Task, now_s: float, pose: Pose) -> _Steer | None:
        target = task.heading_target_cw_deg
        start = task.heading_start_cw_deg
        if task.heading_rate_deg_s > 0.0:
            travel = task.heading_rate_deg_s * (now_s - task.started_s)
            turn = target - start
            sp = target if travel >= abs(turn) else start + math.copysign(travel, turn)
        else:
            sp = target
        if sp == target and abs(wrap_180(pose.heading_cw_deg - target)) <= self.params.heading_reached_deg:
            self._complete(task, now_s, pose)
            return None
        sp_wrapped = wrap_360(sp)
        return sp_wrapped, wrap_360(target), 0.0, 0.0

    def _arrive(self, task: _Task, now_s: float, pose: Pose) -> None:
        """The boat reached the end of a leg: circle there, or the task is done."""
        if task.on_arrival_text:
            self._events.texts.append((SEVERITY_INFO, task.on_arrival_text))
        self._last_dest = (task.target_n, task.target_e)
        if task.then == "circle":
            if task.seq is not None and task.forever:
                # an item that never ends (LOITER_UNLIM, RTL) is "reached" when the boat gets there
                self._events.reached.append(task.seq)
            task.kind = "circle"
            task.started_s = now_s
            task.swept_deg = 0.0
            task.last_bearing_deg = None
            if task.hold_s is not None:
                task.until_s = now_s + task.hold_s
                if task.seq is not None and self.activity == "mission":
                    # as Rover's verify_nav_wp says it when a hold time starts
                    self._events.texts.append(
                        (SEVERITY_INFO, f"Reached waypoint #{task.seq}. Loiter for {task.hold_s:.0f} seconds")
                    )
            return
        self._complete(task, now_s, pose)

    def _complete(self, task: _Task, now_s: float, pose: Pose) -> None:
        """A task finished: report it and go on with the mission (or stay idle)."""
        if task.seq is None or self.activity != "mission":
            self._task = None
            return
        self._events.reached.append(task.seq)
        if self._items[task.seq].command == CMD_NAV_WAYPOINT:
            # as ArduPilot Rover says it
            dist_m = math.hypot(task.target_n - pose.north_m, task.target_e - pose.east_m)
            self._events.texts.append((SEVERITY_INFO, f"Reached waypoint #{task.seq} dist {dist_m:.0f}m"))
        elif self._items[task.seq].command in (CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS):
            # as Rover's verify_loiter_time says it
            self._events.texts.append((SEVERITY_WARNING, "Finished active loiter"))
        self._begin_at(task.seq + 1, now_s, pose)

    def _begin_at(self, seq: int, now_s: float, pose: Pose) -> None:
        """Start mission item ``seq``, running DO_ items and jumps until a navigation item begins."""
        items = self._items
        # DO_ items still held back by a condition end with their navigation item, but survive that item
        # being started again (AUTO resumed, the boat armed again): AP_Mission's resume restarts its do
        # command, so the condition's time starts again
        restarted = self._deferred if self._deferred_seq == seq else None
        self._deferred, self._deferred_seq = None, None
        held: list[MissionItem] | None = None  # after a condition: the DO_ items it holds back
        for _ in range(_MAX_ITEMS_PER_ADVANCE):
            if seq >= len(items):
                self._mission_complete()
                return
            item = items[seq]
            cmd = item.command
            if cmd == CMD_DO_CHANGE_SPEED or cmd in PASSIVE_DO_COMMANDS or cmd in CONDITION_COMMANDS:
                if held is not None:
                    held.append(item)
                elif cmd in CONDITION_COMMANDS:
                    self._deferred = (item, now_s, [])
                    held = self._deferred[2]
                else:
                    self._run_do(item)
                seq += 1
                continue
            if cmd == CMD_DO_JUMP:
                target = int(item.param1)
                remaining = self._jumps.setdefault(seq, int(item.param2))
                if remaining != 0 and 1 <= target < len(items):
                    if remaining > 0:
                        self._jumps[seq] = remaining - 1
                    seq = target
                else:
                    seq += 1
                continue
            task = self._item_task(seq, item, now_s, pose)
            if task is None:  # an item the navigator cannot use: skip it, as ArduPilot skips bad commands
                self._events.texts.append((SEVERITY_WARNING, f"Skipping mission item {seq}"))
                seq += 1
                continue
            self._task = task
            self._events.current_seq = seq
            self.current_seq = seq
            if held is not None:
                self._deferred_seq = seq
            elif restarted is not None:
                self._deferred, self._deferred_seq = (restarted[0], now_s, restarted[2]), seq
            return
        self._events.texts.append((SEVERITY_WARNING, "Mission stopped: DO_JUMP loop with no waypoint"))
        self._mission_complete()

    def _run_do(self, item: MissionItem) -> None:
        """Carry out one DO_ item: a speed change, a servo for the vehicle to move; the boat has no relay or
        camera to work, so the other DO_ items are passed over."""
        if item.command == CMD_DO_CHANGE_SPEED and item.param2 > 0.0:
            self._speed_m_s = float(item.param2)
        elif item.command == CMD_DO_SET_SERVO and math.isfinite(item.param1) and math.isfinite(item.param2):
            self._events.servos.append((int(item.param1), int(item.param2)))

    def _release_deferred(self, now_s: float, pose: Pose) -> None:
        """Run the DO_ items a condition held back once it holds (CONDITION_DELAY's seconds have passed,
        or the boat is within CONDITION_DISTANCE's metres of its waypoint); a later condition holds again."""
        while self._deferred is not None:
            condition, since_s, held = self._deferred
            if condition.command == CMD_CONDITION_DELAY:
                met = now_s - since_s >= condition.param1
            else:
                task = self._task
                met = task is None or task.kind != "leg" or math.hypot(
                    task.target_n - pose.north_m, task.target_e - pose.east_m
                ) <= condition.param1
            if not met:
                return
            self._deferred = None
            for i, item in enumerate(held):
                if item.command in CONDITION_COMMANDS:
                    self._deferred = (item, now_s, held[i + 1 :])
                    break
                self._run_do(item)

    def _item_task(self, seq: int, item: MissionItem, now_s: float, pose: Pose) -> _Task | None:
        p = self.params
        cmd = item.command
        start = self._last_dest if self._last_dest is not None else (pose.north_m, pose.east_m)
        ne = self._item_ne[seq]
        if cmd == CMD_NAV_WAYPOINT:
            if ne is None:
                return None
            accept = item.param2 if item.param2 > 0.0 else p.wp_radius_m
            hold = item.param1 if item.param1 > 0.0 else None
            task = self._leg_task(
                seq, start[0], start[1], ne[0], ne[1], accept, then="circle" if hold else "done", now_s=now_s
            )
            task.hold_s = hold
            task.radius_m = p.loiter_radius_m
            return task
        if cmd in (CMD_NAV_LOITER_UNLIM, CMD_NAV_LOITER_TIME, CMD_NAV_LOITER_TURNS):
            has_radius = math.isfinite(item.param3) and item.param3 != 0.0
            radius = max(1.0, abs(item.param3)) if has_radius else p.loiter_radius_m
            clockwise = not item.param3 < 0.0
            here = ne is None  # 0,0: loiter where the item starts
            tn, te = (pose.north_m, pose.east_m) if here else ne
            task = self._leg_task(
                seq, start[0], start[1], tn, te, max(radius, p.wp_radius_m), then="circle", now_s=now_s
            )
            task.radius_m = radius
            task.clockwise = clockwise
            if cmd == CMD_NAV_LOITER_UNLIM:
                task.forever = True
            elif cmd == CMD_NAV_LOITER_TIME:
                task.hold_s = float(item.param1)
            else:
                task.turns = float(item.param1)
            if here:
                self._arrive(task, now_s, pose)
            return task
        if cmd == CMD_NAV_DELAY:
            # Rover stops for the delay; a sailing boat cannot, so it circles where it is for that long.
            # param1 <= 0 is Rover's time-of-day form (params 2-4, UTC), which needs a clock the navigator
            # does not have: skipped.
            if not item.param1 > 0.0:
                return None
            task = self._circle_task(
                seq, pose.north_m, pose.east_m, p.loiter_radius_m, True, now_s, forever=False
            )
            task.hold_s = float(item.param1)
            task.until_s = now_s + task.hold_s
            self._events.texts.append((SEVERITY_INFO, f"Delaying {int(item.param1)} sec"))  # do_nav_delay
            return task
        if cmd == CMD_NAV_RETURN_TO_LAUNCH:
            # as Rover's verify_RTL: the item is done on arrival; the mission goes on to the next item, or
            # completes (MIS_DONE_BEHAVE). The RTL *mode* circles there instead.
            tn, te = self._rtl_point(pose)
            task = self._leg_task(
                seq, pose.north_m, pose.east_m, tn, te, self._circle_accept_m(), then="done", now_s=now_s
            )
            task.on_arrival_text = "Reached destination"
            return task
        if cmd == CMD_NAV_SET_YAW_SPEED:
            if item.param2 > 0.0:
                self._speed_m_s = float(item.param2)
            target = item.param1 + (pose.heading_cw_deg if item.param3 > 0.0 else 0.0)
            turn = wrap_180(target - pose.heading_cw_deg)
            return self._heading_task(seq, pose.heading_cw_deg, pose.heading_cw_deg + turn, 0.0, now_s)
        if cmd == CMD_CONDITION_YAW:
            h0 = pose.heading_cw_deg
            direction = item.param3
            if item.param4 == 1.0:  # relative
                turn = item.param1 * (direction if direction != 0.0 else 1.0)
            elif direction == 1.0:
                turn = (item.param1 - h0) % 360.0
            elif direction == -1.0:
                turn = -((h0 - item.param1) % 360.0)
            else:
                turn = wrap_180(item.param1 - h0)
            rate = item.param2
            if rate <= 0.0 and abs(turn) > 170.0:
                rate = p.default_turn_rate_deg_s
            return self._heading_task(seq, h0, h0 + turn, rate, now_s)
        return None

    def _leg_task(
        self,
        seq: int | None,
        start_n: float,
        start_e: float,
        target_n: float,
        target_e: float,
        accept_m: float,
        then: str,
        now_s: float,
    ) -> _Task:
        return _Task(
            "leg",
            seq=seq,
            target_n=target_n,
            target_e=target_e,
            start_n=start_n,
            start_e=start_e,
            accept_m=accept_m,
            then=then,
            radius_m=self.params.loiter_radius_m,
            started_s=now_s,
        )

    def _circle_task(
        self,
        seq: int | None,
        centre_n: float,
        centre_e: float,
        radius_m: float,
        clockwise: bool,
        now_s: float,
        forever: bool,
    ) -> _Task:
        return _Task(
            "circle",
            seq=seq,
            target_n=centre_n,
            target_e=centre_e,
            radius_m=radius_m,
            clockwise=clockwise,
            forever=forever,
            started_s=now_s,
        )

    def _heading_task(
        self, seq: int, start_cw_deg: float, target_cw_deg: float, rate_deg_s: float, now_s: float
    ) -> _Task:
        return _Task(
            "heading",
            seq=seq,
            heading_start_cw_deg=start_cw_deg,
            heading_target_cw_deg=target_cw_deg,
            heading_rate_deg_s=rate_deg_s,
            started_s=now_s,
        )

    def _circle_accept_m(self) -> float:
        """Where a sail-there-then-circle ends (RTL, GUIDED): on the circle, not at its centre."""
        return max(self.params.wp_radius_m, self.params.loiter_radius_m)

    def _rtl_point(self, pose: Pose) -> tuple[float, float]:
        best = self._home_ne
        best_d = math.hypot(best[0] - pose.north_m, best[1] - pose.east_m)
        for rn, re in self._rally_ne:
            d = math.hypot(rn - pose.north_m, re - pose.east_m)
            if d < best_d:
                best, best_d = (rn, re), d
        return best

    def _mission_complete(self) -> None:
        self._mission_state = MISSION_STATE_COMPLETE
        self._events.texts.append((SEVERITY_INFO, "Mission complete"))
        self._finish_mission()

    def _finish_mission(self) -> None:
        self._task = None
        self.activity = "idle"
        self._events.mode_request = self.params.mission_done_mode

    def _check_fence(self, pose: Pose) -> None:
        p = self.params
        if not p.fence_enabled or not self.has_fence:
            self._breached = False
            return
        breached = self.fence_breached(pose.north_m, pose.east_m)
        if breached and not self._breached:
            action = p.fence_action
            if action == "RTL" and self.fence_breach_distance_m(pose.north_m, pose.east_m) > FENCE_GIVE_UP_M:
                action = "HOLD"  # Rover's fence_check: too far out to sail back in, hold instead
            if action == "REPORT":
                self._events.texts.append((SEVERITY_WARNING, "Fence breached"))
            else:
                self._events.texts.append((SEVERITY_WARNING, f"Fence breached: {action}"))
                if not (action == "RTL" and self.activity == "rtl"):
                    self._events.mode_request = action
        elif not breached and self._breached:
            self._events.texts.append((SEVERITY_INFO, "Fence breach cleared"))
        self._breached = breached

    @property
    def fence_breach_active(self) -> bool:
        """True while the boat is outside the fence (as of the last update)."""
        return self._breached


FENCE_GIVE_UP_M = 100.0
"""A breach deeper than this is answered with HOLD, not RTL (ArduPilot's AC_FENCE_GIVE_UP_DISTANCE)."""

_LEG_MIN_M = 0.5
"""A leg shorter than this is sailed as "head for the point" (no line to follow)."""


def _check_pose(now_s: float, pose: Pose) -> None:
    if not (
        math.isfinite(now_s)
        and math.isfinite(pose.north_m)
        and math.isfinite(pose.east_m)
        and math.isfinite(pose.heading_cw_deg)
        and math.isfinite(pose.speed_m_s)
    ):
        raise NavigatorError(f"time and pose must be finite, got {now_s!r}, {pose!r}")


# ---------------------------------------------------------------------------------------------------------
# The vehicle's modes driven by a navigator (AUTO, RTL, LOITER)
# ---------------------------------------------------------------------------------------------------------
class NavigatorMode(modes_mod.Mode):
    """Base of the modes whose heading set point comes from a :class:`Navigator` (AUTO, RTL, LOITER).

    The vehicle calls :meth:`Navigator.update` once per guidance tick *before* asking the mode for its set
    point; the mode steers to ``navigator.last_output.heading_cw_deg`` (and keeps its last set point while
    that is None, e.g. in the tick a mission ends) and reports the navigator's NAV_CONTROLLER_OUTPUT values.
    Constructed as ``cls(state, navigator)``, one instance per vehicle.
    """

    autopilot = True
    stabilized = True

    def __init__(self, state: modes_mod.BoatState, navigator: Navigator) -> None:
        super().__init__(state)
        self.navigator = navigator

    def pose(self) -> Pose:
        """The boat's pose from the vehicle's state."""
        st = self.state
        return Pose(st.north_m, st.east_m, st.heading_cw_deg, st.speed_m_s)

    def setpoint_wfn_deg(self, now_s: float) -> float | None:
        heading = self.navigator.last_output.heading_cw_deg
        if heading is not None:
            self._sp_wfn_deg = self.state.setpoint_for_heading_cw_deg(heading)
        return self._sp_wfn_deg

    def nav_output(self) -> modes_mod.NavOutput:
        out = self.navigator.last_output
        return modes_mod.NavOutput(
            out.nav_bearing_deg, out.target_bearing_deg, out.wp_dist_m, out.xtrack_error_m
        )


class AutoMode(NavigatorMode):
    """AUTO: sail the mission (refused when there is none, as ArduPilot refuses it)."""

    number = modes_mod.ROVER_MODE_NUMBERS["AUTO"]
    name = "AUTO"

    def enter(self, now_s: float) -> None:
        super().enter(now_s)
        if not self.navigator.start_mission(now_s, self.pose()):
            raise modes_mod.ModeRefused("no mission")

    def on_arm(self, now_s: float) -> None:
        # disarmed, the boat sailed on with its rudder at trim: sail the current item from where it is now
        super().on_arm(now_s)
        nav = self.navigator
        if nav.activity == "mission":
            nav.set_current(nav.current_seq, now_s, self.pose())


class RtlMode(NavigatorMode):
    """RTL: sail to the nearest of home and the rally points, then circle it."""

    number = modes_mod.ROVER_MODE_NUMBERS["RTL"]
    name = "RTL"

    def enter(self, now_s: float) -> None:
        super().enter(now_s)
        self.navigator.start_rtl(now_s, self.pose())

    def on_arm(self, now_s: float) -> None:
        super().on_arm(now_s)  # the leg home starts from where the boat drifted to while disarmed
        self.navigator.start_rtl(now_s, self.pose())


class LoiterMode(NavigatorMode):
    """LOITER: circle at ``loiter_radius_m``, centred one radius to starboard (a boat cannot stop)."""

    number = modes_mod.ROVER_MODE_NUMBERS["LOITER"]
    name = "LOITER"

    def enter(self, now_s: float) -> None:
        super().enter(now_s)
        self.navigator.start_loiter(now_s, self.pose())

    def on_arm(self, now_s: float) -> None:
        super().on_arm(now_s)  # circle beside where the boat is now, not where the mode was chosen
        self.navigator.start_loiter(now_s, self.pose())


NAVIGATOR_MODES: tuple[type[NavigatorMode], ...] = (AutoMode, RtlMode, LoiterMode)
"""The navigator-driven modes, for the vehicle to build as ``cls(state, navigator)``."""
