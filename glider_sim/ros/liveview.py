"""A live view without ROS tools: the topics a recorder writes, served as they are written over the Foxglove
WebSocket protocol (the ``foxglove-sdk`` package), so that a person sees the glider in Foxglove (an "Open
connection" to ``ws://localhost:PORT``) while a mission runs (docs/ros.md, "Live view").

Each topic is a channel of CDR messages with its ``ros2msg`` schema (the message definition the bag holds),
logged at its bag time.
"""
from __future__ import annotations

import foxglove

from glider_sim.errors import ConfigError

HOST = "127.0.0.1"       # this machine only


class LiveView:
    """A Foxglove WebSocket server on ``port`` (``name`` the option that set it, for its one-line refusal)."""

    def __init__(self, port: int, name: str = "--foxglove"):
        if not 1 <= port <= 65535:
            raise ConfigError(name, "must be a TCP port in [1, 65535]", port)
        try:
            self._server = foxglove.start_server(name="glider_sim", host=HOST, port=port)
        except RuntimeError as e:              # foxglove-sdk: "FoxgloveError: Failed to bind port: ..."
            raise ConfigError(name, f"port {port} cannot be served: {str(e).split(': ', 1)[-1]}") from None
        self.port = port
        self._channels: dict[str, foxglove.Channel] = {}

    def log(self, connection, raw: bytes, time_ns: int) -> None:
        """One message (CDR bytes) of a bag's ``connection`` (rosbags: its topic, type and definition) at
        ``time_ns``."""
        channel = self._channels.get(connection.topic)
        if channel is None:
            schema = foxglove.Schema(name=connection.msgtype, encoding="ros2msg",
                                     data=connection.msgdef.data.encode())
            channel = self._channels[connection.topic] = foxglove.Channel(connection.topic, message_encoding="cdr",
                                                                          schema=schema)
        channel.log(raw, log_time=time_ns)

    def close(self) -> None:
        self._server.stop()
