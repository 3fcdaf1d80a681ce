"""SITL over MAVLink (sim and fc processes in lockstep, a pymavlink ground station): a mission ending in NAV_LAND or
NAV_RETURN_TO_LAUNCH, started from a hover, lands, stays landed and disarms (PX4), as MAVProxy's `wp load` + Mission."""

import math

import pytest

from fc.contracts.geometry import ned_to_geodetic
from fc.contracts.mav import mav
from fc.estimation.estimator import HomeOrigin
from sim.app.harness import running_stack

ARM, TAKEOFF, SET_MODE = mav.MAV_CMD_COMPONENT_ARM_DISARM, mav.MAV_CMD_NAV_TAKEOFF, mav.MAV_CMD_DO_SET_MODE
REL = mav.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT
HOME = HomeOrigin()
NAN = math.nan


def armed(hb) -> bool:
    return bool(hb.base_mode & mav.MAV_MODE_FLAG_SAFETY_ARMED)


def at(n: float, e: float) -> tuple[int, int]:
    lat, lon, _ = ned_to_geodetic((n, e, 0.0), HOME.lat_deg, HOME.lon_deg, HOME.alt_m)
    return round(lat * 1e7), round(lon * 1e7)


def upload(gcs, items, timeout_s: float = 20.0) -> int:
    """MISSION_COUNT, then each MISSION_ITEM_INT the vehicle requests; the MISSION_ACK type."""
    gcs.mav.mission_count_send(1, 1, len(items), mav.MAV_MISSION_TYPE_MISSION)
    while True:
        m = gcs.wait(("MISSION_REQUEST_INT", "MISSION_ACK"), timeout_s=timeout_s)
        assert m is not None, "no MISSION_REQUEST_INT / MISSION_ACK"
        if m.get_type() == "MISSION_ACK":
            return m.type
        frame, cmd, p1, p2, p3, p4, x, y, z = items[m.seq]
        gcs.mav.mission_item_int_send(1, 1, m.seq, frame, cmd, int(m.seq == 0), 1, p1, p2, p3, p4, x, y, z,
                                      mav.MAV_MISSION_TYPE_MISSION)


WAYPOINTS = [(REL, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, NAN, *at(6.0, 0.0), 5.0),
             (REL, mav.MAV_CMD_NAV_WAYPOINT, 0.0, 0.0, 0.0, NAN, *at(6.0, 4.0), 5.0)]
ENDINGS = {
    "land": (REL, mav.MAV_CMD_NAV_LAND, 0.0, 0.0, 0.0, NAN, *at(3.0, 4.0), 0.0),
    "rtl": (mav.MAV_FRAME_MISSION, mav.MAV_CMD_NAV_RETURN_TO_LAUNCH, 0.0, 0.0, 0.0, 0.0, 0, 0, 0.0),
}


@pytest.mark.parametrize("ending", sorted(ENDINGS))
def test_a_mission_ending_on_the_ground_started_in_a_hover_lands_and_disarms(tmp_path, ending):
    with running_stack(tmp_path) as (_stack, gcs):
        # Given a vehicle hovering at 5 m in Hold (param 7 is AMSL)
        gcs.wait_armable()
        assert gcs.command(ARM, 1).result == mav.MAV_RESULT_ACCEPTED
        assert gcs.command(TAKEOFF, 0, 0, 0, NAN, NAN, NAN, HOME.alt_m + 5.0).result == mav.MAV_RESULT_ACCEPTED
        gcs.wait("LOCAL_POSITION_NED", lambda m: abs(m.z + 5.0) < 0.3, 60.0)
        # and a mission of two waypoints and a landing, uploaded
        assert upload(gcs, [*WAYPOINTS, ENDINGS[ending]]) == mav.MAV_MISSION_ACCEPTED
        # When Mission mode is set
        assert gcs.command(SET_MODE, mav.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED, 4, 4).result == mav.MAV_RESULT_ACCEPTED
        # Then it lands, disarms, and from the touchdown on never climbs nor reports a takeoff
        texts: list[str] = []
        landed = False
        highest_after_m = -math.inf
        disarmed = False
        for _ in range(20_000):
            m = gcs.recv(1.0)
            if m is None:
                continue
            kind = m.get_type()
            if kind == "STATUSTEXT":
                texts.append(m.text)
                landed = landed or m.text == "Landing detected"
            elif kind == "LOCAL_POSITION_NED" and landed:
                highest_after_m = max(highest_after_m, -m.z)
            elif kind == "HEARTBEAT" and m.get_srcComponent() == mav.MAV_COMP_ID_AUTOPILOT1 and landed \
                    and not armed(m):
                disarmed = True
                if "Disarmed after landing" in texts:
                    break
        assert disarmed, texts
        assert "Mission item 2 reached" in texts and "Takeoff detected" not in texts[texts.index("Landing detected"):]
        assert texts.count("Landing detected") == 1
        assert highest_after_m < 0.3
        gcs.wait("HEARTBEAT", lambda hb: not armed(hb), 5.0)
