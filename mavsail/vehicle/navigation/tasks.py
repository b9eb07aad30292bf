"""What the boat is doing now (a leg to a point, a circle, or holding a heading), how it steers it, and the
task each mission item starts.

A boat cannot stop, so every "stay here" is a circle: the end of RTL and of a GUIDED go-to, NAV_LOITER_*
items and a waypoint's hold time all circle the point at ``loiter_radius_m`` (clockwise unless an item's
radius is negative). Legs are followed with line-of-sight guidance (:mod:`.guidance`): the boat follows the
line between waypoints and corrects its cross-track error.

Mission items executed (mission_type 0; seq 0 is home and is skipped): NAV_WAYPOINT (param1 hold time,
param2 acceptance radius), NAV_LOITER_UNLIM / NAV_LOITER_TIME (param1 s) / NAV_LOITER_TURNS (param1 turns),
param3 radius (negative = counter-clockwise, 0 = ``loiter_radius_m``), lat/lon 0,0 = where the item starts;
NAV_RETURN_TO_LAUNCH (sail home: the item is done there); NAV_DELAY (circle where the boat is, param1 s);
NAV_SET_YAW_SPEED (param1 heading, param2 m/s, param3 > 0 relative; done when the heading is reached);
CONDITION_YAW (param1 angle, param2 deg/s slew, param3 direction, param4 relative; done when reached). The
executor runs the DO_ items on the way: DO_CHANGE_SPEED (param2 m/s, <= 0 no change), DO_SET_SERVO, DO_JUMP
(param1 seq, param2 repeats, -1 for ever), and CONDITION_DELAY / CONDITION_DISTANCE holding the DO_ items
after them back.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from enum import Enum, StrEnum
from typing import NamedTuple

from pymavlink.dialects.v20 import ardupilotmega as mavlink

from mavsail.angles import wrap_180, wrap_360
from mavsail.geo import bearing_cw_deg
from mavsail.vehicle.mission import MissionItem
from mavsail.vehicle.navigation import guidance
from mavsail.vehicle.navigation.common import SEVERITY_INFO, NavParams, Pose

_LEG_MIN_M = 0.5
"""A leg shorter than this is sailed as "head for the point" (no line to follow)."""

Steer = tuple[float, float, float, float]
"""heading_cw_deg, target_bearing_deg, wp_dist_m, xtrack_error_m"""


class TaskKind(StrEnum):
    LEG = "leg"
    CIRCLE = "circle"
    HEADING = "heading"


class Step(Enum):
    """A task's steering ended: the leg's end was reached, or the task is done."""

    ARRIVED = "arrived"
    DONE = "done"


@dataclass
class Task:
    """What the boat is doing now: a leg to a point, a circle, or holding a heading."""

    kind: TaskKind
    seq: int | None = None  # mission item, None outside a mission
    target_n: float = 0.0
    target_e: float = 0.0
    start_n: float = 0.0
    start_e: float = 0.0
    accept_m: float = 0.0
    #: the leg ends in a circle round its end point (else the task is done there)
    circle_after: bool = False
    # circle
    radius_m: float = 0.0
    clockwise: bool = True
    until_s: float | None = None  # circle until then (None: for turns, or for ever)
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
    #: outside a mission, the seq MISSION_ITEM_REACHED reports when the leg's end is reached (a go-to: 0)
    arrival_seq: int | None = None


def leg_task(
    seq: int | None,
    start_ne: tuple[float, float],
    target_ne: tuple[float, float],
    accept_m: float,
    circle_after: bool,
    now_s: float,
    params: NavParams,
) -> Task:
    """A leg from ``start_ne`` to ``target_ne``, reached within ``accept_m`` (or once past the end)."""
    return Task(
        TaskKind.LEG,
        seq=seq,
        target_n=target_ne[0],
        target_e=target_ne[1],
        start_n=start_ne[0],
        start_e=start_ne[1],
        accept_m=accept_m,
        circle_after=circle_after,
        radius_m=params.loiter_radius_m,
        started_s=now_s,
    )


def circle_task(
    seq: int | None, centre_ne: tuple[float, float], radius_m: float, clockwise: bool, now_s: float
) -> Task:
    """A circle round ``centre_ne`` (for ever unless the caller sets a time or turns)."""
    centre_n, centre_e = centre_ne
    return Task(
        TaskKind.CIRCLE, seq, centre_n, centre_e, radius_m=radius_m, clockwise=clockwise, started_s=now_s
    )


def heading_task(
    seq: int, start_cw_deg: float, target_cw_deg: float, rate_deg_s: float, now_s: float
) -> Task:
    """Turn from ``start_cw_deg`` to ``target_cw_deg`` (continuous degrees) at ``rate_deg_s`` (0: at once)."""
    return Task(
        TaskKind.HEADING,
        seq=seq,
        heading_start_cw_deg=start_cw_deg,
        heading_target_cw_deg=target_cw_deg,
        heading_rate_deg_s=rate_deg_s,
        started_s=now_s,
    )


def enter_circle(task: Task, now_s: float) -> None:
    """The leg's end is reached: circle there from now on (counting time and turns from here)."""
    task.kind = TaskKind.CIRCLE
    task.started_s = now_s
    task.swept_deg = 0.0
    task.last_bearing_deg = None
    if task.hold_s is not None:
        task.until_s = now_s + task.hold_s


