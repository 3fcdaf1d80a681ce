<?xml version="1.0"?>
<mavlink>
  <!-- quadsitl's extension of pymavlink's development dialect: the messages PX4 sends that pymavlink's
       definitions no longer hold. Only the extra messages are here (development is not included, so mavgen's
       output stays small); fc/contracts/mav.py merges them into development at import. The ids must not be
       in development (tests/fc/contracts/test_mav_dialect.py). After an edit regenerate quadsitl.py with
       pymavlink's mavgen, the command in fc/contracts/mav.py's docstring. -->
  <version>0</version>
  <dialect>0</dialect>
  <messages>
    <!-- As MAVLink's common.xml defined it (deprecated there since 2025-11, then dropped); PX4 and QGroundControl
         4.x still use it. -->
    <message id="300" name="PROTOCOL_VERSION">
      <description>Version and capability of protocol version. This message can be requested with MAV_CMD_REQUEST_MESSAGE and is used as part of the handshaking to establish which MAVLink version should be used on the network. Every node should respond to a request for PROTOCOL_VERSION to enable the handshaking. Library implementers should consider adding this into the default decoding state machine to allow the protocol core to respond directly.</description>
      <field type="uint16_t" name="version">Currently active MAVLink version number * 100: v1.0 is 100, v2.0 is 200, etc.</field>
      <field type="uint16_t" name="min_version">Minimum MAVLink version supported</field>
      <field type="uint16_t" name="max_version">Maximum MAVLink version supported (set to the same value as version by default)</field>
      <field type="uint8_t[8]" name="spec_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
      <field type="uint8_t[8]" name="library_version_hash">The first 8 bytes (not characters printed in hex!) of the git hash.</field>
    </message>
  </messages>
</mavlink>
