"""MAVLink FTP is not supported: every request gets a fast NAK, so MAVProxy and QGroundControl move on. Pure."""

from __future__ import annotations

from typing import Any

from fc.contracts.mav import mav
from fc.mavlink.routing import Address, Handler, Reply
from fc.mavlink.telemetry import LinkState

HEADER_BYTES = 12  # seq u16, session, opcode, size, req_opcode, burst_complete, padding, offset u32
PAYLOAD_BYTES = 251
# File operations are answered "file not found" (a client then knows there is no such file); the rest "fail".
FILE_OPCODES = frozenset({mav.MAV_FTP_OPCODE_LISTDIRECTORY, mav.MAV_FTP_OPCODE_OPENFILERO, mav.MAV_FTP_OPCODE_READFILE,
                          mav.MAV_FTP_OPCODE_CREATEFILE, mav.MAV_FTP_OPCODE_RENAME, mav.MAV_FTP_OPCODE_CALCFILECRC})


def nak_payload(req: bytes) -> bytearray:
    """The NAK answering the FTP request payload `req` (at least HEADER_BYTES long)."""
    seq = req[0] | (req[1] << 8)
    opcode = req[3]
    err = mav.MAV_FTP_ERR_FILENOTFOUND if opcode in FILE_OPCODES else mav.MAV_FTP_ERR_FAIL
    payload = bytearray(PAYLOAD_BYTES)
    payload[0:2] = ((seq + 1) & 0xFFFF).to_bytes(2, "little")
    payload[2] = req[2]  # session
    payload[3] = mav.MAV_FTP_OPCODE_NAK
    payload[4] = 1  # size
    payload[5] = opcode  # req_opcode
    payload[HEADER_BYTES] = err
    return payload


class FtpNak:
    """Answers FILE_TRANSFER_PROTOCOL addressed to our system."""

    def __init__(self, address: Address):
        self.address = address

    def handlers(self) -> dict[str, Handler]:
        return {"FILE_TRANSFER_PROTOCOL": self.on_file_transfer_protocol}

    def on_file_transfer_protocol(self, ls: LinkState, msg: Any, now_wall_s: float) -> list[Reply]:
        if not self.address.system(msg):
            return []
        req = bytes(msg.payload)
        if len(req) < HEADER_BYTES:
            return []
        return [Reply(mav.MAVLink_file_transfer_protocol_message(0, msg.get_srcSystem(), msg.get_srcComponent(),
                                                                 list(nak_payload(req))))]