# ------------------------------------------------------------------------------------------------ steering
def steer(task: Task, now_s: float, pose: Pose, params: NavParams) -> Steer | Step:
    """The heading to steer for ``task`` now, or the Step that ended it."""
    if task.kind == TaskKind.LEG:
        return _steer_leg(task, pose, params)
    if task.kind == TaskKind.CIRCLE:
        return _steer_circle(task, now_s, pose, params)
    return _steer_heading(task, now_s, pose, params)


def _lookahead(pose: Pose, params: NavParams) -> float:
    return guidance.lookahead_m(pose.speed_m_s, params.lookahead_time_s, params.lookahead_min_m)


def _steer_leg(task: Task, pose: Pose, params: NavParams) -> Steer | Step:
    n, e = pose.north_m, pose.east_m
    track = guidance.leg_track(task.start_n, task.start_e, task.target_n, task.target_e, n, e)
    dist = math.hypot(task.target_n - n, task.target_e - e)
    passed = track.length_m > _LEG_MIN_M and track.along_m >= track.length_m
    if dist <= task.accept_m or passed:
        return Step.ARRIVED
    bearing = bearing_cw_deg(task.target_n - n, task.target_e - e)
    if track.length_m > _LEG_MIN_M:
        heading = guidance.los_heading_cw_deg(track.bearing_cw_deg, track.cross_m, _lookahead(pose, params))
    else:
        heading = bearing  # a leg too short to have a direction: straight at its end
    return heading, bearing, dist, track.cross_m


def _steer_circle(task: Task, now_s: float, pose: Pose, params: NavParams) -> Steer | Step:
    lt = guidance.loiter_heading_cw_deg(
        task.target_n,
        task.target_e,
        pose.north_m,
        pose.east_m,
        task.radius_m,
        task.clockwise,
        _lookahead(pose, params),
        pose.speed_m_s,
        params.heading_lag_m / max(abs(pose.speed_m_s), 0.1),
    )
    if task.last_bearing_deg is not None:
        task.swept_deg += guidance.angle_swept_deg(task.last_bearing_deg, lt.bearing_from_centre_cw_deg)
    task.last_bearing_deg = lt.bearing_from_centre_cw_deg
    if not task.forever:
        timed_out = task.until_s is not None and now_s >= task.until_s
        turned = task.turns is not None and abs(task.swept_deg) >= 360.0 * task.turns
        if timed_out or turned:
            return Step.DONE
    to_n, to_e = task.target_n - pose.north_m, task.target_e - pose.east_m
    return lt.heading_cw_deg, bearing_cw_deg(to_n, to_e), lt.distance_m, lt.radial_error_m


def _steer_heading(task: Task, now_s: float, pose: Pose, params: NavParams) -> Steer | Step:
    target = task.heading_target_cw_deg
    start = task.heading_start_cw_deg
    if task.heading_rate_deg_s > 0.0:
        travel = task.heading_rate_deg_s * (now_s - task.started_s)
        turn = target - start
        sp = target if travel >= abs(turn) else start + math.copysign(travel, turn)
    else:
        sp = target
    if sp == target and abs(wrap_180(pose.heading_cw_deg - target)) <= params.heading_reached_deg:
        return Step.DONE
    return wrap_360(sp), wrap_360(target), 0.0, 0.0


# ------------------------------------------------------------------------------------ mission items' tasks
class ItemContext(NamedTuple):
    """What starting a navigation item needs to know."""

    now_s: float
    pose: Pose
    params: NavParams
    start_ne: tuple[float, float]  # where its leg starts: the last item's destination, or the boat
    item_ne: tuple[float, float] | None  # the item's place (None: it has none, or 0,0)
    rtl_ne: tuple[float, float]  # the nearest of home and the rally points


class ItemStart(NamedTuple):
    """A navigation item's task, and what starting it does besides."""

    task: Task
    text: tuple[int, str] | None = None  # a STATUSTEXT to send
    speed_m_s: float | None = None  # a new desired speed
    arrived: bool = False  # the task starts at its destination (a loiter "here")


