"""The mainsail's output (servo 4) follows a change of its range at once, with the sail itself unmoved.

The PWM maps the sheet over ``SAIL_ANGLE_MIN..SAIL_ANGLE_MAX`` (1000 us sheeted in to the minimum, 2000 us
out to the maximum). A settled boat holds its sheet, so a new SAIL_ANGLE_MIN below that sheet leaves the
sail where it is and only moves the PWM, to where the new range puts the same sheet.
"""

from __future__ import annotations

from pymavlink.dialects.v20 import ardupilotmega as M

from mavsail.testing import Lockstep


def test_a_new_sail_angle_min_moves_the_mainsail_pwm_for_the_same_sheet() -> None:
    with Lockstep(seed=0, boat="albin-vega") as lock:
        lock.command(M.MAV_CMD_DO_SET_MODE, M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 15)
        lock.command(M.MAV_CMD_COMPONENT_ARM_DISARM, 1)
        lock.command(M.MAV_CMD_CONDITION_YAW, 135, 0, 0, 0)  # a broad reach in the preset's northerly
        lock.run_until(400.0)  # settled: the same sheet tick after tick
        before = lock.wait_for("SERVO_OUTPUT_RAW").servo4_raw
        sheet_deg = (before - 1000) / 1000 * 90.0  # over the default range 0..90
        assert 10.0 < sheet_deg < 89.0, before  # not at a stop, so a new stop leaves it be
        lock.mav.param_set_send(1, 1, b"SAIL_ANGLE_MIN", 5.0, M.MAV_PARAM_TYPE_REAL32)
        lock.run_for(0.05)  # a guidance tick
        after = lock.wait_for("SERVO_OUTPUT_RAW").servo4_raw
        expected = 1000 + 1000 * (sheet_deg - 5.0) / 85.0
        assert abs(after - expected) <= 1.5 and after != before, (before, after, expected)