def _waypoint(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart | None:
    if ctx.item_ne is None:
        return None
    p = ctx.params
    accept = item.param2 if item.param2 > 0.0 else p.wp_radius_m
    hold = item.param1 if item.param1 > 0.0 else None
    task = leg_task(seq, ctx.start_ne, ctx.item_ne, accept, bool(hold), ctx.now_s, p)
    task.hold_s = hold
    return ItemStart(task)


def _loiter(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart:
    p = ctx.params
    has_radius = math.isfinite(item.param3) and item.param3 != 0.0
    radius = max(1.0, abs(item.param3)) if has_radius else p.loiter_radius_m
    here = ctx.item_ne is None  # 0,0: loiter where the item starts
    target = (ctx.pose.north_m, ctx.pose.east_m) if ctx.item_ne is None else ctx.item_ne
    task = leg_task(seq, ctx.start_ne, target, max(radius, p.wp_radius_m), True, ctx.now_s, p)
    task.radius_m = radius
    task.clockwise = not item.param3 < 0.0
    if item.command == mavlink.MAV_CMD_NAV_LOITER_UNLIM:
        task.forever = True
    elif item.command == mavlink.MAV_CMD_NAV_LOITER_TIME:
        task.hold_s = float(item.param1)
    else:
        task.turns = float(item.param1)
    return ItemStart(task, arrived=here)


def _nav_delay(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart | None:
    # Rover stops for the delay; a sailing boat cannot, so it circles where it is for that long.
    # param1 <= 0 is Rover's time-of-day form (params 2-4, UTC), which needs a clock the navigator
    # does not have: skipped.
    if not item.param1 > 0.0:
        return None
    here = (ctx.pose.north_m, ctx.pose.east_m)
    task = circle_task(seq, here, ctx.params.loiter_radius_m, True, ctx.now_s)
    task.hold_s = float(item.param1)
    task.until_s = ctx.now_s + task.hold_s
    return ItemStart(task, text=(SEVERITY_INFO, f"Delaying {int(item.param1)} sec"))  # do_nav_delay


def _return_to_launch(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart:
    # as Rover's verify_RTL: the item is done on arrival; the mission goes on to the next item, or
    # completes (MIS_DONE_BEHAVE). The RTL *mode* circles there instead.
    here = (ctx.pose.north_m, ctx.pose.east_m)
    task = leg_task(seq, here, ctx.rtl_ne, circle_accept_m(ctx.params), False, ctx.now_s, ctx.params)
    task.on_arrival_text = "Reached destination"
    return ItemStart(task)


def _set_yaw_speed(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart:
    h0 = ctx.pose.heading_cw_deg
    target = item.param1 + (h0 if item.param3 > 0.0 else 0.0)
    turn = wrap_180(target - h0)
    speed = float(item.param2) if item.param2 > 0.0 else None
    return ItemStart(heading_task(seq, h0, h0 + turn, 0.0, ctx.now_s), speed_m_s=speed)


def _condition_yaw(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart:
    h0 = ctx.pose.heading_cw_deg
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
        rate = ctx.params.default_turn_rate_deg_s
    return ItemStart(heading_task(seq, h0, h0 + turn, rate, ctx.now_s))


_ITEM_STARTS: dict[int, Callable[[int, MissionItem, ItemContext], ItemStart | None]] = {
    mavlink.MAV_CMD_NAV_WAYPOINT: _waypoint,
    mavlink.MAV_CMD_NAV_LOITER_UNLIM: _loiter,
    mavlink.MAV_CMD_NAV_LOITER_TIME: _loiter,
    mavlink.MAV_CMD_NAV_LOITER_TURNS: _loiter,
    mavlink.MAV_CMD_NAV_DELAY: _nav_delay,
    mavlink.MAV_CMD_NAV_RETURN_TO_LAUNCH: _return_to_launch,
    mavlink.MAV_CMD_NAV_SET_YAW_SPEED: _set_yaw_speed,
    mavlink.MAV_CMD_CONDITION_YAW: _condition_yaw,
}


def start_item(seq: int, item: MissionItem, ctx: ItemContext) -> ItemStart | None:
    """The task mission item ``seq`` starts, or None for an item the navigator cannot use."""
    start = _ITEM_STARTS.get(item.command)
    return None if start is None else start(seq, item, ctx)


def circle_accept_m(params: NavParams) -> float:
    """Where a sail-there-then-circle ends when the circle, not its centre, is the goal (RTL): on it."""
    return max(params.wp_radius_m, params.loiter_radius_m)
